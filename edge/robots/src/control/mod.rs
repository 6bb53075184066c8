//! Feedback controllers: `u = u_fb + u_ffwd`, saturated (paper Fig. 3-⑥/⑦).
//!
//! A [`FeedbackController`] computes the actuator commands from the
//! reference, the sensed state and the feed-forward sample, so that its
//! anti-windup sees the real actuator saturation. It also reports its own
//! share `u_fb` per DOF, in the feed-forward's units, such that `u_fb + u_ffwd`
//! is what reached the actuators after saturation (arm2: the torque; PIDF: the
//! commanded pressure difference `a − b`). The PID of the compliant arm
//! ([`pid::Pid`]) is one implementation; Affetto's PIDF (pressure-difference
//! feedback, antagonistic valve commands) another.

pub mod pid;
pub mod pidf;

use crate::plant::Sensed;

/// A controller stepped once per feedback period; no allocation, no locks.
pub trait FeedbackController {
    /// Number of DOF.
    fn dof(&self) -> usize;

    /// Number of actuator commands it writes (arm2: one per DOF).
    fn actuators(&self) -> usize {
        self.dof()
    }

    /// Bumpless start: clears the state and preloads the integrators so that at
    /// zero error and zero velocity the command equals `hold` (the torques that
    /// held the start pose before the rollout; a controller without such a
    /// preload ignores it).
    fn reset(&mut self, hold: &[f64]);

    /// Writes the actuator commands, saturated, into `out`
    /// ([`FeedbackController::actuators`] values) and the feedback share per
    /// DOF into `u_fb`; returns true when any actuator saturated.
    fn command(
        &mut self,
        q_ref: &[f64],
        qd_ref: &[f64],
        sensed: &Sensed,
        u_ffwd: &[f64],
        u_fb: &mut [f64],
        out: &mut [f64],
    ) -> bool;
}
