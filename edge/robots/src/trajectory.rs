//! A joint reference trajectory at the feedback rate.
//!
//! `q` holds the desired joint positions q̃ and `qd` their velocities q̃̇ at every
//! feedback tick `t_i = i · period_s` (1 ms for arm2), for the whole rollout.
//! The rollout executor samples it every control period for the record.

use skillmem_shared::signal::Signal;

/// Desired joint positions and velocities at the feedback rate.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTrajectory {
    /// Desired positions q̃, one channel per DOF.
    pub q: Signal,
    /// Desired velocities q̃̇.
    pub qd: Signal,
}

impl JointTrajectory {
    /// A trajectory from positions; velocities by central differences
    /// (one-sided at the ends).
    #[must_use]
    pub fn from_positions(q: Signal) -> Self {
        let mut qd = Signal::zeros(q.channels(), q.len(), q.period_s());
        let h = q.period_s();
        let n = q.len();
        for j in 0..q.channels() {
            let x = q.channel(j);
            let v = qd.channel_mut(j);
            if n >= 2 {
                v[0] = (x[1] - x[0]) / h;
                v[n - 1] = (x[n - 1] - x[n - 2]) / h;
            }
            for i in 1..n.saturating_sub(1) {
                v[i] = (x[i + 1] - x[i - 1]) / (2.0 * h);
            }
        }
        Self { q, qd }
    }

    /// Number of DOF.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.q.channels()
    }

    /// Number of feedback ticks.
    #[must_use]
    pub fn ticks(&self) -> usize {
        self.q.len()
    }
}
