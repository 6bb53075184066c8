//! The channels of a recording (`--record`, MCAP) and of the live view
//! (`skillmem-learner view`, Foxglove WebSocket): one set of topic names,
//! JSON messages and JSON Schemas, so that one Foxglove layout
//! (`deploy/foxglove/skillmem.json`) serves both.
//!
//! | topic | one message per | fields |
//! |---|---|---|
//! | `/<robot>/q_ref`, `/<robot>/q`, `/<robot>/u_ffwd`, `/<robot>/u_fb` | rollout | `rep` (`null` for the zero feed-forward baseline, outside experiments and in the view), `rollout` (1, 2, … over the run, or over what the view saw), `task`, `mse`, `period_s`, `values` (one array per DOF) |
//! | `/<robot>/pressure` | rollout of a plant that senses pressures (Affetto) | the same; `values` one array per chamber `[p_a1, p_b1, p_a2, …]`, kPa |
//! | `/learner/task` | consolidated training task | `rep` (`null` outside experiments), `n`, `edge` (`null` in process), `task`, `rollouts`, `first_mse`, `best_mse`, `stop`, `delay_s`, `delay_source`, `model_version` |
//! | `/learner/rollout` (view) | ILC rollout of a session | the learner's progress message ([`Progress::Rollout`]) |
//! | `/learner/test` (view) | test-set evaluation | [`Progress::Test`] |
//! | `/learner/model` (view) | model version | `learner`, `session`, `version`, `samples` |
//! | `/<edge>/status` (view) | status change of an edge | its JSON status ([`skillmem_shared::msg::EdgeStatus`]) |
//! | `/<edge>/timing` (view) | second of an edge's loop | its loop timing ([`skillmem_shared::msg::LoopTiming`]), µs |
//!
//! Units are the skill's (arm2: rad and N·m; Affetto: % of range and kPa).

use serde_json::{json, Value};
use skillmem_shared::msg::Progress;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;

/// The signal families of a rollout, each a channel; the last only where
/// the plant senses pressures.
pub const SIGNALS: [&str; 5] = ["q_ref", "q", "u_ffwd", "u_fb", "pressure"];

/// A record's signals in the order of [`SIGNALS`] (`None`: no pressures).
#[must_use]
pub fn signals_of(record: &RolloutRecord) -> [Option<&Signal>; SIGNALS.len()] {
    [
        Some(&record.q_ref),
        Some(&record.q),
        Some(&record.u_ffwd),
        Some(&record.u_fb),
        record.pressure.as_ref(),
    ]
}

/// Topic of the consolidated tasks.
pub const TASK_TOPIC: &str = "/learner/task";

/// A JSON Schema (draft 2020-12) of an object with `fields`, all required.
#[must_use]
pub fn schema(title: &str, fields: &[(&str, Value)]) -> Vec<u8> {
    let properties: serde_json::Map<String, Value> = fields
        .iter()
        .map(|(k, v)| ((*k).to_string(), v.clone()))
        .collect();
    let required: Vec<&str> = fields.iter().map(|(k, _)| *k).collect();
    serde_json::to_vec(&json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required,
    }))
    .unwrap_or_default()
}

fn num() -> Value {
    json!({"type": "number"})
}

fn tau() -> Value {
    json!({"type": "array", "items": {"type": "number"}})
}

/// Schema name and JSON Schema of a rollout's signal channel.
#[must_use]
pub fn signal_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.RolloutSignal";
    (
        name,
        schema(
            name,
            &[
                ("rep", json!({"type": ["integer", "null"]})),
                ("rollout", json!({"type": "integer"})),
                ("task", tau()),
                ("mse", num()),
                ("period_s", num()),
                (
                    "values",
                    json!({"type": "array", "items": {"type": "array", "items": {"type": "number"}}}),
                ),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/learner/task`.
#[must_use]
pub fn task_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.TaskReport";
    (
        name,
        schema(
            name,
            &[
                ("rep", json!({"type": ["integer", "null"]})),
                ("n", json!({"type": "integer"})),
                ("edge", json!({"type": ["string", "null"]})),
                ("task", tau()),
                ("rollouts", json!({"type": "integer"})),
                ("first_mse", num()),
                ("best_mse", num()),
                ("stop", json!({"type": "string"})),
                ("delay_s", num()),
                ("delay_source", json!({"type": "string"})),
                ("model_version", json!({"type": "integer"})),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/learner/rollout`.
#[must_use]
pub fn rollout_progress_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.RolloutProgress";
    let s = json!({"type": "string"});
    (
        name,
        schema(
            name,
            &[
                ("kind", json!({"const": "rollout"})),
                ("learner", s.clone()),
                ("edge", s),
                ("task", tau()),
                ("rollout", json!({"type": "integer"})),
                ("mse", num()),
                ("delay_s", num()),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/learner/test`.
#[must_use]
pub fn test_progress_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.TestProgress";
    (
        name,
        schema(
            name,
            &[
                ("kind", json!({"const": "test"})),
                ("learner", json!({"type": "string"})),
                ("model_version", json!({"type": "integer"})),
                ("samples", json!({"type": "integer"})),
                ("test_mse", num()),
                ("per_task", tau()),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/learner/model`.
#[must_use]
pub fn model_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.ModelVersion";
    (
        name,
        schema(
            name,
            &[
                ("learner", json!({"type": "string"})),
                ("session", json!({"type": "integer"})),
                ("version", json!({"type": "integer"})),
                ("samples", json!({"type": "integer"})),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/<edge>/status` (the fields every
/// edge's status has; the rest as the edge sends them).
#[must_use]
pub fn status_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.EdgeStatus";
    let int = json!({"type": "integer"});
    (
        name,
        schema(
            name,
            &[
                ("edge", json!({"type": "string"})),
                ("skill", json!({"type": "string"})),
                ("model_version", int.clone()),
                ("rollouts", int.clone()),
                ("state", json!({"enum": ["idle", "busy", "safe"]})),
                ("faults", int),
                ("timing", json!({"type": "object"})),
            ],
        ),
    )
}

/// Schema name and JSON Schema of `/<edge>/timing`.
#[must_use]
pub fn timing_schema() -> (&'static str, Vec<u8>) {
    let name = "skillmem.LoopTiming";
    let int = json!({"type": "integer"});
    let fields: Vec<(&str, Value)> = [
        "period_us",
        "ticks",
        "overruns",
        "period_error_p50_us",
        "period_error_p99_us",
        "period_error_max_us",
        "tick_p50_us",
        "tick_p99_us",
        "tick_max_us",
    ]
    .into_iter()
    .map(|k| (k, int.clone()))
    .collect();
    (name, schema(name, &fields))
}

/// A rollout signal's message.
#[must_use]
pub fn signal_json(rep: Option<usize>, rollout: u64, task: &[f64], mse: f64, s: &Signal) -> Value {
    let values: Vec<&[f64]> = (0..s.channels()).map(|j| s.channel(j)).collect();
    json!({"rep": rep, "rollout": rollout, "task": task, "mse": mse,
           "period_s": s.period_s(), "values": values})
}

/// A `/learner/task` message from a session's [`Progress::Task`] (`None`
/// for another kind).
#[must_use]
pub fn task_json_of_progress(p: &Progress) -> Option<Value> {
    match p {
        Progress::Task {
            n,
            edge,
            task,
            rollouts,
            first_mse,
            best_mse,
            stop,
            delay_s,
            delay_source,
            model_version,
            ..
        } => Some(json!({"rep": null, "n": n, "edge": edge, "task": task,
            "rollouts": rollouts, "first_mse": first_mse, "best_mse": best_mse,
            "stop": stop, "delay_s": delay_s, "delay_source": delay_source,
            "model_version": model_version})),
        _ => None,
    }
}
