//! The edge process: the comms thread around the control thread.
//!
//! [`run`] picks the robot model by the configured plant
//! ([`skillmem_robots::kind::PlantKind::visit`]) and
//! runs [`run_robot`], which is generic over [`Robot`]. Everything that
//! allocates stays off the control thread. The command subscriber's callback
//! (on zenoh's receiving thread, so that a command costs no thread hand-off)
//! turns a [`RolloutCommand`] (τ, θ) into a fully built [`Job`]
//! ([`JobBuilder`]: reference from the robot model, θ decoded at the control
//! rate) and hands it to the control thread, or publishes the refusal. The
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

use skillmem_shared::sync::lock;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use skillmem_robots::job::JobBuilder;
use skillmem_robots::kind::RobotVisitor;
use skillmem_robots::plant::PlantCounters;
use skillmem_robots::robot::{Robot, RobotError};
use skillmem_robots::station::Station;
use skillmem_shared::dmp::Theta;
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::model_check::{check_dmp, Expected};
use skillmem_shared::msg::{
    EdgeState, EdgeStatus, ExecRequest, NodeId, RolloutCommand, RolloutId, RolloutOutcome,
    RolloutReport,
};
use skillmem_shared::task::Task;
use skillmem_shared::task::TaskSpace;
use skillmem_shared::wire::{self, WireError};
use skillmem_transport::{Node, Qos, Responder};

use crate::config::EdgeConfig;
use crate::follow::Follower;
use crate::link::{link, CommsEnd, Counters, Job, JobTag, MAX_IN_FLIGHT};
use crate::rt::control_loop::ControlLoop;
use crate::rt::pacing::Pacing;
use crate::rt::scheduling::request_realtime;
use crate::timing::TimingStats;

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
        scheduling: format!("{pacing:?}: {scheduling}").to_lowercase(),
        timing: Default::default(),
        faults: 0,
        last_fault: None,
        malformed_packets: 0,
        sensor_packets: 0,
        rejected: BTreeMap::new(),
        records_held: 0,
        records_dropped: 0,
    }));

    let (tx, rx) = mpsc::channel::<Event>();
    let records = Arc::new(node.publisher(&keys::rollout_report(&skill, &id), Qos::Reliable)?);
    let telemetry = node.publisher(&keys::telemetry(&skill, &id), Qos::Telemetry)?;
    let comms_side = Arc::new(Mutex::new(Comms {
        id: id.clone(),
        skill_name: skill.to_string(),
        space: robot.task_space(),
        dof: robot.dof(),
        follower: Follower::default(),
        rejected: BTreeMap::new(),
        undelivered: VecDeque::new(),
        records_dropped: 0,
        builder: JobBuilder::new(robot),
        comms,
        pending: VecDeque::new(),
        exec_waiting: HashMap::new(),
        next_exec: 1,
        in_flight: 0,
        last_timing: Default::default(),
        model: None,
        timing: TimingStats::new(period_us),
        last_fault: None,
        plant_counters,
        control_thread: control.thread().clone(),
    }));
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
                c.on_command(cmd, &records);
                c.pump(&records);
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
            lock(&comms_side)
                .follower
                .learner_alive(learner.as_str(), alive);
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
                if lock(&comms_side).comms.done.is_empty() {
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
                Ok(Event::Exec(Ok(req), responder)) => c.on_exec(req, responder),
                Ok(Event::Exec(Err(e), responder)) => {
                    c.reject("undecodable");
                    let _ = responder.reply_err(&format!("bad exec request: {e}"));
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            c.pump(&records);
            c.flush(&records);
            let timing = second.then(|| {
                let t = c.timing.snapshot(&counters);
                c.last_timing = t;
                t
            });
            let now = c.headline(&counters);
            let update = (second || published != Some(now)).then(|| StatusUpdate {
                timing: c.last_timing,
                records_held: c.undelivered.len() as u64,
                records_dropped: c.records_dropped,
                rejected: c
                    .rejected
                    .iter()
                    .map(|(k, v)| ((*k).to_string(), *v))
                    .collect(),
                last_fault: c.last_fault.clone(),
                model_learner: c.model.as_ref().map(|m| m.learner.clone()),
                sensor_packets: c
                    .plant_counters
                    .as_ref()
                    .map(|p| p.packets.load(Ordering::Relaxed)),
            });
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
                s.timing = u.timing;
                s.rejected = u.rejected;
                s.records_held = u.records_held;
                s.records_dropped = u.records_dropped;
                s.last_fault = u.last_fault;
                s.model_learner = u.model_learner;
                if let Some(p) = u.sensor_packets {
                    s.sensor_packets = p;
                }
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
    drop((_cmd, _learners, _model, _exec, _status, _token));
    let _ = node.close();
    Ok(())
}

/// What the status takes from the comms state besides the headline.
struct StatusUpdate {
    timing: skillmem_shared::msg::LoopTiming,
    model_learner: Option<String>,
    records_held: u64,
    records_dropped: u64,
    rejected: BTreeMap<String, u64>,
    last_fault: Option<String>,
    sensor_packets: Option<u64>,
}

/// Records an edge holds while nobody subscribes to them (≈ 13 kB each for
/// arm2, 60 kB for Affetto).
const MAX_UNDELIVERED: usize = 64;

/// Largest |θ| a command may carry (any real feed-forward is far below;
/// the plant's actuator limits bound what is played in any case).
const MAX_ABS_THETA: f64 = 1e9;

/// What a command must be before a job is built from it: θ finite and
/// bounded, a DMP of bounded size (the job's buffers grow with it). The
/// task's range and θ's shape are the job builder's checks.
fn command_check(cmd: &RolloutCommand) -> Result<(), Refusal> {
    let v = cmd.theta.values();
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(Refusal::ThetaNotFinite {
            index,
            value: v[index],
        });
    }
    if let Some(index) = v.iter().position(|x| x.abs() > MAX_ABS_THETA) {
        return Err(Refusal::ThetaMagnitude {
            index,
            value: v[index].abs(),
        });
    }
    if cmd.task.0.iter().any(|x| !x.is_finite()) {
        return Err(Refusal::TaskNotFinite);
    }
    check_dmp(&cmd.dmp).map_err(Refusal::Dmp)
}

/// Why a rollout command is refused before a job is built from it.
#[derive(Debug, thiserror::Error)]
enum Refusal {
    /// A θ value is NaN or infinite.
    #[error("θ[{index}] = {value} is not finite")]
    ThetaNotFinite { index: usize, value: f64 },
    /// A θ value is beyond [`MAX_ABS_THETA`].
    #[error("|θ[{index}]| = {value:e} > {MAX_ABS_THETA:e}")]
    ThetaMagnitude { index: usize, value: f64 },
    /// τ has a NaN or infinite component.
    #[error("τ is not finite")]
    TaskNotFinite,
    /// The DMP is outside what an edge builds (`check_dmp`).
    #[error("{0}")]
    Dmp(String),
}

impl Refusal {
    /// The status's `rejected` counter it goes under.
    fn reason(&self) -> &'static str {
        match self {
            Self::ThetaNotFinite { .. } | Self::TaskNotFinite => "not_finite",
            Self::ThetaMagnitude { .. } => "magnitude",
            Self::Dmp(_) => "shape",
        }
    }
}

/// The part of the status whose changes are pushed on `status/<id>`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Headline {
    model_version: u64,
    model_session: u64,
    rejected: u64,
    held: usize,
    rollouts: u64,
    busy: bool,
    safe: bool,
    faults: u64,
    malformed: u64,
}

impl Headline {
    fn write_to(self, s: &mut EdgeStatus) {
        s.model_version = self.model_version;
        s.model_session = self.model_session;
        s.rollouts = self.rollouts;
        s.faults = self.faults;
        s.malformed_packets = self.malformed;
        s.state = match (self.safe, self.busy) {
            (true, false) => EdgeState::Safe,
            (_, true) => EdgeState::Busy,
            (false, false) => EdgeState::Idle,
        };
    }
}

/// The comms thread's state.
struct Comms<R: Robot> {
    id: NodeId,
    /// The skill, the robot's task space and DOF: what a model must fit.
    skill_name: String,
    space: TaskSpace,
    dof: usize,
    /// The learner session followed ([`crate::follow`]).
    follower: Follower,
    /// Messages refused, by reason (reported as the status's `rejected`).
    rejected: BTreeMap<&'static str, u64>,
    /// Records of finished rollouts nobody subscribed to yet, oldest first.
    undelivered: VecDeque<RolloutReport>,
    /// Records dropped from a full `undelivered`.
    records_dropped: u64,
    builder: JobBuilder<R>,
    comms: CommsEnd<R::Setup>,
    pending: VecDeque<Job<R::Setup>>,
    exec_waiting: HashMap<u64, Responder<RolloutReport>>,
    next_exec: u64,
    /// Jobs handed to the control thread and not yet back.
    in_flight: usize,
    /// Loop timing as of the last telemetry tick (reports carry it without
    /// recomputing percentiles on the reply path).
    last_timing: skillmem_shared::msg::LoopTiming,
    model: Option<ElmModel>,
    timing: TimingStats,
    /// The last plant fault, as reported.
    last_fault: Option<String>,
    /// The plant driver's counters, if it keeps some.
    plant_counters: Option<Arc<PlantCounters>>,
    /// The control thread, unparked when a job is handed over.
    control_thread: std::thread::Thread,
}

impl<R: Robot> Comms<R> {
    fn headline(&self, counters: &Counters) -> Headline {
        Headline {
            model_version: self.model.as_ref().map_or(0, |m| m.version),
            model_session: self.model.as_ref().map_or(0, |m| m.session),
            rejected: self.rejected.values().sum(),
            held: self.undelivered.len(),
            rollouts: Counters::get(&counters.rollouts),
            busy: self.in_flight > 0 || !self.pending.is_empty(),
            safe: counters.safe.load(Ordering::Relaxed),
            faults: Counters::get(&counters.faults),
            malformed: self
                .plant_counters
                .as_ref()
                .map_or(0, |c| c.malformed.load(Ordering::Relaxed)),
        }
    }

    fn build(
        &mut self,
        tag: JobTag,
        task: &Task,
        theta: &Theta,
        dmp: &skillmem_shared::dmp::DmpConfig,
        version: u64,
    ) -> Result<Job<R::Setup>, RobotError> {
        let prepared = self.builder.build(task, theta, dmp)?;
        Ok(Job {
            tag,
            setup: prepared.setup,
            run: prepared.run,
            model_version: version,
            fault: None,
        })
    }

    fn on_command(
        &mut self,
        cmd: RolloutCommand,
        records: &skillmem_transport::Publisher<RolloutReport>,
    ) {
        let version = self.model.as_ref().map_or(0, |m| m.version);
        if let Err(refusal) = command_check(&cmd) {
            self.reject(refusal.reason());
            tracing::warn!(edge = %self.id, "rollout command refused: {refusal}");
            let report = self.report(cmd.id, version, RolloutOutcome::Failed(refusal.to_string()));
            let _ = records.put(&report);
            return;
        }
        match self.build(
            JobTag::Command(cmd.id),
            &cmd.task,
            &cmd.theta,
            &cmd.dmp,
            version,
        ) {
            Ok(job) => self.pending.push_back(job),
            Err(e) => {
                self.reject("refused");
                let report = self.report(cmd.id, version, RolloutOutcome::Failed(e.to_string()));
                let _ = records.put(&report);
            }
        }
    }

    /// Counts a refused message under `reason`.
    fn reject(&mut self, reason: &'static str) {
        *self.rejected.entry(reason).or_insert(0) += 1;
    }

    /// Takes a model version if it fits this edge and the followed
    /// learner session; counts it under its reason otherwise.
    fn on_model(&mut self, model: ElmModel) {
        let expected = Expected {
            skill: &self.skill_name,
            dof: self.dof,
            space: &self.space,
        };
        if let Err(e) = model.check(&expected) {
            tracing::warn!(edge = %self.id, "model refused: {e}");
            self.reject(e.reason());
            return;
        }
        if let Err(e) = self.follower.admit(&model) {
            tracing::debug!(edge = %self.id, version = model.version, "model not taken: {e:?}");
            self.reject(e.reason());
            return;
        }
        tracing::debug!(edge = %self.id, version = model.version, "model update");
        self.model = Some(model);
    }

    fn on_exec(&mut self, req: ExecRequest, responder: Responder<RolloutReport>) {
        let Some(model) = self.model.clone() else {
            let _ = responder.reply_err("this edge has no model yet");
            return;
        };
        let theta = match model.predict(&req.task) {
            Ok(t) => t,
            Err(e) => {
                let _ = responder.reply_err(&e.to_string());
                return;
            }
        };
        let n = self.next_exec;
        self.next_exec += 1;
        match self.build(
            JobTag::Exec(n),
            &req.task,
            &theta,
            &model.dmp,
            model.version,
        ) {
            Ok(job) => {
                self.exec_waiting.insert(n, responder);
                self.pending.push_back(job);
            }
            Err(e) => {
                let _ = responder.reply_err(&e.to_string());
            }
        }
    }

    /// Moves jobs to the control thread, reports finished ones, drains timing samples.
    fn pump(&mut self, records: &skillmem_transport::Publisher<RolloutReport>) {
        self.hand_over();
        while let Ok(job) = self.comms.done.pop() {
            self.in_flight -= 1;
            let Job {
                tag,
                run,
                model_version,
                fault,
                ..
            } = job;
            let outcome = match fault {
                None => RolloutOutcome::Done(run.into_record()),
                Some(f) => {
                    tracing::warn!(edge = %self.id, "rollout failed, plant in its safe state: {f}");
                    self.last_fault = Some(f.to_string());
                    RolloutOutcome::Failed(format!(
                        "plant fault: {f}; the plant is in its safe state"
                    ))
                }
            };
            match tag {
                JobTag::Command(id) => {
                    let report = self.report(id, model_version, outcome);
                    self.deliver(records, report);
                }
                JobTag::Exec(n) => {
                    let report =
                        self.report(RolloutId { session: 0, seq: n }, model_version, outcome);
                    if let Some(responder) = self.exec_waiting.remove(&n) {
                        let _ = responder.reply(&report);
                    }
                }
            }
        }
        // Room again for what finished: the next job starts at once.
        self.hand_over();
        while let Ok(s) = self.comms.samples.pop() {
            self.timing.record(s);
        }
    }

    /// Publishes a finished rollout's record, or holds it while nobody
    /// subscribes to records (the learner or the router away): up to
    /// [`MAX_UNDELIVERED`], the oldest dropped and counted beyond; held
    /// records go out, oldest first, once a subscriber is back.
    fn deliver(
        &mut self,
        records: &skillmem_transport::Publisher<RolloutReport>,
        report: RolloutReport,
    ) {
        self.undelivered.push_back(report);
        if self.undelivered.len() > MAX_UNDELIVERED {
            self.undelivered.pop_front();
            self.records_dropped += 1;
        }
        self.flush(records);
    }

    /// Sends the held records if a subscriber is known.
    fn flush(&mut self, records: &skillmem_transport::Publisher<RolloutReport>) {
        if self.undelivered.is_empty() || !records.has_subscribers() {
            return;
        }
        while let Some(r) = self.undelivered.pop_front() {
            if let Err(e) = records.put(&r) {
                tracing::warn!("cannot publish a record: {e}");
                self.undelivered.push_front(r);
                return;
            }
        }
    }

    /// Hands pending jobs to the control thread while fewer than
    /// [`MAX_IN_FLIGHT`] are on its side (so its `done` ring never fills).
    fn hand_over(&mut self) {
        while self.in_flight < MAX_IN_FLIGHT {
            let Some(job) = self.pending.pop_front() else {
                break;
            };
            match self.comms.jobs.push(job) {
                Ok(()) => {
                    self.in_flight += 1;
                    self.control_thread.unpark();
                }
                Err(rtrb::PushError::Full(job)) => {
                    self.pending.push_front(job);
                    break;
                }
            }
        }
    }

    fn report(&self, id: RolloutId, model_version: u64, outcome: RolloutOutcome) -> RolloutReport {
        RolloutReport {
            id,
            edge: self.id.clone(),
            model_version,
            outcome,
            timing: self.last_timing,
        }
    }
}
