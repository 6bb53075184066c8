//! One PD-type ILC update with DMP re-encoding (paper eq. 3, Fig. 3-⑤).
//!
//! For iteration j, per DOF, with the smoothed error ē = G ∗ (q̃ − q_j)
//! ([`crate::filter`]), the plant delay d in control steps and ē padded with
//! its last value past the end:
//!
//! ```text
//! u_{j+1}(t) = u_j(t) + k_P ē(t + d) + k_D [ē(t + d + 1) − ē(t + d)]
//! θ_{j+1}    = encode(u_{j+1})                  (the DMP fit is the Q-filter)
//! ```
//!
//! `u_j` is the feed-forward the edge actually played (from the record). Units
//! for arm2: e in rad, u in N·m, so `k_P` in N·m/rad and `k_D` in N·m/rad per
//! control step. Gains that worked on the arm2 prototype: `k_P ≈ 0.25–0.5 ×`
//! the feedback `k_P`, `k_D ≈ 8 × k_P`; on this project's arm2, k_D = 0
//! (ARCHITECTURE.md, "Decisions where the brief left room").

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{DmpMap, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;

use crate::filter::GaussianFilter;

/// ILC learning gains per DOF.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IlcGains {
    /// Proportional gains `k_P`, one per DOF (u per joint unit).
    pub kp: Vec<f64>,
    /// Derivative gains `k_D`, one per DOF (u per joint unit per control step).
    pub kd: Vec<f64>,
}

impl IlcGains {
    /// Every gain times `factor`.
    #[must_use]
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            kp: self.kp.iter().map(|g| g * factor).collect(),
            kd: self.kd.iter().map(|g| g * factor).collect(),
        }
    }
}

/// Preallocated buffers for ILC updates of one signal shape.
#[derive(Clone, Debug)]
pub struct IlcStep {
    filter: GaussianFilter,
    error: Vec<f64>,
    smoothed: Vec<f64>,
    u_next: Signal,
}

impl IlcStep {
    /// Buffers for updates with a Gaussian window of `window` control steps.
    #[must_use]
    pub fn new(window: usize) -> Self {
        Self {
            filter: GaussianFilter::new(window),
            error: Vec::new(),
            smoothed: Vec::new(),
            u_next: Signal::zeros(0, 0, 0.0),
        }
    }

    /// The next feed-forward signal `u_{j+1}` from a record, before encoding.
    /// `scale` multiplies both gains (the divergence guard halves it).
    pub fn next_signal(
        &mut self,
        record: &RolloutRecord,
        delay: usize,
        gains: &IlcGains,
        scale: f64,
    ) -> &Signal {
        let (dof, n) = (record.q.channels(), record.q.len());
        if self.u_next.channels() != dof || self.u_next.len() != n {
            self.u_next = Signal::zeros(dof, n, record.q.period_s());
            self.error.resize(n, 0.0);
            self.smoothed.resize(n, 0.0);
        }
        if n == 0 {
            return &self.u_next;
        }
        for j in 0..dof {
            for (t, e) in self.error.iter_mut().enumerate() {
                *e = record.q_ref.at(j, t) - record.q.at(j, t);
            }
            self.filter.apply(&self.error, &mut self.smoothed);
            let (kp, kd) = (scale * gains.kp[j], scale * gains.kd[j]);
            let last = n - 1;
            let u = record.u_ffwd.channel(j);
            let out = self.u_next.channel_mut(j);
            for t in 0..n {
                let e0 = self.smoothed[(t + delay).min(last)];
                let e1 = self.smoothed[(t + delay + 1).min(last)];
                out[t] = u[t] + kp * e0 + kd * (e1 - e0);
            }
        }
        &self.u_next
    }

    /// One ILC update: θ_{j+1} = encode(u_{j+1}).
    pub fn update(
        &mut self,
        record: &RolloutRecord,
        delay: usize,
        gains: &IlcGains,
        scale: f64,
        map: &DmpMap,
    ) -> Theta {
        let u = self.next_signal(record, delay, gains, scale);
        map.encode(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::rollout::RolloutStats;

    #[test]
    fn update_is_the_shifted_pd_law() {
        let n = 50;
        let q_ref: Vec<f64> = (0..n).map(|t| (t as f64 * 0.1).sin()).collect();
        let record = RolloutRecord {
            q_ref: Signal::from_channels(&[q_ref], 0.02).expect("one channel"),
            q: Signal::zeros(1, n, 0.02),
            u_ffwd: Signal::from_channels(&[vec![1.0; n]], 0.02).expect("one channel"),
            u_fb: Signal::zeros(1, n, 0.02),
            pressure: None,
            stats: RolloutStats::default(),
        };
        let gains = IlcGains {
            kp: vec![2.0],
            kd: vec![3.0],
        };
        let mut step = IlcStep::new(0); // no smoothing: ē = e
        let u = step.next_signal(&record, 4, &gains, 0.5).clone();
        let e = |t: usize| record.q_ref.at(0, t.min(n - 1));
        for t in 0..n {
            let want = 1.0 + 1.0 * e(t + 4) + 1.5 * (e(t + 5) - e(t + 4));
            assert!((u.at(0, t) - want).abs() < 1e-12);
        }
    }
}
