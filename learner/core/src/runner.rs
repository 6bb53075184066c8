//! How the learner gets a rollout executed: the one capability it needs of a robot.
//!
//! The learner sends τ and θ and gets back a [`RolloutRecord`]. In the
//! in-process experiments a runner executes the robot model directly
//! (`skillmem_lab::experiment::local::LocalRunner`); across processes a runner sends the
//! command to an edge over zenoh and waits for the record.

use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;
use thiserror::Error;

/// A rollout that could not be executed, with the robot side's reason.
#[derive(Debug, Error)]
#[error("rollout failed")]
pub struct RunnerError(#[source] pub Box<dyn std::error::Error + Send + Sync>);

/// Executes one rollout of task τ with feed-forward parameters θ.
pub trait RolloutRunner {
    /// Runs τ with θ and returns the record at the control rate.
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError>;

    /// Runs independent rollouts (e.g. a test set), in order of `jobs`. The
    /// default runs them one after the other; a runner with several robots
    /// may run them at once.
    fn rollout_many(&mut self, jobs: &[(Task, Theta)]) -> Vec<Result<RolloutRecord, RunnerError>> {
        jobs.iter().map(|(t, th)| self.rollout(t, th)).collect()
    }
}
