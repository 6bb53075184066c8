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

use crate::signal::Signal;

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
