//! Edge → learner: rollout reports and loop timing.

use serde::{Deserialize, Serialize};

use super::{NodeId, RolloutId};
use crate::rollout::RolloutRecord;

/// Timing of an edge's control loop since it started, in µs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LoopTiming {
    /// Nominal tick period.
    pub period_us: u64,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks that finished after the next deadline.
    pub overruns: u64,
    /// |wake-up − deadline|, median.
    pub period_error_p50_us: u64,
    /// |wake-up − deadline|, 99th percentile.
    pub period_error_p99_us: u64,
    /// |wake-up − deadline|, maximum.
    pub period_error_max_us: u64,
    /// Compute time of one tick, median.
    pub tick_p50_us: u64,
    /// Compute time of one tick, 99th percentile.
    pub tick_p99_us: u64,
    /// Compute time of one tick, maximum.
    pub tick_max_us: u64,
}

/// How a commanded rollout ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
// The record is moved, not copied, and boxing it would change nothing on
// the wire; the size difference is the record's own.
#[allow(clippy::large_enum_variant)]
pub enum RolloutOutcome {
    /// It ran; the record.
    Done(RolloutRecord),
    /// It could not run, and why (bad τ or θ, busy edge, …): the same
    /// command would fail again.
    Failed(String),
    /// It started and the plant failed during it (e.g. the robot's sensor
    /// packets stopped); the plant went to its safe state. Transient: the
    /// same command may run once the plant is back ([`EdgeStatus::plant_ready`]).
    ///
    /// [`EdgeStatus::plant_ready`]: super::EdgeStatus::plant_ready
    Faulted(String),
}

/// The answer to a rollout command (or to an exec request).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RolloutReport {
    /// The command's id (exec requests: session 0).
    pub id: RolloutId,
    /// The edge that ran it.
    pub edge: NodeId,
    /// Model version the edge held (for exec requests: the one used).
    pub model_version: u64,
    /// Result.
    pub outcome: RolloutOutcome,
    /// Loop timing at the end of the rollout.
    pub timing: LoopTiming,
}
