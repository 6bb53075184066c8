//! Feedback controllers: `u = u_fb + u_ffwd`, saturated (paper Fig. 3-⑥/⑦).
//!
//! A [`FeedbackController`] computes the total command from the reference, the
//! sensed state and the feed-forward sample, so that its anti-windup sees the
//! real actuator saturation. The PID of the compliant arm ([`pid::Pid`]) is one
//! implementation; Affetto's PIDF (pressure-difference feedback, antagonistic
//! valve commands) is the next.

pub mod pid;

use crate::plant::Sensed;

/// A controller stepped once per feedback period; no allocation, no locks.
pub trait FeedbackController {
    /// Number of DOF.
    fn dof(&self) -> usize;

    /// Bumpless start: clears the state and preloads the integrators so that at
    /// zero error and zero velocity the command equals `hold` (the torques that
    /// held the start pose before the rollout).
    fn reset(&mut self, hold: &[f64]);

    /// Writes the total command `u_fb + u_ffwd`, saturated, into `out` and
    /// returns true when any DOF saturated.
    fn command(
        &mut self,
        q_ref: &[f64],
        qd_ref: &[f64],
        sensed: &Sensed,
        u_ffwd: &[f64],
        out: &mut [f64],
    ) -> bool;
}
