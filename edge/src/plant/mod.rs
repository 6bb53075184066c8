//! Plants: what the feedback controller drives.
//!
//! A [`Plant`] advances by one feedback period holding a command, and reports
//! what its sensors see. The simulated compliant arm ([`arm2::Arm2`]) is one
//! implementation; the pneumatic Affetto arm (simulated, and the real robot
//! behind its UDP protocol) are the next. The trait takes `&mut self` and
//! caller-owned buffers so that a step neither locks nor allocates.

pub mod arm2;

/// What the controller sees of the plant at one instant. Buffers are sized once
/// ([`Sensed::new`]) and refilled by [`Plant::sense`].
#[derive(Clone, Debug, PartialEq)]
pub struct Sensed {
    /// Controlled joint positions q (arm2: link-side angle `q_a + q_p`, rad).
    pub q: Vec<f64>,
    /// Velocity the controller damps (arm2: the actuated joint's own velocity
    /// `q̇_a`, rad/s).
    pub dq: Vec<f64>,
}

impl Sensed {
    /// Zeroed buffers for `dof` joints.
    #[must_use]
    pub fn new(dof: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            dq: vec![0.0; dof],
        }
    }
}

/// A plant stepped at the feedback rate.
pub trait Plant {
    /// Number of controlled DOF.
    fn dof(&self) -> usize;
    /// Feedback period in s: the time one [`Plant::step`] advances.
    fn period_s(&self) -> f64;
    /// Advances one feedback period holding `command` (one value per DOF).
    fn step(&mut self, command: &[f64]);
    /// Writes the current sensor readings into `out`.
    fn sense(&self, out: &mut Sensed);
}
