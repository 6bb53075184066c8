//! Learner → edge: rollout commands, and the queries an edge answers.
//!
//! (The other learner → edge flow, model versions, carries
//! [`crate::model::ElmModel`] itself.)

use serde::{Deserialize, Serialize};

use crate::dmp::{DmpConfig, Theta};
use crate::task::Task;

/// Identifies one rollout: the learner's session and a sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct RolloutId {
    /// Learner session (random per learner start).
    pub session: u64,
    /// Sequence number within the session.
    pub seq: u64,
}

/// Execute task τ with feed-forward parameters θ, then report the record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutCommand {
    /// Echoed in the report.
    pub id: RolloutId,
    /// The task.
    pub task: Task,
    /// DMP parameters of the feed-forward signal.
    pub theta: Theta,
    /// The DMP that decodes θ (the skill's).
    pub dmp: DmpConfig,
}

/// Ask an edge to execute τ with θ = PS(τ) from its local model copy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExecRequest {
    /// The task.
    pub task: Task,
}

/// Ask the learner for θ = PS(τ).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictRequest {
    /// The task.
    pub task: Task,
}
