//! Delay estimation between the reference and the response (paper §II-B).
//!
//! The paper's estimator, one d for all joints, in control steps:
//!
//! ```text
//! d̂ = argmin_{d ∈ [0, d_max]} (1/T) Σₜ ‖q̃(t) − q(t + d)‖      (q padded with its last sample)
//! ```
//!
//! **Where to measure it.** Re-estimated on every ILC iteration it collapses as
//! the tracking improves — the feed-forward removes the very lag it measures,
//! the shift in the ILC update no longer matches the plant, and ILC stalls.
//! On arm2 it measures the closed loop's tracking lag, not the plant's
//! input → output delay, which grows with the load; with a PID whose D term
//! acts on q̃̇ − q̇_a it measures nothing at all (the reference velocity then
//! acts as a velocity feed-forward inside the feedback). ARCHITECTURE.md
//! ("Decisions where the brief left room", "Affetto: decisions") has the
//! measurements, and `learner/examples/arm2_delay.rs` repeats them.
//!
//! So the ILC uses the **input → output delay** ([`io_delay`]): the lag between
//! the change of u_ffwd and the change of q from one rollout to the next. It
//! measures the plant, not the tracking, so it does not collapse. It is
//! measured once per task, between the first two rollouts, and kept for that
//! task; the skill keeps the median over its tasks ([`DelayHistory`]) as the
//! delay for the first update of the next task. The paper's estimator is the
//! fallback for the very first update of a skill, and every task reports the
//! delay it used and where it came from ([`DelaySource`]).

use serde::{Deserialize, Serialize};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;

/// The paper's estimator: the shift `d ∈ [0, max_shift]` (control steps) that
/// minimises the mean Euclidean distance between `q_ref(t)` and `q(t + d)`.
#[must_use]
pub fn estimate_delay(q_ref: &Signal, q: &Signal, max_shift: usize) -> usize {
    let n = q_ref.len();
    if n == 0 {
        return 0;
    }
    let dof = q_ref.channels();
    let mut best = (f64::INFINITY, 0);
    for d in 0..=max_shift.min(n - 1) {
        let mut cost = 0.0;
        for t in 0..n {
            let k = (t + d).min(n - 1);
            let mut sq = 0.0;
            for j in 0..dof {
                let e = q_ref.at(j, t) - q.at(j, k);
                sq += e * e;
            }
            cost += sq.sqrt();
        }
        if cost < best.0 {
            best = (cost, d);
        }
    }
    best.1
}

/// Input → output delay between two rollouts of one task (control steps):
/// the lag at which the change of the feed-forward `Δu = u_b − u_a` best
/// correlates with the change of the response `Δq = q_b − q_a`, each lag
/// normalised over its own overlap (so that fewer overlapping samples at
/// larger lags do not bias it):
///
/// ```text
/// ρ(d) = Σ_j Σ_{t<n−d} Δu_j(t) Δq_j(t + d) / √(Σ_j Σ_{t<n−d} Δu_j(t)² · Σ_j Σ_{t≥d} Δq_j(t)²)
/// d̂ = argmax_{d ∈ [0, d_max]} ρ(d)
/// ```
///
/// Unlike the tracking-error estimator this measures the plant, not how well
/// it tracks, so it does not collapse as the feed-forward improves. `None`
/// when the feed-forward did not change or no correlation is positive.
#[must_use]
pub fn io_delay(a: &RolloutRecord, b: &RolloutRecord, max_shift: usize) -> Option<usize> {
    let (dof, n) = (a.q.channels(), a.q.len());
    if n == 0 || b.q.len() != n || b.q.channels() != dof {
        return None;
    }
    let change = |x: &Signal, y: &Signal, j: usize, t: usize| y.at(j, t) - x.at(j, t);
    let mut best: Option<(f64, usize)> = None;
    for d in 0..=max_shift.min(n - 1) {
        let (mut cross, mut eu, mut eq) = (0.0, 0.0, 0.0);
        for j in 0..dof {
            for t in 0..n - d {
                let du = change(&a.u_ffwd, &b.u_ffwd, j, t);
                let dq = change(&a.q, &b.q, j, t + d);
                cross += du * dq;
                eu += du * du;
                eq += dq * dq;
            }
        }
        if eu <= f64::MIN_POSITIVE || eq <= f64::MIN_POSITIVE {
            continue;
        }
        let rho = cross / (eu * eq).sqrt();
        if rho > 0.0 && best.is_none_or(|(r, _)| rho > r) {
            best = Some((rho, d));
        }
    }
    best.map(|(_, d)| d)
}

/// The probe's delay (control steps): the peak of the impulse response from
/// the feed-forward change `Δu = u_b − u_a` (a bump on every joint) to the
/// response change `Δq = q_b − q_a`, estimated per joint by ridge-regularised
/// deconvolution and summed over the joints, each normalised to its peak:
///
/// ```text
/// ĥ_j = argmin_h Σ_t (Δq_j(t) − Σ_{k=0}^{3 d_max} h_k Δu_j(t − k))² + λ ‖h‖²,   λ = 10⁻³ · tr(XᵀX)/(3 d_max + 1)
/// d̂   = argmax_{k ≤ d_max} Σ_j ĥ_j(k) / max_k |ĥ_j(k)|
/// ```
///
/// This is the lag at which the closed loop's response to a feed-forward
/// pulse peaks, whatever the bump's width. `a` and `b` are best averages of
/// several rollouts each ([`crate::skill::Skill::probe_delay`]): each
/// rollout has its own transport delay, and on a moving task that alone
/// changes q by as much as the bump does. `None` when no joint's
/// feed-forward changed or no response peak is positive.
#[must_use]
pub fn pulse_delay(a: &RolloutRecord, b: &RolloutRecord, max_shift: usize) -> Option<usize> {
    let (dof, n) = (a.q.channels(), a.q.len());
    if n == 0 || b.q.len() != n || b.q.channels() != dof {
        return None;
    }
    // The response outlasts d_max: fit three times as many taps, so that its
    // tail is not folded into the last ones, and look for the peak within d_max.
    let taps = (3 * max_shift + 1).min(n);
    let mut total = vec![0.0; taps];
    let mut used = 0;
    for j in 0..dof {
        let du: Vec<f64> = (0..n)
            .map(|t| b.u_ffwd.at(j, t) - a.u_ffwd.at(j, t))
            .collect();
        let mut dq: Vec<f64> = (0..n).map(|t| b.q.at(j, t) - a.q.at(j, t)).collect();
        if du.iter().map(|x| x * x).sum::<f64>() <= f64::MIN_POSITIVE {
            continue;
        }
        // The rollouts start from slightly different states: take out the
        // offset Δq has before the feed-forward changes at all.
        let onset = du
            .iter()
            .position(|x| x.abs() > 1e-3 * du.iter().fold(0.0f64, |m, v| m.max(v.abs())))
            .unwrap_or(0);
        if onset > 0 {
            let offset = dq[..onset].iter().sum::<f64>() / onset as f64;
            dq.iter_mut().for_each(|x| *x -= offset);
        }
        let mut xtx = nalgebra::DMatrix::<f64>::zeros(taps, taps);
        let mut xty = nalgebra::DVector::<f64>::zeros(taps);
        for t in 0..n {
            for k in 0..taps.min(t + 1) {
                let xk = du[t - k];
                xty[k] += xk * dq[t];
                for l in 0..taps.min(t + 1) {
                    xtx[(k, l)] += xk * du[t - l];
                }
            }
        }
        let ridge = (1e-3 * xtx.trace() / taps as f64).max(f64::MIN_POSITIVE);
        for k in 0..taps {
            xtx[(k, k)] += ridge;
        }
        let Some(h) = xtx.cholesky().map(|c| c.solve(&xty)) else {
            continue;
        };
        let scale = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !(scale > 0.0 && scale.is_finite()) {
            continue;
        }
        for (t, v) in total.iter_mut().zip(h.iter()) {
            *t += v / scale;
        }
        used += 1;
    }
    if used == 0 {
        return None;
    }
    let (k, peak) = total.iter().take(max_shift + 1).enumerate().fold(
        (0, f64::NEG_INFINITY),
        |(bk, bv), (k, &v)| if v > bv { (k, v) } else { (bk, bv) },
    );
    (peak > 0.0).then_some(k)
}

/// Which input → output estimator a skill uses within a task.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DelayMethod {
    /// [`io_delay`] between each task's first two rollouts (arm2).
    #[default]
    CrossCorrelation,
    /// A probe per skill ([`crate::skill::Skill::probe_delay`]): the median
    /// [`pulse_delay`] of a few feed-forward bumps on a probe task, measured
    /// once, before the first task, and used for every task (Affetto).
    Probe,
}

/// How a delay estimate was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DelaySource {
    /// [`io_delay`] between the first two rollouts of this task.
    InputOutput,
    /// The skill's prior: the median input → output delay of earlier tasks.
    SkillPrior,
    /// [`estimate_delay`] on the first rollout (no measurement existed yet).
    TrackingLag,
    /// Fixed by the skill's configuration.
    Configured,
    /// The skill's pulse probe ([`pulse_delay`], median of its repeats).
    Probe,
}

/// A delay in control steps, with its period and its provenance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DelayEstimate {
    /// Delay in control steps.
    pub steps: usize,
    /// Delay in s.
    pub seconds: f64,
    /// Where it came from.
    pub source: DelaySource,
}

impl DelayEstimate {
    /// A delay of `steps` control periods of `period_s`.
    #[must_use]
    pub fn new(steps: usize, period_s: f64, source: DelaySource) -> Self {
        Self {
            steps,
            seconds: steps as f64 * period_s,
            source,
        }
    }
}

/// The input → output delays measured on a skill's tasks; their median is
/// the prior for the first ILC update of the next task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DelayHistory {
    steps: Vec<usize>,
    period_s: f64,
    /// True once a probe's delay was recorded (the prior then reports it as such).
    #[serde(default)]
    probed: bool,
}

impl DelayHistory {
    /// Records a task's delay (only input → output measurements count).
    pub fn record(&mut self, d: DelayEstimate) {
        if matches!(d.source, DelaySource::InputOutput | DelaySource::Probe) {
            self.probed |= d.source == DelaySource::Probe;
            self.steps.push(d.steps);
            if d.steps > 0 {
                self.period_s = d.seconds / d.steps as f64;
            }
        }
    }

    /// The median of the recorded delays, if any.
    #[must_use]
    pub fn prior(&self) -> Option<DelayEstimate> {
        if self.steps.is_empty() {
            return None;
        }
        let mut v = self.steps.clone();
        v.sort_unstable();
        let source = if self.probed {
            DelaySource::Probe
        } else {
            DelaySource::SkillPrior
        };
        Some(DelayEstimate::new(v[v.len() / 2], self.period_s, source))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn smooth(n: usize, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|t| {
                let x = t as f64 * 0.02;
                (1.3 * x + phase).sin() + 0.4 * (3.1 * x).cos()
            })
            .collect()
    }

    proptest! {
        /// A response that lags the reference by d samples is found to lag by d.
        #[test]
        fn recovers_an_injected_delay(d in 0usize..40, phase in 0.0f64..6.0) {
            let n = 300;
            let r1 = smooth(n, phase);
            let r2 = smooth(n, phase + 1.0);
            let lag = |r: &[f64]| (0..n).map(|t| r[t.saturating_sub(d)]).collect::<Vec<_>>();
            let q_ref = Signal::from_channels(&[r1.clone(), r2.clone()], 0.02).expect("equal");
            let q = Signal::from_channels(&[lag(&r1), lag(&r2)], 0.02).expect("equal");
            prop_assert_eq!(estimate_delay(&q_ref, &q, 50), d);
        }
    }

    fn record(u: Vec<f64>, q: Vec<f64>) -> RolloutRecord {
        let n = u.len();
        RolloutRecord {
            q_ref: Signal::zeros(1, n, 0.02),
            q: Signal::from_channels(&[q], 0.02).expect("one channel"),
            u_ffwd: Signal::from_channels(&[u], 0.02).expect("one channel"),
            u_fb: Signal::zeros(1, n, 0.02),
            pressure: None,
            stats: skillmem_shared::rollout::RolloutStats::default(),
        }
    }

    proptest! {
        /// A plant that answers a change of u after d steps (low-passed and
        /// scaled) is found to have an input → output delay of d.
        #[test]
        fn io_delay_recovers_an_injected_plant_delay(d in 0usize..25, gain in 0.1f64..5.0, phase in 0.0f64..6.0) {
            let n = 250;
            // At rest before d, then the input delayed by d, smoothed
            // symmetrically (which keeps the peak at d) and scaled.
            let plant = |u: &[f64]| -> Vec<f64> {
                (0..n)
                    .map(|t: usize| match t.checked_sub(d) {
                        Some(k) => gain * (u[k.saturating_sub(1)] + u[k] + u[(k + 1).min(n - 1)]) / 3.0,
                        None => 0.0,
                    })
                    .collect()
            };
            // An ILC-like change: smooth, zero in the rest phases at both ends.
            let u0 = vec![0.0; n];
            let u1: Vec<f64> = smooth(n, phase)
                .iter()
                .enumerate()
                .map(|(t, v)| v * (std::f64::consts::PI * t as f64 / (n - 1) as f64).sin().powi(2))
                .collect();
            let a = record(u0.clone(), plant(&u0));
            let b = record(u1.clone(), plant(&u1));
            prop_assert_eq!(io_delay(&a, &b, 40), Some(d));
        }
    }

    #[test]
    fn io_delay_needs_a_change_and_the_history_takes_the_median() {
        let a = record(vec![1.0; 50], vec![0.0; 50]);
        assert_eq!(io_delay(&a, &a, 10), None);
        let mut h = DelayHistory::default();
        assert!(h.prior().is_none());
        for s in [4, 9, 6] {
            h.record(DelayEstimate::new(s, 0.02, DelaySource::InputOutput));
        }
        h.record(DelayEstimate::new(0, 0.02, DelaySource::TrackingLag));
        let p = h.prior().expect("three measurements");
        assert_eq!((p.steps, p.source), (6, DelaySource::SkillPrior));
        assert!((p.seconds - 0.12).abs() < 1e-12);
    }
}
