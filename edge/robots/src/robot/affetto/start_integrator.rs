//! What the PIDF's integrator holds when a rollout begins.
//!
//! The station never resets the PIDF between rollouts: its integrator holds
//! the arm against gravity. While homing holds a joint that stiction keeps
//! still, the integrator charges until the joint breaks away, so the
//! integral a rollout starts with depends on where in that cycle the hold
//! ended. On the `flow` model its spread over 30 rollouts of one task is
//! ≈ 9 kPa on the shoulder (k_I Σ, s.d.), and a longer hold scatters it more
//! (`docs/ilc.md`, "The hold before a rollout"). ILC (paper eq. 3) assumes
//! every rollout starts from the same state.
//!
//! * [`StartIntegrator::Carry`]: the integrator as homing left it (what
//!   the paper's controller does; the default until the delay probe fitted
//!   the drift that mean's coupled starts give its pulse pairs).
//! * [`StartIntegrator::Mean`] (the default): at the end of homing the sum Σ is replaced
//!   by a running mean of the sums homing has left at the same start pose,
//!   `Σ̄_k = (1 − w) Σ̄_{k−1} + w Σ_k`, `w =` [`MEAN_WEIGHT`], so every
//!   rollout from that pose starts with nearly the same integral, the one
//!   that holds the arm there on average. A start pose that differs from
//!   the last one by more than [`SAME_POSE_PCT`] on a joint (gravity needs
//!   another integral there) restarts the mean at `Σ̄ = Σ`; so does the
//!   first rollout, which is then the same as with `Carry`. The Affetto
//!   family's tasks share their start pose, so on it the mean runs across
//!   tasks: restarting it at every new task (tried, `docs/ilc.md`) gave
//!   back most of what it buys the memory's test rollouts. On the robot
//!   this is the edge's controller state, nothing of the robot's: it
//!   applies there alike.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The running mean's weight of each new sum (1/5: about the last five
/// rollouts).
pub const MEAN_WEIGHT: f64 = 0.2;

/// What the PIDF's integrator holds when a rollout begins (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartIntegrator {
    /// As homing left it.
    Carry,
    /// The running mean of what homing has left it at.
    #[default]
    Mean,
}

impl StartIntegrator {
    /// Both rules, in the order help texts list them.
    pub const ALL: [StartIntegrator; 2] = [StartIntegrator::Carry, StartIntegrator::Mean];

    /// The name in configurations and on command lines.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Carry => "carry",
            Self::Mean => "mean",
        }
    }
}

impl fmt::Display for StartIntegrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for StartIntegrator {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown start integrator {s:?} (known: carry, mean)"))
    }
}

/// Start poses closer than this on every joint (% of range) are one pose
/// to the running mean.
pub const SAME_POSE_PCT: f64 = 0.5;

/// The rule's state across one station's rollouts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StartState<const N: usize> {
    /// The running mean and the start pose it belongs to.
    mean: Option<([f64; N], [f64; N])>,
}

impl<const N: usize> StartState<N> {
    /// The sum a rollout from start pose `pose` (% of range) starts with
    /// under `rule`, given the sum homing left (`left`); updates the
    /// running mean. Does not allocate.
    pub fn start(&mut self, rule: StartIntegrator, left: [f64; N], pose: &[f64; N]) -> [f64; N] {
        match rule {
            StartIntegrator::Carry => left,
            StartIntegrator::Mean => {
                let mean = match self.mean {
                    Some((mut m, at))
                        if at
                            .iter()
                            .zip(pose)
                            .all(|(a, p)| (a - p).abs() <= SAME_POSE_PCT) =>
                    {
                        for (m, l) in m.iter_mut().zip(left) {
                            *m += MEAN_WEIGHT * (l - *m);
                        }
                        m
                    }
                    _ => left,
                };
                self.mean = Some((mean, *pose));
                mean
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carry_keeps_the_sum_and_mean_is_the_running_mean_per_pose() {
        let pose = [40.0, 60.0];
        let mut s = StartState::<2>::default();
        assert_eq!(
            s.start(StartIntegrator::Carry, [3.0, -1.0], &pose),
            [3.0, -1.0]
        );
        let mut m = StartState::<2>::default();
        assert_eq!(
            m.start(StartIntegrator::Mean, [10.0, 0.0], &pose),
            [10.0, 0.0]
        );
        let second = m.start(StartIntegrator::Mean, [20.0, 5.0], &[40.3, 59.8]);
        assert!((second[0] - 12.0).abs() < 1e-12 && (second[1] - 1.0).abs() < 1e-12);
        // Another start pose restarts the mean.
        assert_eq!(
            m.start(StartIntegrator::Mean, [-4.0, 2.0], &[45.0, 60.0]),
            [-4.0, 2.0]
        );
        // A constant sum is a fixed point.
        let mut c = StartState::<1>::default();
        for _ in 0..5 {
            assert_eq!(c.start(StartIntegrator::Mean, [7.0], &[50.0]), [7.0]);
        }
    }

    #[test]
    fn names_round_trip() {
        for r in StartIntegrator::ALL {
            assert_eq!(r.name().parse::<StartIntegrator>(), Ok(r));
        }
        assert!("reset".parse::<StartIntegrator>().is_err());
    }
}
