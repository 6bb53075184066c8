//! Status replies, sent as JSON so that any zenoh client can read them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::LoopTiming;

/// What an edge is doing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeState {
    /// No rollout running or queued.
    #[default]
    Idle,
    /// A rollout running or queued.
    Busy,
    /// After a plant fault: the plant holds its safe state until the next rollout.
    Safe,
}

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
    /// The learner whose session the edge follows (`None`: no model yet).
    #[serde(default)]
    pub model_learner: Option<String>,
    /// That learner's session (its [`LearnerStatus::session`]; 0: no model yet).
    #[serde(default)]
    pub model_session: u64,
    /// Rollouts executed.
    pub rollouts: u64,
    /// What the edge is doing (`"idle"`, `"busy"` or `"safe"` in the JSON).
    pub state: EdgeState,
    /// The plant can run a rollout now: a simulated plant always; a
    /// network plant once its robot's sensor packets arrive again after a
    /// time-out (false before the first packet). A learner retries a
    /// faulted rollout when it reads true.
    #[serde(default = "ready")]
    pub plant_ready: bool,
    /// Pacing (`realtime` or `max`) and the scheduling obtained.
    pub scheduling: String,
    /// Loop timing.
    pub timing: LoopTiming,
    /// Rollouts ended by a plant fault (the plant then went to its safe state).
    #[serde(default)]
    pub faults: u64,
    /// The last plant fault, if any.
    #[serde(default)]
    pub last_fault: Option<String>,
    /// Datagrams from the robot that were not sensor packets (network plants).
    #[serde(default)]
    pub malformed_packets: u64,
    /// Sensor packets received (network plants).
    #[serde(default)]
    pub sensor_packets: u64,
    /// Datagrams refused because they came from another address than the
    /// robot's (network plants): a host that is not the robot talking.
    #[serde(default)]
    pub packets_wrong_source: u64,
    /// Sensor packets byte for byte equal to the one before (network
    /// plants): the network's duplicates, or a robot whose readings held.
    #[serde(default)]
    pub repeated_packets: u64,
    /// Control ticks without a fresh sensor packet (network plants): loss,
    /// or a late packet; the controller reused the last reading.
    #[serde(default)]
    pub sensor_gaps: u64,
    /// Messages refused, by reason: `undecodable`, `skill`, `shape`,
    /// `not_finite`, `magnitude`, `weights` (a model's input layer is not
    /// its seed's), `learner_not_alive`, `session`, `stale` (models),
    /// `refused` (a command the robot cannot run).
    #[serde(default)]
    pub rejected: BTreeMap<String, u64>,
    /// Records of finished rollouts held while nobody subscribes to them
    /// (the learner or the router away); sent when a subscriber is back.
    #[serde(default)]
    pub records_held: u64,
    /// Records dropped because more were held than the edge keeps.
    #[serde(default)]
    pub records_dropped: u64,
}

fn ready() -> bool {
    true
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
    /// Its session (on every model it publishes; new at each start).
    #[serde(default)]
    pub session: u64,
    /// Rollout reports refused, by reason: `undecodable`, `impostor` (put
    /// on another edge's key, or naming another edge than the one
    /// commanded), `shape` and `not_finite` (a record the ILC cannot use),
    /// `unsolicited` (no rollout of this learner waits for it: late, of an
    /// earlier session, or invented).
    #[serde(default)]
    pub rejected: BTreeMap<String, u64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The state is a lowercase string in the JSON any client reads.
    #[test]
    fn the_state_reads_as_a_word_in_json() {
        for (state, word) in [
            (EdgeState::Idle, "\"idle\""),
            (EdgeState::Busy, "\"busy\""),
            (EdgeState::Safe, "\"safe\""),
        ] {
            assert_eq!(serde_json::to_string(&state).expect("json"), word);
            assert_eq!(
                serde_json::from_str::<EdgeState>(word).expect("back"),
                state
            );
        }
        assert!(serde_json::from_str::<EdgeState>("\"asleep\"").is_err());
    }
}
