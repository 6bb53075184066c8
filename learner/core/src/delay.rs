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
//!
//! Affetto measures it once per skill instead, with a probe
//! ([`DelayMethod::probes`]): the same [`io_delay`] between the averages of
//! its zero and bump rollouts (the default), or [`pulse_delay`], where the
//! deconvolved pulse response peaks (the loop's delay; the smooth model's
//! recipe takes it). Both are read from every probe.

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
/// deconvolution with a causal FIR and a linear drift, and summed over the
/// joints, each normalised to its peak:
///
/// ```text
/// Δq_j(t) = Σ_{k=1}^{3 d_max} h_k Δu_j(t − k) + c₀ + c₁ t/n + ε
/// (ĥ_j, ĉ) = argmin Σ_t ε² + λ ‖h‖²,   λ = 10⁻³ · tr(X_hᵀX_h)/(3 d_max)   (c not penalised)
/// d̂ = argmax_{1 ≤ k ≤ d_max} Σ_j ĥ_j(k) / max_k |ĥ_j(k)|,   refused when d̂ = 1
/// ```
///
/// This is the lag at which the closed loop's response to a feed-forward
/// pulse peaks, whatever the bump's width. `a` and `b` are best averages of
/// several rollouts each ([`crate::skill::Skill::probe_delay`]): each
/// rollout has its own transport delay, and on a moving task that alone
/// changes q by as much as the bump does.
///
/// **Why causal taps and a drift.** q(t) is read before u(t) is sent, so a
/// tap at lag 0 can only fit what is not the pulse's response. The two
/// averages also start from different controller states (the PIDF's
/// integrator is not reset between rollouts; with
/// `start_integrator = "mean"` each start depends on the holds before it),
/// and the difference of those starts is a slow drift of Δq over the whole
/// rollout. An estimator with a lag-0 tap and only a constant offset, taken
/// before the bump's onset, gave that drift to the first taps: on the flow
/// model it read **0 ms** for 1 of the 9 oracle skills of fig9 with carry
/// and 3 of 9 with mean, and those skills' ILC stalled. The drift is a
/// nuisance regressor here, and a peak at the first causal tap, which a
/// drift left over can make, is refused as no reading (`docs/ilc.md`,
/// "The probe's 0 ms readings"). So a plant whose pulse response truly
/// peaks one step after the pulse reads `None`; the Affetto plant's
/// transport alone is two steps.
///
/// The drift columns can take part of a response that rises slowly: a
/// broad peak may read a step early (the tests allow one step).
///
/// `None` when no joint's feed-forward changed, no response peak is
/// positive or the peak is at the first tap.
#[must_use]
pub fn pulse_delay(a: &RolloutRecord, b: &RolloutRecord, max_shift: usize) -> Option<usize> {
    let (dof, n) = (a.q.channels(), a.q.len());
    if n == 0 || b.q.len() != n || b.q.channels() != dof || max_shift < 2 {
        return None;
    }
    // The response outlasts d_max: fit three times as many taps, so that its
    // tail is not folded into the last ones, and look for the peak within d_max.
    // Column c < taps is the lag c + 1; the last two are the drift's.
    let taps = (3 * max_shift).min(n - 1);
    let cols = taps + DRIFT_TERMS;
    let mut total = vec![0.0; taps];
    let mut used = 0;
    for j in 0..dof {
        let du: Vec<f64> = (0..n)
            .map(|t| b.u_ffwd.at(j, t) - a.u_ffwd.at(j, t))
            .collect();
        if du.iter().map(|x| x * x).sum::<f64>() <= f64::MIN_POSITIVE {
            continue;
        }
        let x = nalgebra::DMatrix::<f64>::from_fn(n, cols, |t, c| match c.checked_sub(taps) {
            None => t.checked_sub(c + 1).map_or(0.0, |i| du[i]),
            Some(p) => (t as f64 / n as f64).powi(p as i32),
        });
        let dq = nalgebra::DVector::<f64>::from_fn(n, |t, _| b.q.at(j, t) - a.q.at(j, t));
        let mut xtx = x.tr_mul(&x);
        let xty = x.tr_mul(&dq);
        let trace: f64 = (0..taps).map(|k| xtx[(k, k)]).sum();
        let ridge = (1e-3 * trace / taps as f64).max(f64::MIN_POSITIVE);
        for k in 0..taps {
            xtx[(k, k)] += ridge;
        }
        // The drift is not penalised; a vanishing ridge keeps the
        // factorisation defined when it is collinear with the taps.
        for k in taps..cols {
            xtx[(k, k)] += 1e-12 * n as f64;
        }
        let Some(h) = xtx.cholesky().map(|c| c.solve(&xty)) else {
            continue;
        };
        let h = h.rows(0, taps);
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
    let (i, peak) = total.iter().take(max_shift).enumerate().fold(
        (0, f64::NEG_INFINITY),
        |(bi, bv), (i, &v)| if v > bv { (i, v) } else { (bi, bv) },
    );
    // total[i] is the lag i + 1; the first causal tap is no peak.
    (peak > 0.0 && i > 0).then_some(i + 1)
}

/// The drift [`pulse_delay`] fits beside the pulse's response: 1 and t/n.
const DRIFT_TERMS: usize = 2;

/// Which input → output estimator a skill uses within a task.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DelayMethod {
    /// [`io_delay`] between each task's first two rollouts (arm2).
    #[default]
    CrossCorrelation,
    /// A probe per skill ([`crate::skill::Skill::probe_delay`]): the
    /// [`pulse_delay`] between the averages of a few zero and bump rollouts
    /// on a probe task, measured before the first task (up to three probes
    /// while one gives no reading), and used for every task (the smooth
    /// model's recipe, `--delay-method probe`).
    Probe,
    /// The same probe, the ILC's delay the [`io_delay`] between its two
    /// averages: the lag at which the bump and the response it causes
    /// correlate best, not where the deconvolved pulse response peaks
    /// (Affetto's default). On the flow model the pulse peak of a bump that
    /// frees every joint reads the loop's transport delay (267 ms), and
    /// PD-ILC works worse with that than with the longer lag of the small
    /// changes it makes (333–367 ms; `docs/ilc.md`, "The probe's two
    /// readings").
    ProbeCorrelation,
}

impl DelayMethod {
    /// Whether the skill's delay comes from a probe.
    #[must_use]
    pub fn probes(self) -> bool {
        matches!(self, DelayMethod::Probe | DelayMethod::ProbeCorrelation)
    }
}

impl std::fmt::Display for DelayMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DelayMethod::CrossCorrelation => "cross-correlation",
            DelayMethod::Probe => "probe",
            DelayMethod::ProbeCorrelation => "probe-correlation",
        })
    }
}

impl std::str::FromStr for DelayMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "cross-correlation" => Ok(DelayMethod::CrossCorrelation),
            "probe" => Ok(DelayMethod::Probe),
            "probe-correlation" => Ok(DelayMethod::ProbeCorrelation),
            _ => Err(format!(
                "`{s}`: a delay method is cross-correlation, probe or probe-correlation"
            )),
        }
    }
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
    /// The skill's probe, its pulse delay ([`pulse_delay`] of its averaged
    /// pairs; [`DelayMethod::Probe`]).
    Probe,
    /// The skill's probe, its correlation lag ([`io_delay`] of its averaged
    /// pairs; [`DelayMethod::ProbeCorrelation`]).
    ProbeCorrelation,
}

impl DelaySource {
    /// Whether the delay is a probe's reading.
    #[must_use]
    pub fn is_probe(self) -> bool {
        matches!(self, DelaySource::Probe | DelaySource::ProbeCorrelation)
    }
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
    /// True when that probe's reading was its correlation lag.
    #[serde(default)]
    probed_correlation: bool,
}

impl DelayHistory {
    /// Records a task's delay (only input → output measurements count).
    pub fn record(&mut self, d: DelayEstimate) {
        if d.source == DelaySource::InputOutput || d.source.is_probe() {
            self.probed |= d.source.is_probe();
            self.probed_correlation |= d.source == DelaySource::ProbeCorrelation;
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
        let source = if self.probed_correlation {
            DelaySource::ProbeCorrelation
        } else if self.probed {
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

    /// A Gaussian bump of the middle basis function, `width` samples wide.
    fn bump(n: usize, width: f64) -> Vec<f64> {
        let c = n as f64 / 2.0;
        (0..n)
            .map(|t| (-0.5 * ((t as f64 - c) / width).powi(2)).exp())
            .collect()
    }

    /// A pulse response that starts `d` steps after the input and peaks
    /// `rise` steps after that (`x e^{1−x}`, `x` in units of `rise`).
    fn respond(u: &[f64], d: usize, rise: usize, gain: f64) -> Vec<f64> {
        let kernel: Vec<f64> = (0..60usize)
            .map(|k| match k.checked_sub(d) {
                Some(s) => {
                    let x = s as f64 / rise as f64;
                    gain * x * (1.0 - x).exp()
                }
                None => 0.0,
            })
            .collect();
        (0..u.len())
            .map(|t| (0..=t.min(59)).map(|k| kernel[k] * u[t - k]).sum())
            .collect()
    }

    fn probe_pair(du: &[f64], dq: &[f64], dof: usize) -> (RolloutRecord, RolloutRecord) {
        let n = du.len();
        let zeros = Signal::zeros(dof, n, 0.02);
        let rec = |u: Signal, q: Signal| RolloutRecord {
            q_ref: Signal::zeros(dof, n, 0.02),
            q,
            u_ffwd: u,
            u_fb: Signal::zeros(dof, n, 0.02),
            pressure: None,
            stats: skillmem_shared::rollout::RolloutStats::default(),
        };
        let many = |x: &[f64]| Signal::from_channels(&vec![x.to_vec(); dof], 0.02).expect("equal");
        (rec(zeros.clone(), zeros), rec(many(du), many(dq)))
    }

    proptest! {
        /// The probe finds the lag at which a pulse response peaks (its
        /// transport delay plus its rise), to a step (a bump 3 steps wide
        /// does not resolve single taps under the ridge), also when the two
        /// averages started from different states: an offset and a drift
        /// over the rollout. (The estimator before, with a lag-0 tap and the
        /// offset taken before the onset, read 0 here: d = 1, rise = 1,
        /// drift 0.6.)
        #[test]
        fn pulse_delay_finds_the_peak_through_an_offset_and_a_drift(
            d in 1usize..8,
            rise in 1usize..5,
            gain in 0.05f64..2.0,
            offset in -1.0f64..1.0,
            drift in -2.0f64..2.0,
        ) {
            let n = 150;
            let du = bump(n, 3.0);
            let clean = respond(&du, d, rise, gain);
            let scale = clean.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let dq: Vec<f64> = clean
                .iter()
                .enumerate()
                .map(|(t, v)| v + scale * (offset + drift * t as f64 / n as f64))
                .collect();
            let (a, b) = probe_pair(&du, &dq, 2);
            let read = pulse_delay(&a, &b, 20).expect("a peak past the first tap");
            prop_assert!(read.abs_diff(d + rise) <= 1, "read {read}, peak at {}", d + rise);
        }
    }

    /// A response one step after the pulse is no reading (the first causal
    /// tap), the same two steps after it is read exactly, and no change in
    /// the feed-forward is no reading.
    #[test]
    fn pulse_delay_refuses_a_peak_at_the_first_tap_and_no_change() {
        let n = 120;
        let du = bump(n, 3.0);
        // Δq is Δu one step later: the peak is at tap 1.
        let dq: Vec<f64> = (0..n)
            .map(|t| if t > 0 { du[t - 1] } else { 0.0 })
            .collect();
        let (a, b) = probe_pair(&du, &dq, 1);
        assert_eq!(pulse_delay(&a, &b, 20), None);
        // The same a step later is read.
        let dq: Vec<f64> = (0..n)
            .map(|t| if t > 1 { du[t - 2] } else { 0.0 })
            .collect();
        let (a, b) = probe_pair(&du, &dq, 1);
        assert_eq!(pulse_delay(&a, &b, 20), Some(2));
        assert_eq!(pulse_delay(&a, &a, 20), None);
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

    /// A probe's reading is the prior and keeps its provenance, and a
    /// history journalled before the correlation lag existed still reads.
    #[test]
    fn the_history_reports_which_probe_reading_it_holds() {
        for source in [DelaySource::Probe, DelaySource::ProbeCorrelation] {
            let mut h = DelayHistory::default();
            h.record(DelayEstimate::new(11, 1.0 / 30.0, source));
            let p = h.prior().expect("a probe");
            assert_eq!((p.steps, p.source), (11, source));
        }
        let old: DelayHistory =
            serde_json::from_str(r#"{"steps":[10],"period_s":0.0333,"probed":true}"#)
                .expect("an old history");
        assert_eq!(old.prior().map(|p| p.source), Some(DelaySource::Probe));
    }
}
