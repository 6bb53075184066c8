//! What a learner is doing, as JSON on `skillmem/<skill>/learner/<id>/progress`
//! ([`crate::keys::progress`]): for a live view (`skillmem-learner view`,
//! Foxglove) or any zenoh client, in any language.
//!
//! One JSON object per message, told apart by `"kind"`:
//!
//! ```text
//! {"kind": "rollout", "learner", "edge", "task": [τ…], "rollout": j (from 1),
//!  "mse", "delay_s"}                                  one per ILC rollout
//! {"kind": "task", "learner", "edge", "n" (from 1, in consolidation order),
//!  "task": [τ…], "rollouts", "first_mse", "best_mse",
//!  "stop": "Tolerance"|"Stalled"|"Cap"|"Floor", "delay_s", "delay_source",
//!  "model_version"}                                   one per consolidated task
//! {"kind": "test", "learner", "model_version", "samples", "test_mse",
//!  "per_task": [MSE per test task, in the skill's test-set order]}
//!                                                     where a session evaluates
//! ```
//!
//! MSE in the skill's unit (rad² for arm2, %² for Affetto); τ in the
//! skill's task axes (arm2: shape, load kg; Affetto: shape, duration s).

use serde::{Deserialize, Serialize};

/// One progress message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Progress {
    /// An ILC rollout's outcome.
    Rollout {
        /// The learner.
        learner: String,
        /// The edge that ran it.
        edge: String,
        /// τ.
        task: Vec<f64>,
        /// Its index in the task's ILC run, from 1 (1: θ₀ = PS(τ)).
        rollout: usize,
        /// Its MSE.
        mse: f64,
        /// The task's delay estimate then, s.
        delay_s: f64,
    },
    /// A task learnt and consolidated.
    Task {
        /// The learner.
        learner: String,
        /// The edge that learnt it.
        edge: String,
        /// Its place in the session's consolidations, from 1.
        n: usize,
        /// τ.
        task: Vec<f64>,
        /// Rollouts, the first included.
        rollouts: usize,
        /// The first rollout's MSE (θ₀ = PS(τ)).
        first_mse: f64,
        /// The best rollout's MSE (its θ consolidated).
        best_mse: f64,
        /// Why the ILC stopped.
        stop: String,
        /// The delay used, s.
        delay_s: f64,
        /// Where that delay came from (`Probe`, `InputOutput`, …).
        delay_source: String,
        /// The model version after the consolidation.
        model_version: u64,
    },
    /// The test set's MSE under one model version.
    Test {
        /// The learner.
        learner: String,
        /// The model version.
        model_version: u64,
        /// Samples in it.
        samples: u64,
        /// The test-set mean.
        test_mse: f64,
        /// Per test task, in the skill's test-set order.
        per_task: Vec<f64>,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schema the module doc gives is the JSON's.
    #[test]
    fn the_json_is_the_documented_schema() {
        let r = Progress::Rollout {
            learner: "l".into(),
            edge: "e".into(),
            task: vec![0.5, 1.6],
            rollout: 2,
            mse: 1.5,
            delay_s: 0.333,
        };
        let v: serde_json::Value = serde_json::to_value(&r).expect("json");
        assert_eq!(v["kind"], "rollout");
        for key in ["learner", "edge", "task", "rollout", "mse", "delay_s"] {
            assert!(v.get(key).is_some(), "{key} in {v}");
        }
        let back: Progress = serde_json::from_value(v).expect("back");
        assert_eq!(back, r);
        let t = Progress::Test {
            learner: "l".into(),
            model_version: 3,
            samples: 3,
            test_mse: 0.1,
            per_task: vec![0.1],
        };
        assert_eq!(serde_json::to_value(&t).expect("json")["kind"], "test");
    }
}
