//! What one rollout (one execution of a task τ with a feed-forward θ) returns.
//!
//! Every signal is sampled at the control period Δ (20 ms for arm2, 1/30 s for
//! Affetto) and sample `n` belongs to `t_n = n Δ`:
//!
//! * `q_ref` — desired joint positions q̃(t_n) (rad for arm2, % of range for Affetto);
//! * `q` — joint positions the feedback controller saw at t_n (for arm2 the
//!   link-side angle `q_a + q_p` per DOF; for Affetto after the sensor filter);
//! * `u_ffwd` — the feed-forward command held during `[t_n, t_n + Δ)`;
//! * `u_fb` — the feedback command, averaged over `[t_n, t_n + Δ)`;
//! * `pressure` — where the plant measures them (Affetto), the chamber
//!   pressures `[p_a1, p_b1, p_a2, …]` in kPa at t_n, as the sensors reported
//!   them; `None` for a plant without pressure sensors (arm2).
//!
//! The ILC uses `q_ref − q` as its error and `u_ffwd` as the signal it improves.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::signal::Signal;

/// Why a rollout record cannot be learned from.
#[derive(Debug, Error, PartialEq)]
pub enum RecordError {
    /// A signal's shape is not that of the others (or not `dof` channels).
    #[error("{signal} is {channels} × {len}, expected {want_channels} × {want_len}")]
    Shape {
        /// The signal's name.
        signal: &'static str,
        /// Its channels.
        channels: usize,
        /// Its samples.
        len: usize,
        /// Channels expected.
        want_channels: usize,
        /// Samples expected (those of `q_ref`).
        want_len: usize,
    },
    /// A sample is NaN or infinite.
    #[error("{signal} holds a value that is not finite")]
    NotFinite {
        /// The signal's name.
        signal: &'static str,
    },
    /// A signal's period is not finite and positive, or not `q_ref`'s.
    #[error("{signal} has period {period_s} s, expected {want_s} s (finite, > 0)")]
    Period {
        /// The signal's name.
        signal: &'static str,
        /// Its period, s.
        period_s: f64,
        /// `q_ref`'s period, s.
        want_s: f64,
    },
}

impl RecordError {
    /// A short reason for counters (`shape`, `not_finite`).
    #[must_use]
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Shape { .. } | Self::Period { .. } => "shape",
            Self::NotFinite { .. } => "not_finite",
        }
    }
}

/// Counters of one rollout's execution.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RolloutStats {
    /// Feedback ticks executed.
    pub ticks: u64,
    /// Ticks at which the feedback command hit its output limit.
    pub saturated_ticks: u64,
    /// Feedback ticks the station spent bringing the robot to the start
    /// pose before the rollout (0 for a plant that is put there).
    pub homing_ticks: u64,
    /// RMS over joints of q̃(0) − q at the end of homing (the record's units).
    pub homing_rms: f64,
    /// The plant's own transport delay in this rollout, s, where the plant
    /// knows it (a simulator), else 0.
    pub plant_delay_s: f64,
}

/// The record of one rollout, at the control period.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutRecord {
    /// Desired joint positions q̃.
    pub q_ref: Signal,
    /// Measured joint positions q.
    pub q: Signal,
    /// Feed-forward command u_ffwd.
    pub u_ffwd: Signal,
    /// Feedback command u_fb (mean over each control period).
    pub u_fb: Signal,
    /// Chamber pressures, kPa, one channel per chamber (`None`: the plant
    /// has no pressure sensors).
    pub pressure: Option<Signal>,
    /// Execution counters.
    pub stats: RolloutStats,
}

impl RolloutRecord {
    /// Checks that a record is consistent in itself: `q_ref`, `q`, `u_ffwd`
    /// and `u_fb` are `dof` channels of one length ≥ 1 and one finite,
    /// positive period, the pressures (if any) of that length and period,
    /// every sample finite — what the ILC's indexing and the delay
    /// estimator assume. A record from the network is checked before it
    /// reaches them. Whether its length is the one the task should have is
    /// not checked here (the learner does not know it before the first
    /// record of a task).
    pub fn check(&self, dof: usize) -> Result<(), RecordError> {
        let want_len = self.q_ref.len().max(1);
        let want_s = self.q_ref.period_s();
        let mut signals = vec![
            ("q_ref", &self.q_ref, Some(dof)),
            ("q", &self.q, Some(dof)),
            ("u_ffwd", &self.u_ffwd, Some(dof)),
            ("u_fb", &self.u_fb, Some(dof)),
        ];
        if let Some(p) = &self.pressure {
            signals.push(("pressure", p, None));
        }
        for (signal, s, channels) in signals {
            let want_channels = channels.unwrap_or(s.channels());
            if s.channels() != want_channels || s.len() != want_len {
                return Err(RecordError::Shape {
                    signal,
                    channels: s.channels(),
                    len: s.len(),
                    want_channels,
                    want_len,
                });
            }
            if !(want_s.is_finite() && want_s > 0.0) || s.period_s() != want_s {
                return Err(RecordError::Period {
                    signal,
                    period_s: s.period_s(),
                    want_s,
                });
            }
            if s.as_slice().iter().any(|x| !x.is_finite()) {
                return Err(RecordError::NotFinite { signal });
            }
        }
        Ok(())
    }

    /// Joint-space tracking MSE: mean over joints and samples of `(q̃ − q)²`.
    #[must_use]
    pub fn mse(&self) -> f64 {
        self.q_ref.mse(&self.q)
    }

    /// The error signal `e = q̃ − q`.
    #[must_use]
    pub fn error(&self) -> Signal {
        let mut e = self.q_ref.clone();
        for (a, b) in e.as_mut_slice().iter_mut().zip(self.q.as_slice()) {
            *a -= b;
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(dof: usize, n: usize) -> RolloutRecord {
        let s = || Signal::zeros(dof, n, 0.02);
        RolloutRecord {
            q_ref: s(),
            q: s(),
            u_ffwd: s(),
            u_fb: s(),
            pressure: None,
            stats: RolloutStats::default(),
        }
    }

    #[test]
    fn a_consistent_record_passes_and_every_inconsistency_is_named() {
        assert_eq!(record(2, 50).check(2), Ok(()));
        let mut with_pressure = record(2, 50);
        with_pressure.pressure = Some(Signal::zeros(4, 50, 0.02));
        assert_eq!(with_pressure.check(2), Ok(()));

        let shape = |r: RolloutRecord, dof| match r.check(dof) {
            Err(RecordError::Shape { signal, .. }) => signal,
            other => panic!("{other:?}"),
        };
        assert_eq!(shape(record(2, 50), 3), "q_ref");
        assert_eq!(shape(record(2, 0), 2), "q_ref");
        let mut r = record(2, 50);
        r.q = Signal::zeros(2, 49, 0.02);
        assert_eq!(shape(r, 2), "q");
        let mut r = record(2, 50);
        r.u_fb = Signal::zeros(1, 50, 0.02);
        assert_eq!(shape(r, 2), "u_fb");
        let mut r = record(2, 50);
        r.pressure = Some(Signal::zeros(4, 10, 0.02));
        assert_eq!(shape(r, 2), "pressure");

        let mut r = record(2, 50);
        r.u_fb = Signal::zeros(2, 50, 0.01);
        assert!(matches!(
            r.check(2),
            Err(RecordError::Period { signal: "u_fb", .. })
        ));
        for period in [0.0, -0.02, f64::NAN] {
            let mut r = record(2, 50);
            r.q_ref = Signal::zeros(2, 50, period);
            assert_eq!(r.check(2).unwrap_err().reason(), "shape", "{period}");
        }

        let mut r = record(2, 50);
        r.u_ffwd.set(1, 7, f64::NAN);
        assert_eq!(r.check(2), Err(RecordError::NotFinite { signal: "u_ffwd" }));
        assert_eq!(r.check(2).unwrap_err().reason(), "not_finite");
    }
}
