//! Robot models: task τ → joint reference, plant, controller, rollout.
//!
//! A [`Robot`] owns what only the robot side knows: its task space, its
//! kinematics (how τ becomes a joint reference q̃(t)), its timing (control
//! period Δ and feedback ticks per period), the sizes of its commands and
//! sensors ([`Layout`]), the per-rollout set-up a task implies (arm2: the
//! load), and a factory for the [`Station`] the control loop drives. The
//! learner sees only τ, θ and rollout records; the edge's node, its control
//! loop and the in-process runner are generic over this trait.
//! [`arm2::Arm2Robot`] is the compliant 2-DOF arm of the paper's §III-A.

pub mod affetto;
pub mod arm2;
pub mod shapes;

use skillmem_shared::dmp::DmpConfigError;
use skillmem_shared::task::{Task, TaskError, TaskSpace};
use thiserror::Error;

use crate::plant::PlantFault;
use crate::rollout::{Layout, RolloutError};
use crate::station::Station;
use crate::trajectory::JointTrajectory;

/// Why a robot could not run a task.
#[derive(Debug, Error)]
pub enum RobotError {
    /// τ outside the task space.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// No joint reference for τ (e.g. the path leaves the workspace).
    #[error("no joint reference: {0}")]
    Reference(String),
    /// θ does not fit this robot or the DMP.
    #[error("θ is {dof} × {per_dof}, this robot needs {want_dof} × {want_per_dof}")]
    Theta {
        /// DOF of θ.
        dof: usize,
        /// Parameters per DOF of θ.
        per_dof: usize,
        /// The robot's DOF.
        want_dof: usize,
        /// The DMP's parameters per DOF.
        want_per_dof: usize,
    },
    /// Reference and feed-forward do not fit together.
    #[error(transparent)]
    Rollout(#[from] RolloutError),
    /// θ cannot be decoded at this control period.
    #[error(transparent)]
    Dmp(#[from] DmpConfigError),
    /// The plant failed during the rollout.
    #[error("plant fault: {0}")]
    Fault(#[from] PlantFault),
}

/// A robot model: what the edge and the in-process runner need to turn
/// (τ, θ) into a rollout.
pub trait Robot: Clone + Send + Sync + 'static {
    /// Per-rollout set-up of its station.
    type Setup: Clone + Send + 'static;
    /// The plant and controller the control loop drives.
    type Station: Station<Setup = Self::Setup>;

    /// What the status reports as the plant, e.g. `"arm2 (simulated)"`.
    fn describe(&self) -> String;
    /// The task space τ.
    fn task_space(&self) -> TaskSpace;
    /// DOF, command values and pressure readings.
    fn layout(&self) -> Layout;
    /// Control period Δ in s (the feed-forward's and the record's rate).
    fn control_period_s(&self) -> f64;
    /// Feedback ticks per control period.
    fn substeps(&self) -> usize;
    /// Control samples of a rollout of `task` (τ already validated).
    fn control_samples(&self, task: &Task) -> usize;
    /// The components of τ the joint reference depends on, as bits (the
    /// reference cache's key; arm2: the shape, not the load).
    fn reference_key(&self, task: &Task) -> Vec<u64>;
    /// The joint reference of `task` at the feedback rate.
    fn reference(&self, task: &Task) -> Result<JointTrajectory, RobotError>;
    /// The station's set-up for `task`.
    fn setup(&self, task: &Task) -> Self::Setup;
    /// A new station (plant and controller) of this robot.
    fn station(&self) -> Self::Station;

    /// Controlled DOF.
    fn dof(&self) -> usize {
        self.layout().dof
    }
    /// Feedback tick period in s.
    fn tick_period_s(&self) -> f64 {
        self.control_period_s() / self.substeps() as f64
    }
}
