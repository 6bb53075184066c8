//! When an ILC run on one task stops.
//!
//! Stop after rollout j when any holds:
//! 1. **tolerance** — the best MSE so far is within the skill's absolute
//!    tolerance (joint units², e.g. rad² for arm2);
//! 2. **stalled** — the best MSE has not improved by more than `min_gain`
//!    over `patience` consecutive rollouts (arm2: 10 % over 2, Affetto: 3 %
//!    over 2; the rule before issue 15, `--legacy-stop`: 1 % over 3);
//! 3. **cap** — `max_rollouts` (50) rollouts ran;
//! 4. **floor** (when `floor_margin` is set and the skill knows the task's
//!    expected floor, [`crate::floor`]) — the best MSE is within
//!    `(1 + floor_margin) ×` the least MSE ILC reached on the task's nearest
//!    consolidated neighbours: another rollout is not expected to buy more
//!    than what neighbouring tasks converged to.
//!
//! The count includes the first rollout, the one with θ₀ = PS(τ). The
//! tolerance is what makes bootstrapping visible: with the relative rule alone
//! a good first guess still earns ~8–13 rollouts on arm2, because that rule
//! scales with the starting error.

use serde::{Deserialize, Serialize};

/// Stop-rule parameters of a skill.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopRule {
    /// Absolute MSE tolerance (joint units²).
    pub tolerance_mse: f64,
    /// Relative improvement of the best MSE that counts as progress (arm2
    /// 0.1, Affetto 0.03).
    pub min_gain: f64,
    /// Rollouts without progress before stopping (the skills: 2).
    pub patience: usize,
    /// Most rollouts per task, the first included (50).
    pub max_rollouts: usize,
    /// The floor rule's margin (module doc); `None`: off.
    #[serde(default)]
    pub floor_margin: Option<f64>,
}

/// Why an ILC run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    /// The best MSE reached the tolerance.
    Tolerance,
    /// No progress for `patience` rollouts.
    Stalled,
    /// `max_rollouts` ran.
    Cap,
    /// The best MSE reached the neighbours' floor within the margin.
    Floor,
}

/// Tracks the best MSE over the rollouts of one task.
#[derive(Clone, Debug)]
pub struct StopTracker {
    rule: StopRule,
    floor: Option<f64>,
    best: f64,
    rollouts: usize,
    since_progress: usize,
}

impl StopTracker {
    /// A tracker before the first rollout.
    #[must_use]
    pub fn new(rule: StopRule) -> Self {
        Self::with_floor(rule, None)
    }

    /// A tracker before the first rollout of a task whose expected floor
    /// is `floor` (used when the rule has a `floor_margin`).
    #[must_use]
    pub fn with_floor(rule: StopRule, floor: Option<f64>) -> Self {
        Self {
            rule,
            floor,
            best: f64::INFINITY,
            rollouts: 0,
            since_progress: 0,
        }
    }

    /// Records the MSE of one more rollout; returns true if it is a new best.
    pub fn observe(&mut self, mse: f64) -> bool {
        self.rollouts += 1;
        let improved = mse < self.best;
        if mse < self.best * (1.0 - self.rule.min_gain) {
            self.since_progress = 0;
        } else {
            self.since_progress += 1;
        }
        if improved {
            self.best = mse;
        }
        improved
    }

    /// Why to stop now, if at all.
    #[must_use]
    pub fn verdict(&self) -> Option<StopReason> {
        let at_floor = match (self.rule.floor_margin, self.floor) {
            (Some(m), Some(f)) => self.best <= (1.0 + m) * f,
            _ => false,
        };
        if self.best <= self.rule.tolerance_mse {
            Some(StopReason::Tolerance)
        } else if at_floor {
            Some(StopReason::Floor)
        } else if self.rollouts >= self.rule.max_rollouts {
            Some(StopReason::Cap)
        } else if self.since_progress >= self.rule.patience {
            Some(StopReason::Stalled)
        } else {
            None
        }
    }

    /// Best MSE so far.
    #[must_use]
    pub fn best(&self) -> f64 {
        self.best
    }

    /// Rollouts observed.
    #[must_use]
    pub fn rollouts(&self) -> usize {
        self.rollouts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULE: StopRule = StopRule {
        tolerance_mse: 1e-3,
        min_gain: 0.01,
        patience: 3,
        max_rollouts: 10,
        floor_margin: None,
    };

    #[test]
    fn stops_on_tolerance_stall_and_cap() {
        let mut t = StopTracker::new(RULE);
        t.observe(1.0);
        assert_eq!(t.verdict(), None);
        t.observe(5e-4);
        assert_eq!(t.verdict(), Some(StopReason::Tolerance));

        let mut t = StopTracker::new(RULE);
        for mse in [1.0, 0.5, 0.499, 0.4985, 0.6] {
            assert_eq!(t.verdict(), None);
            t.observe(mse);
        }
        assert_eq!(t.verdict(), Some(StopReason::Stalled));
        assert_eq!(t.best(), 0.4985);

        let mut t = StopTracker::new(RULE);
        for i in 0..10 {
            t.observe(0.5f64.powi(i) + 0.01);
        }
        assert_eq!(t.verdict(), Some(StopReason::Cap));
    }

    #[test]
    fn the_floor_rule_stops_within_the_margin_of_the_neighbours_floor() {
        let rule = StopRule {
            floor_margin: Some(0.25),
            ..RULE
        };
        // Within 25 % of a floor of 0.4 on the first rollout: stop at once.
        let mut t = StopTracker::with_floor(rule, Some(0.4));
        t.observe(0.49);
        assert_eq!(t.verdict(), Some(StopReason::Floor));
        // Above it: go on until the best gets there.
        let mut t = StopTracker::with_floor(rule, Some(0.4));
        t.observe(1.0);
        assert_eq!(t.verdict(), None);
        t.observe(0.51);
        assert_eq!(t.verdict(), None);
        t.observe(0.5);
        assert_eq!(t.verdict(), Some(StopReason::Floor));
        // No floor known, or the rule off: the other rules alone.
        for (rule, floor) in [(rule, None), (RULE, Some(0.4))] {
            let mut t = StopTracker::with_floor(rule, floor);
            t.observe(0.41);
            assert_eq!(t.verdict(), None);
        }
    }
}
