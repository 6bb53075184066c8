//! θ in the reference's time: the skill memory's output, a feed-forward
//! signal shifted back by the loop's delay.
//!
//! A feed-forward that acts through a delay of d control steps must lead
//! the reference by d: `u[k] ≈ F(q̃, k + d)`. Its DMP parameters θ live on
//! the phase k / len of a rollout of `len` samples, so two durations of one
//! shape differ by the lead as well as by the motion: d / len is 0.13 of a
//! 1.6 s Affetto task (2.6 s with its rests) and 0.012 of a 26.6 s one.
//! Shifted back, `ũ[k] = u[k − d]` is aligned with the reference at every
//! duration, and a memory fitted on ũ interpolates between durations
//! without blending leads (issue 15: `experiment memory --align`,
//! `docs/memory.md`).
//!
//! [`shift`] maps θ to the parameters of its signal shifted by `ticks`:
//! `v[k] = u[clamp(k + ticks, 0, len − 1)]` with `u = D θ` and `θ' = P v`
//! ([`DmpMap`]'s decode and least-squares fit), each DOF alike. `ticks < 0`
//! delays the signal (θ → θ̃, [`Lead::to_reference`]), `ticks > 0` advances
//! it (θ̃ → θ, [`Lead::to_played`]). The samples pushed past either end
//! repeat the end's value (the rests hold the signal there), so the two are
//! inverse up to those d samples and the DMP's fit.
//!
//! A [`Lead`] names the delay (s) and how long a task's rollout is: `len =
//! round((fixed_s + τ[duration_axis]) / period_s)` (Affetto: 1 s of rests
//! plus the task's duration at 30 Hz; arm2: a fixed 4 s at 50 Hz).

use serde::{Deserialize, Serialize};

use super::{DmpConfig, DmpMap, Theta};
use crate::task::Task;

/// θ's signal shifted by `ticks` control steps and fitted again (module doc).
#[must_use]
pub fn shift(theta: &Theta, map: &DmpMap, ticks: isize) -> Theta {
    let len = map.len();
    let mut out = Theta::zeros(theta.dof(), theta.per_dof());
    if len == 0 {
        return out;
    }
    let mut u = vec![0.0; len];
    let mut v = vec![0.0; len];
    let last = len as isize - 1;
    for j in 0..theta.dof() {
        map.decode_dof(theta.of_dof(j), &mut u);
        for (k, vk) in v.iter_mut().enumerate() {
            let src = (k as isize + ticks).clamp(0, last);
            *vk = u[src as usize];
        }
        map.encode_dof(&v, out.of_dof_mut(j));
    }
    out
}

/// The skill memory's lead: its θ are kept in the reference's time, shifted
/// by `seconds` (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lead {
    /// The lead, s (the loop's delay).
    pub seconds: f64,
    /// The control period, s.
    pub period_s: f64,
    /// A rollout's length beside its task's duration, s.
    pub fixed_s: f64,
    /// The task axis that holds the motion's duration in s, if any.
    pub duration_axis: Option<usize>,
}

impl Lead {
    /// The lead in control steps.
    #[must_use]
    pub fn ticks(&self) -> isize {
        (self.seconds / self.period_s).round() as isize
    }

    /// Control samples of a rollout of `task`.
    #[must_use]
    pub fn samples(&self, task: &Task) -> usize {
        let motion = self
            .duration_axis
            .and_then(|a| task.0.get(a).copied())
            .unwrap_or(0.0);
        ((self.fixed_s + motion) / self.period_s).round().max(0.0) as usize
    }

    /// Why this lead cannot be used: a period or length that is not finite
    /// and positive, or a lead that is negative or not finite.
    pub fn check(&self) -> Result<(), String> {
        if !(self.period_s.is_finite() && self.period_s > 0.0) {
            return Err(format!(
                "lead.period_s = {}: must be finite and > 0",
                self.period_s
            ));
        }
        if !(self.seconds.is_finite() && self.seconds >= 0.0) {
            return Err(format!(
                "lead.seconds = {}: must be finite and ≥ 0",
                self.seconds
            ));
        }
        if !(self.fixed_s.is_finite() && self.fixed_s >= 0.0) {
            return Err(format!(
                "lead.fixed_s = {}: must be finite and ≥ 0",
                self.fixed_s
            ));
        }
        Ok(())
    }

    fn shifted(&self, dmp: &DmpConfig, task: &Task, theta: &Theta, ticks: isize) -> Theta {
        match DmpMap::new(dmp, self.samples(task), self.period_s) {
            Ok(map) if ticks != 0 => shift(theta, &map, ticks),
            _ => theta.clone(),
        }
    }

    /// θ̃: `theta`'s signal delayed by the lead, in the reference's time.
    #[must_use]
    pub fn to_reference(&self, dmp: &DmpConfig, task: &Task, theta: &Theta) -> Theta {
        self.shifted(dmp, task, theta, -self.ticks())
    }

    /// θ: `aligned`'s signal advanced by the lead, to be played.
    #[must_use]
    pub fn to_played(&self, dmp: &DmpConfig, task: &Task, aligned: &Theta) -> Theta {
        self.shifted(dmp, task, aligned, self.ticks())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(len: usize) -> DmpMap {
        DmpMap::new(&DmpConfig::default(), len, 0.02).expect("valid")
    }

    /// A smooth signal's θ shifted by −d then +d gives back its signal
    /// away from the ends, and a shift by 0 is the DMP's fit of itself.
    #[test]
    fn a_shift_and_its_inverse_give_back_the_signal_inside() {
        let m = map(200);
        let u: Vec<f64> = (0..200)
            .map(|k| (k as f64 / 200.0 * std::f64::consts::PI).sin().powi(2))
            .collect();
        let mut theta = Theta::zeros(1, m.config().params_per_dof());
        m.encode_dof(&u, theta.of_dof_mut(0));
        let mut fit = vec![0.0; 200];
        m.decode_dof(theta.of_dof(0), &mut fit);
        let back = shift(&shift(&theta, &m, -10), &m, 10);
        let mut b = vec![0.0; 200];
        m.decode_dof(back.of_dof(0), &mut b);
        let err = (20..180).map(|k| (b[k] - fit[k]).abs()).fold(0.0, f64::max);
        assert!(err < 0.02, "max error {err}");
        let same = shift(&theta, &m, 0);
        let mut s = vec![0.0; 200];
        m.decode_dof(same.of_dof(0), &mut s);
        let err0 = (0..200).map(|k| (s[k] - fit[k]).abs()).fold(0.0, f64::max);
        assert!(err0 < 1e-6, "shift by 0: {err0}");
    }

    /// Delaying by d moves the signal's peak d samples later.
    #[test]
    fn a_negative_shift_delays_the_peak() {
        let m = map(300);
        let u: Vec<f64> = (0..300)
            .map(|k| (-((k as f64 - 120.0) / 25.0).powi(2)).exp())
            .collect();
        let mut theta = Theta::zeros(1, m.config().params_per_dof());
        m.encode_dof(&u, theta.of_dof_mut(0));
        let late = shift(&theta, &m, -15);
        let mut v = vec![0.0; 300];
        m.decode_dof(late.of_dof(0), &mut v);
        let peak = (0..300).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
        assert!((130..=140).contains(&peak), "peak at {peak}");
    }

    /// A lead's length follows the task's duration axis, and a lead of 0
    /// changes nothing.
    #[test]
    fn a_lead_measures_the_rollout_and_zero_is_the_identity() {
        let lead = Lead {
            seconds: 1.0 / 3.0,
            period_s: 1.0 / 30.0,
            fixed_s: 1.0,
            duration_axis: Some(1),
        };
        assert_eq!(lead.ticks(), 10);
        assert_eq!(lead.samples(&Task(vec![0.5, 1.6])), 78);
        assert!(lead.check().is_ok());
        let dmp = DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        };
        let theta = Theta::from_values(1, 22, (0..22).map(|i| i as f64).collect()).expect("θ");
        let zero = Lead {
            seconds: 0.0,
            ..lead
        };
        let task = Task(vec![0.5, 8.0]);
        assert_eq!(zero.to_played(&dmp, &task, &theta), theta);
        assert!(Lead {
            period_s: 0.0,
            ..lead
        }
        .check()
        .is_err());
    }
}
