//! The live view: a running system's zenoh keys, bridged to the Foxglove
//! WebSocket protocol (the Foxglove SDK's server), on the channels of the
//! recordings ([`crate::channels`]), so that one layout
//! (`deploy/foxglove/skillmem.json`) opens a recording and a live session
//! alike.
//!
//! ```text
//! edge/*/cmd       (RolloutCommand)  → the τ of each rollout id (not shown)
//! edge/*/record    (RolloutReport)   → /<edge>/q_ref, q, u_ffwd, u_fb, pressure
//! learner/*/progress (JSON Progress) → /learner/rollout, /learner/task, /learner/test
//! model            (ElmModel)        → /learner/model (version, samples; not β)
//! status/*         (JSON EdgeStatus) → /<edge>/status
//! edge/*/telemetry (LoopTiming)      → /<edge>/timing
//! ```
//!
//! The view only subscribes: it publishes nothing on zenoh, so it attaches
//! to and detaches from a running session without the learner or the edges
//! knowing (an edge's records go to one more subscriber, from its comms
//! thread; its control loop does not see it). zenoh's callbacks hand each
//! sample to the bridge thread through a channel and return; the bridge
//! decodes, writes the JSON and logs it on the Foxglove channel, which the
//! SDK sends to every subscribed client.

use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use anyhow::Context as _;
use foxglove::{ChannelBuilder, Context, RawChannel, Schema, WebSocketServer};
use serde_json::{json, Value};
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{
    EdgeStatus, LoopTiming, NodeId, Progress, RolloutCommand, RolloutId, RolloutOutcome,
    RolloutReport,
};
use skillmem_shared::wire;
use skillmem_transport::{Handle, Node};

use crate::channels::{self, SIGNALS};

/// What a view counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewCounts {
    /// Rollout records bridged.
    pub records: u64,
    /// Progress messages bridged.
    pub progress: u64,
    /// Model versions bridged.
    pub models: u64,
    /// Status and timing messages bridged.
    pub status: u64,
    /// Samples that did not decode (skipped).
    pub undecodable: u64,
}

enum Sample {
    Command(RolloutCommand),
    Report(NodeId, RolloutReport),
    Progress(Vec<u8>),
    Model(ElmModel),
    Status(Vec<u8>),
    Timing(NodeId, LoopTiming),
    Undecodable,
}

/// Commands remembered for their τ (a rollout's record names only its id).
const COMMANDS_KEPT: usize = 4096;

/// The Foxglove side: the server's context and its channels.
struct Channels {
    ctx: Arc<Context>,
    fixed: HashMap<&'static str, Arc<RawChannel>>,
    per_edge: BTreeMap<String, Arc<RawChannel>>,
}

impl Channels {
    fn new(ctx: Arc<Context>) -> anyhow::Result<Self> {
        let mut c = Self {
            ctx,
            fixed: HashMap::new(),
            per_edge: BTreeMap::new(),
        };
        for (topic, (name, schema)) in [
            (channels::TASK_TOPIC, channels::task_schema()),
            ("/learner/rollout", channels::rollout_progress_schema()),
            ("/learner/test", channels::test_progress_schema()),
            ("/learner/model", channels::model_schema()),
        ] {
            let ch = c.build(topic, name, schema)?;
            c.fixed.insert(topic, ch);
        }
        Ok(c)
    }

    fn build(&self, topic: &str, name: &str, schema: Vec<u8>) -> anyhow::Result<Arc<RawChannel>> {
        ChannelBuilder::new(topic)
            .message_encoding("json")
            .schema(Schema::new(name, "jsonschema", schema))
            .context(&self.ctx)
            .build_raw()
            .with_context(|| format!("cannot open the channel {topic}"))
    }

    fn log_fixed(&self, topic: &str, v: &Value) {
        if let (Some(ch), Ok(bytes)) = (self.fixed.get(topic), serde_json::to_vec(v)) {
            ch.log(&bytes);
        }
    }

    /// Logs `bytes` on `/<edge>/<what>`, opening it with `schema` at first use.
    fn log_edge(
        &mut self,
        edge: &str,
        what: &str,
        schema: fn() -> (&'static str, Vec<u8>),
        bytes: &[u8],
    ) {
        let topic = format!("/{edge}/{what}");
        if !self.per_edge.contains_key(&topic) {
            let (name, s) = schema();
            match self.build(&topic, name, s) {
                Ok(ch) => {
                    self.per_edge.insert(topic.clone(), ch);
                }
                Err(e) => {
                    tracing::warn!("{e:#}");
                    return;
                }
            }
        }
        if let Some(ch) = self.per_edge.get(&topic) {
            ch.log(bytes);
        }
    }
}

/// The subscriptions of a view of `skill` on `node`, feeding `tx`.
fn subscribe(
    node: &Node,
    skill: &NodeId,
    tx: &mpsc::Sender<Sample>,
) -> anyhow::Result<Vec<Handle>> {
    let mut handles = Vec::new();
    let t = tx.clone();
    handles.push(
        node.subscribe(&keys::all_rollout_commands(skill), move |m| {
            let _ = t.send(m.map_or(Sample::Undecodable, Sample::Command));
        })?,
    );
    let t = tx.clone();
    handles.push(
        node.subscribe_keyed(&keys::all_rollout_reports(skill), move |key, m| {
            let s = match (keys::edge_of_report(key), m) {
                (Some(edge), Ok(r)) => Sample::Report(edge, r),
                _ => Sample::Undecodable,
            };
            let _ = t.send(s);
        })?,
    );
    let t = tx.clone();
    handles.push(node.subscribe_raw(&keys::all_progress(skill), move |json| {
        let _ = t.send(Sample::Progress(json));
    })?);
    let t = tx.clone();
    handles.push(node.subscribe(&keys::model(skill), move |m| {
        let _ = t.send(m.map_or(Sample::Undecodable, Sample::Model));
    })?);
    let t = tx.clone();
    handles.push(node.subscribe_raw(&keys::all_status(skill), move |json| {
        let _ = t.send(Sample::Status(json));
    })?);
    let t = tx.clone();
    handles.push(
        node.subscribe_keyed(&keys::all_telemetry(skill), move |key, m| {
            let s = match (keys::edge_of_key(key), m) {
                (Some(edge), Ok(timing)) => Sample::Timing(edge, timing),
                _ => Sample::Undecodable,
            };
            let _ = t.send(s);
        })?,
    );
    Ok(handles)
}

/// Bridges `skill`'s keys on `node` to a Foxglove WebSocket server on
/// `host:port` until `shutdown` is set; `on_start` gets the port bound
/// (0 asks the system for one).
pub fn run(
    node: &Node,
    skill: &NodeId,
    (host, port): (&str, u16),
    shutdown: &AtomicBool,
    on_start: impl FnOnce(u16),
) -> anyhow::Result<ViewCounts> {
    let ctx = Context::new();
    let mut out = Channels::new(ctx.clone())?;
    let server = WebSocketServer::new()
        .name(format!("skillmem {skill}"))
        .bind(host, port)
        .context(&ctx)
        .start_blocking()
        .with_context(|| format!("cannot start the Foxglove WebSocket server on {host}:{port}"))?;
    on_start(server.port());
    let (tx, rx) = mpsc::channel();
    let handles = subscribe(node, skill, &tx)?;
    drop(tx);
    let mut counts = ViewCounts::default();
    let mut tasks: HashMap<RolloutId, Vec<f64>> = HashMap::new();
    let mut order: std::collections::VecDeque<RolloutId> = std::collections::VecDeque::new();
    let mut rollout = 0u64;
    while !shutdown.load(Ordering::Relaxed) {
        let sample = match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(s) => s,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        match sample {
            Sample::Command(cmd) => {
                if tasks.insert(cmd.id, cmd.task.0).is_none() {
                    order.push_back(cmd.id);
                }
                while order.len() > COMMANDS_KEPT {
                    if let Some(old) = order.pop_front() {
                        tasks.remove(&old);
                    }
                }
            }
            Sample::Report(edge, report) => {
                let RolloutOutcome::Done(record) = report.outcome else {
                    continue;
                };
                if record.check(record.q.channels()).is_err() {
                    counts.undecodable += 1;
                    continue;
                }
                rollout += 1;
                counts.records += 1;
                let task = tasks.get(&report.id).cloned().unwrap_or_default();
                let mse = record.mse();
                let signals = channels::signals_of(&record);
                for (name, s) in SIGNALS.iter().zip(signals) {
                    let Some(s) = s else { continue };
                    let v = channels::signal_json(None, rollout, &task, mse, s);
                    if let Ok(bytes) = serde_json::to_vec(&v) {
                        out.log_edge(edge.as_str(), name, channels::signal_schema, &bytes);
                    }
                }
            }
            Sample::Progress(json) => match wire::from_json::<Progress>(&json) {
                Ok(p) => {
                    counts.progress += 1;
                    match &p {
                        Progress::Task { .. } => {
                            if let Some(v) = channels::task_json_of_progress(&p) {
                                out.log_fixed(channels::TASK_TOPIC, &v);
                            }
                        }
                        Progress::Rollout { .. } => {
                            out.log_fixed("/learner/rollout", &json!(p));
                        }
                        Progress::Test { .. } => out.log_fixed("/learner/test", &json!(p)),
                    }
                }
                Err(_) => counts.undecodable += 1,
            },
            Sample::Model(m) => {
                counts.models += 1;
                out.log_fixed(
                    "/learner/model",
                    &json!({"learner": m.learner, "session": m.session,
                            "version": m.version, "samples": m.samples}),
                );
            }
            // A learner's status shares the key space; it is not shown.
            Sample::Status(json) => {
                if let Ok(s) = wire::from_json::<EdgeStatus>(&json) {
                    counts.status += 1;
                    out.log_edge(&s.edge, "status", channels::status_schema, &json);
                }
            }
            Sample::Timing(edge, t) => {
                counts.status += 1;
                if let Ok(bytes) = serde_json::to_vec(&t) {
                    out.log_edge(edge.as_str(), "timing", channels::timing_schema, &bytes);
                }
            }
            Sample::Undecodable => counts.undecodable += 1,
        }
    }
    drop(handles);
    let _ = server.stop();
    Ok(counts)
}
