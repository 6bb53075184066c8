//! The edge process: the comms thread around the control thread.
//!
//! [`run`] builds the robot from the configured plant
//! ([`skillmem_robots::kind::PlantConfig::visit`]) and
//! runs [`run_robot`], which is generic over [`Robot`]: the zenoh wiring of
//! the edge's decisions, [`crate::core::EdgeCore`]. Everything that
//! allocates stays off the control thread. The command subscriber's callback
//! (on zenoh's receiving thread, so that a command costs no thread hand-off)
//! has the core turn a rollout command (τ, θ) into a fully built job
//! (reference from the robot model, θ decoded at the control rate) and hand
//! it to the control thread, or publish the refusal. The
//! comms thread owns the zenoh session ([`skillmem_transport::Node`]),
//! shares the comms state with that callback under a mutex (never held
//! across a put of status or telemetry), and publishes each finished record
//! as a [`RolloutReport`] (a rollout ended by a plant fault as a failed one,
//! with the fault). It also keeps the local copy of the skill
//! memory (model versions from the learner; the latest one queried at start
//! for a late joiner), answers `exec` queries by running PS(τ) from that copy
//! (so an edge works while the learner is away), answers the JSON status
//! query (and pushes the same JSON on that key when the model version, the
//! rollout count or idle/busy change), and publishes loop telemetry once a
//! second.
//!
//! Declarations: liveliness `alive/edge/<id>`, subscriber `edge/<id>/cmd` and
//! `model`, publishers `edge/<id>/record` and `status/<id>` (reliable) and
//! `edge/<id>/telemetry` (drop), queryables `edge/<id>/exec` and
//! `status/<id>` (see [`skillmem_shared::keys`]).

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use skillmem_robots::kind::RobotVisitor;
use skillmem_robots::robot::Robot;
use skillmem_robots::station::Station;
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{EdgeState, EdgeStatus, ExecRequest, RolloutReport};
use skillmem_shared::sync::lock;
use skillmem_shared::wire::{self, WireError};
use skillmem_transport::{Node, Qos, Responder};

use crate::config::EdgeConfig;
use crate::core::{EdgeCore, ExecReply, Headline, Outbox, OutboxError};
use crate::link::link;
use crate::rt::control_loop::ControlLoop;
use crate::rt::pacing::Pacing;
use crate::rt::scheduling::request_realtime;

enum Event {
    Model(Result<ElmModel, WireError>),
    Exec(Result<ExecRequest, WireError>, Responder<RolloutReport>),
}

/// The longest the comms thread sleeps: events (a zenoh callback, a finished
/// job) unpark it at once; this only bounds telemetry and shutdown.
const IDLE_POLL: Duration = Duration::from_millis(5);

/// Runs an edge for the configured plant until `shutdown` is set. Blocks the
/// calling thread.
pub fn run(config: EdgeConfig, shutdown: Arc<AtomicBool>) -> anyhow::Result<()> {
    struct Start(EdgeConfig, Arc<AtomicBool>);
    let plant = config.plant;
    impl RobotVisitor for Start {
        type Output = anyhow::Result<()>;
        fn visit<R: Robot>(self, robot: R) -> anyhow::Result<()> {
            run_robot(robot, self.0, self.1)
        }
    }
    plant
        .visit(Start(config, shutdown))
        .map_err(|e| anyhow::anyhow!("plant.{e}"))?
}

/// Runs an edge driving `robot` until `shutdown` is set.
pub fn run_robot<R: Robot>(
    robot: R,
    config: EdgeConfig,
    shutdown: Arc<AtomicBool>,
) -> anyhow::Result<()> {
    let node = Node::open(&config.zenoh).context("cannot open the zenoh session")?;
    let (skill, id) = (config.skill.clone(), config.id.clone());

    // The control thread.
    let (rt_end, comms) = link::<R::Setup>(16_384);
    let counters = comms.counters.clone();
    let station = robot.station();
    let plant_counters = station.counters();
    let (pacing, realtime) = (config.pacing, config.realtime);
    let period = Duration::from_secs_f64(robot.tick_period_s());
    let period_us = u64::try_from(period.as_micros()).unwrap_or(u64::MAX);
    let plant = robot.describe();
    // This (the comms) thread: the control thread and the zenoh callbacks
    // unpark it when there is something to do.
    let comms_thread = std::thread::current();
    let waker = comms_thread.clone();
    let (sched_tx, sched_rx) = mpsc::channel();
    let control = std::thread::Builder::new()
        .name(format!("rt-{id}"))
        .spawn(move || {
            let sched = match pacing {
                Pacing::Realtime => request_realtime(realtime.priority, realtime.lock_memory),
                Pacing::Max => "max pacing: normal scheduling".to_string(),
            };
            let _ = sched_tx.send(sched);
            ControlLoop::new(station, rt_end)
                .with_waker(waker)
                .run(pacing, period);
        })
        .context("cannot start the control thread")?;
    let scheduling = sched_rx.recv().unwrap_or_else(|_| "unknown".into());
    tracing::info!(edge = %id, pacing = ?pacing, "control thread: {scheduling}");

    let status = Arc::new(Mutex::new(EdgeStatus {
        edge: id.to_string(),
        skill: skill.to_string(),
        plant,
        model_version: 0,
        model_learner: None,
        model_session: 0,
        rollouts: 0,
        state: EdgeState::Idle,
        plant_ready: true,
        scheduling: format!("{pacing:?}: {scheduling}").to_lowercase(),
        timing: Default::default(),
        faults: 0,
        last_fault: None,
        malformed_packets: 0,
        sensor_packets: 0,
        packets_wrong_source: 0,
        repeated_packets: 0,
        sensor_gaps: 0,
        rejected: BTreeMap::new(),
        records_held: 0,
        records_dropped: 0,
    }));

    let (tx, rx) = mpsc::channel::<Event>();
    let records = Arc::new(node.publisher(&keys::rollout_report(&skill, &id), Qos::Reliable)?);
    let telemetry = node.publisher(&keys::telemetry(&skill, &id), Qos::Telemetry)?;
    let comms_side = Arc::new(Mutex::new(EdgeCore::new(
        id.clone(),
        &skill,
        robot,
        comms,
        plant_counters,
        control.thread().clone(),
        period_us,
    )));
    // A command is handled in the subscriber's callback: decoded, checked,
    // built into a job and handed to the control thread there (or refused
    // there), without a hop to this thread, which is woken only when the
    // status changed (busy), to push it.
    let _cmd = {
        let (comms_side, records, wake, counters) = (
            comms_side.clone(),
            records.clone(),
            comms_thread.clone(),
            counters.clone(),
        );
        node.subscribe(&keys::rollout_command(&skill, &id), move |m| match m {
            Ok(cmd) => {
                let mut c = lock(&comms_side);
                let before = c.headline(&counters);
                c.on_command(cmd, &*records);
                c.pump(&*records);
                if c.headline(&counters) != before {
                    wake.unpark();
                }
            }
            Err(e) => {
                tracing::warn!("undecodable rollout command: {e}");
                lock(&comms_side).reject("undecodable");
                wake.unpark();
            }
        })?
    };
    // Which learners are alive: a model is taken only from a live one, and
    // a new session only once the followed learner's token has gone.
    let _learners = {
        let comms_side = comms_side.clone();
        node.watch_liveliness(&keys::alive_learners(&skill), move |learner, alive| {
            lock(&comms_side).learner_alive(learner.as_str(), alive);
        })?
    };
    let _model = {
        let (tx, wake) = (tx.clone(), comms_thread.clone());
        node.subscribe(&keys::model(&skill), move |m| {
            let _ = tx.send(Event::Model(m));
            wake.unpark();
        })?
    };
    let _exec = {
        let (tx, wake) = (tx.clone(), comms_thread.clone());
        node.serve(&keys::exec(&skill, &id), move |req, responder| {
            let _ = tx.send(Event::Exec(req, responder));
            wake.unpark();
        })?
    };
    let _status = {
        let status = status.clone();
        node.serve_json(&keys::status(&skill, &id), move || {
            let s = status.lock().map(|s| s.clone()).ok();
            s.and_then(|s| wire::to_json(&s).ok()).unwrap_or_default()
        })?
    };
    let status_changes = node.json_publisher(&keys::status(&skill, &id))?;
    let _token = node.token(&keys::alive_edge(&skill, &id))?;

    // A late joiner asks for the latest model (bounded; the learner also
    // republishes when it sees a new edge).
    if let Ok(replies) = node.query(&keys::model_latest(&skill), &(), Duration::from_millis(300)) {
        for m in replies.into_iter().flatten() {
            lock(&comms_side).on_model(m);
        }
    }

    let mut last_telemetry = Instant::now();
    let mut published: Option<Headline> = None;
    while !shutdown.load(Ordering::Relaxed) {
        // Every event unparks this thread (park keeps the token of an unpark
        // that came first, so none is lost); the time-out bounds telemetry.
        let event = match rx.try_recv() {
            Ok(e) => Ok(e),
            Err(TryRecvError::Empty) => {
                if lock(&comms_side).nothing_done() {
                    std::thread::park_timeout(IDLE_POLL);
                }
                rx.try_recv().map_err(|e| match e {
                    TryRecvError::Empty => RecvTimeoutError::Timeout,
                    TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
                })
            }
            Err(TryRecvError::Disconnected) => Err(RecvTimeoutError::Disconnected),
        };
        let second = last_telemetry.elapsed() >= Duration::from_secs(1);
        // The comms state is shared with the command callback: held for the
        // bookkeeping only, never across a put of telemetry or status.
        let (now, timing, update) = {
            let mut c = lock(&comms_side);
            match event {
                Ok(Event::Model(Ok(m))) => c.on_model(m),
                Ok(Event::Model(Err(e))) => {
                    tracing::warn!("undecodable model: {e}");
                    c.reject("undecodable");
                }
                Ok(Event::Exec(Ok(req), responder)) => c.on_exec(req, Box::new(responder)),
                Ok(Event::Exec(Err(e), responder)) => {
                    c.reject("undecodable");
                    let _ = responder.reply_err(&format!("bad exec request: {e}"));
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            c.pump(&*records);
            c.flush(&*records);
            let timing = second.then(|| c.take_timing(&counters));
            let now = c.headline(&counters);
            let update = (second || published != Some(now)).then(|| c.status_update());
            (now, timing, update)
        };
        if let Some(t) = timing {
            last_telemetry = Instant::now();
            let _ = telemetry.put(&t);
        }
        if let Some(u) = update {
            let changed = published != Some(now);
            let json = status.lock().ok().and_then(|mut s| {
                now.write_to(&mut s);
                u.write_to(&mut s);
                // Pushed on change, not for timing alone (that is telemetry).
                changed.then(|| wire::to_json(&*s).ok()).flatten()
            });
            if let Some(json) = json {
                // Outside the lock: the status queryable takes it too.
                let _ = status_changes.put(json);
            }
            published = Some(now);
        }
    }
    counters.stop.store(true, Ordering::Relaxed);
    control.thread().unpark();
    let _ = control.join();
    // The loop's whole run, for whoever compares runs (`RUST_LOG=info`).
    let timing = lock(&comms_side).take_timing(&counters);
    if let Ok(json) = wire::to_json(&timing) {
        tracing::info!(edge = %id, "loop timing at exit: {}", String::from_utf8_lossy(&json));
    }
    drop((_cmd, _learners, _model, _exec, _status, _token));
    let _ = node.close();
    Ok(())
}

/// Reports go out on the edge's `rollout_report` key.
impl Outbox for skillmem_transport::Publisher<RolloutReport> {
    fn has_subscribers(&self) -> bool {
        skillmem_transport::Publisher::has_subscribers(self)
    }

    fn put(&self, report: &RolloutReport) -> Result<(), OutboxError> {
        Ok(skillmem_transport::Publisher::put(self, report)?)
    }
}

/// An `exec` request is answered on its query.
impl ExecReply for Responder<RolloutReport> {
    fn reply(self: Box<Self>, report: &RolloutReport) {
        let _ = Responder::reply(&self, report);
    }

    fn reply_err(self: Box<Self>, why: &str) {
        let _ = Responder::reply_err(&self, why);
    }
}
