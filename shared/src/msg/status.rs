//! Status replies, sent as JSON so that any zenoh client can read them.

use serde::{Deserialize, Serialize};

use super::LoopTiming;

/// What an edge reports about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EdgeStatus {
    /// Edge name.
    pub edge: String,
    /// Skill.
    pub skill: String,
    /// Plant model or driver.
    pub plant: String,
    /// Version of the local model copy.
    pub model_version: u64,
    /// Rollouts executed.
    pub rollouts: u64,
    /// `idle` or `busy`.
    pub state: String,
    /// Pacing (`realtime` or `max`) and the scheduling obtained.
    pub scheduling: String,
    /// Loop timing.
    pub timing: LoopTiming,
}

/// What a learner reports about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnerStatus {
    /// Learner name.
    pub learner: String,
    /// Skill.
    pub skill: String,
    /// Current model version.
    pub model_version: u64,
    /// Samples consolidated.
    pub samples: u64,
    /// Live edges it sees.
    pub edges: Vec<String>,
}
