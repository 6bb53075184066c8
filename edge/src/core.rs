//! The edge's decisions, without its transport: [`EdgeCore`] checks each
//! rollout command, admits or refuses each model version, builds jobs and
//! hands them to the control thread (at most `MAX_IN_FLIGHT` on its side),
//! turns finished jobs into reports, holds reports in a bounded outbox
//! while nobody subscribes, and keeps the counters the status reports.
//!
//! It writes reports to an [`Outbox`] and answers `exec` requests through an
//! [`ExecReply`]: `crate::node` implements them over zenoh, the tests with
//! vectors, so every decision is tested without a network, as
//! `ControlLoop::step` is.

use std::collections::{BTreeMap, HashMap, VecDeque};
use std::sync::atomic::Ordering;
use std::sync::Arc;

use skillmem_robots::job::JobBuilder;
use skillmem_robots::plant::PlantCounters;
use skillmem_robots::robot::{Robot, RobotError};
use skillmem_shared::dmp::Theta;
use skillmem_shared::model::ElmModel;
use skillmem_shared::model_check::{check_dmp, Expected};
use skillmem_shared::msg::{
    EdgeState, EdgeStatus, ExecRequest, LoopTiming, NodeId, RolloutCommand, RolloutId,
    RolloutOutcome, RolloutReport,
};
use skillmem_shared::task::{Task, TaskSpace};

use crate::follow::Follower;
use crate::link::{CommsEnd, Counters, Job, JobTag, MAX_IN_FLIGHT};
use crate::timing::TimingStats;

/// Where an edge's rollout reports go.
pub trait Outbox {
    /// True when someone receives what is put (a learner, a router).
    fn has_subscribers(&self) -> bool;
    /// Sends one report.
    fn put(&self, report: &RolloutReport) -> Result<(), OutboxError>;
}

/// A report that could not be sent (the transport's error).
pub type OutboxError = Box<dyn std::error::Error + Send + Sync>;

/// How an `exec` request is answered.
pub trait ExecReply: Send {
    /// With the rollout's report.
    fn reply(self: Box<Self>, report: &RolloutReport);
    /// With why it could not run.
    fn reply_err(self: Box<Self>, why: &str);
}

/// What the status takes from the comms state besides the headline.
pub(crate) struct StatusUpdate {
    pub(crate) timing: LoopTiming,
    pub(crate) model_learner: Option<String>,
    pub(crate) records_held: u64,
    pub(crate) records_dropped: u64,
    pub(crate) rejected: BTreeMap<String, u64>,
    pub(crate) last_fault: Option<String>,
    /// The plant driver's link counters, if it keeps some.
    pub(crate) link: Option<LinkCounts>,
}

impl StatusUpdate {
    pub(crate) fn write_to(self, s: &mut EdgeStatus) {
        s.timing = self.timing;
        s.rejected = self.rejected;
        s.records_held = self.records_held;
        s.records_dropped = self.records_dropped;
        s.last_fault = self.last_fault;
        s.model_learner = self.model_learner;
        if let Some(link) = self.link {
            link.write_to(s);
        }
    }
}

/// A network plant's link counters (those not in the [`Headline`]), as the
/// status reports them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct LinkCounts {
    pub(crate) sensor_packets: u64,
    pub(crate) repeated: u64,
    pub(crate) gaps: u64,
}

impl LinkCounts {
    fn of(c: &PlantCounters) -> Self {
        let get = |a: &std::sync::atomic::AtomicU64| a.load(Ordering::Relaxed);
        Self {
            sensor_packets: get(&c.packets),
            repeated: get(&c.repeated),
            gaps: get(&c.gaps),
        }
    }

    fn write_to(self, s: &mut EdgeStatus) {
        s.sensor_packets = self.sensor_packets;
        s.repeated_packets = self.repeated;
        s.sensor_gaps = self.gaps;
    }
}

/// Records an edge holds while nobody subscribes to them (≈ 13 kB each for
/// arm2, 60 kB for Affetto).
pub const MAX_UNDELIVERED: usize = 64;

/// Largest |θ| a command may carry (any real feed-forward is far below;
/// the plant's actuator limits bound what is played in any case).
pub const MAX_ABS_THETA: f64 = 1e9;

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
pub(crate) struct Headline {
    model_version: u64,
    model_session: u64,
    rejected: u64,
    held: usize,
    rollouts: u64,
    busy: bool,
    safe: bool,
    faults: u64,
    malformed: u64,
    plant_ready: bool,
    wrong_source: u64,
}

impl Headline {
    pub(crate) fn write_to(self, s: &mut EdgeStatus) {
        s.model_version = self.model_version;
        s.model_session = self.model_session;
        s.rollouts = self.rollouts;
        s.faults = self.faults;
        s.malformed_packets = self.malformed;
        s.plant_ready = self.plant_ready;
        s.packets_wrong_source = self.wrong_source;
        s.state = match (self.safe, self.busy) {
            (true, false) => EdgeState::Safe,
            (_, true) => EdgeState::Busy,
            (false, false) => EdgeState::Idle,
        };
    }
}

/// What an edge decides, without its transport: the comms thread's state.
pub struct EdgeCore<R: Robot> {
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
    exec_waiting: HashMap<u64, Box<dyn ExecReply>>,
    next_exec: u64,
    /// Jobs handed to the control thread and not yet back.
    in_flight: usize,
    /// Loop timing as of the last telemetry tick (reports carry it without
    /// recomputing percentiles on the reply path).
    last_timing: LoopTiming,
    model: Option<ElmModel>,
    timing: TimingStats,
    /// The last plant fault, as reported.
    last_fault: Option<String>,
    /// The plant driver's counters, if it keeps some.
    plant_counters: Option<Arc<PlantCounters>>,
    /// The control thread, unparked when a job is handed over.
    control_thread: std::thread::Thread,
}

impl<R: Robot> EdgeCore<R> {
    /// The core of edge `id` serving `skill` on `robot`, handing jobs to the
    /// control thread through `comms` (unparking `control_thread`); loop
    /// timing in periods of `period_us`.
    pub fn new(
        id: NodeId,
        skill: &NodeId,
        robot: R,
        comms: CommsEnd<R::Setup>,
        plant_counters: Option<Arc<PlantCounters>>,
        control_thread: std::thread::Thread,
        period_us: u64,
    ) -> Self {
        Self {
            id,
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
            last_timing: LoopTiming::default(),
            model: None,
            timing: TimingStats::new(period_us),
            last_fault: None,
            plant_counters,
            control_thread,
        }
    }

    /// A learner's liveliness token appeared or went.
    pub fn learner_alive(&mut self, learner: &str, alive: bool) {
        self.follower.learner_alive(learner, alive);
    }

    /// True when no finished job waits to be reported.
    pub fn nothing_done(&self) -> bool {
        self.comms.done.is_empty()
    }

    /// The loop's timing now (kept for the reports that follow).
    pub fn take_timing(&mut self, counters: &Counters) -> LoopTiming {
        let t = self.timing.snapshot(counters);
        self.last_timing = t;
        t
    }

    /// What the status reports besides the headline.
    pub(crate) fn status_update(&self) -> StatusUpdate {
        StatusUpdate {
            timing: self.last_timing,
            records_held: self.undelivered.len() as u64,
            records_dropped: self.records_dropped,
            rejected: self
                .rejected
                .iter()
                .map(|(k, v)| ((*k).to_string(), *v))
                .collect(),
            last_fault: self.last_fault.clone(),
            model_learner: self.model.as_ref().map(|m| m.learner.clone()),
            link: self.plant_counters.as_deref().map(LinkCounts::of),
        }
    }

    /// The model version in force, if any.
    #[must_use]
    pub fn model(&self) -> Option<&ElmModel> {
        self.model.as_ref()
    }

    /// Messages refused so far, by reason.
    #[must_use]
    pub fn rejected(&self) -> &BTreeMap<&'static str, u64> {
        &self.rejected
    }

    pub(crate) fn headline(&self, counters: &Counters) -> Headline {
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
            plant_ready: self.plant_counters.as_ref().is_none_or(|c| c.ready()),
            wrong_source: self
                .plant_counters
                .as_ref()
                .map_or(0, |c| c.wrong_source.load(Ordering::Relaxed)),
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

    /// A rollout command: checked ([`Refusal`]), built into a job and queued
    /// for the control thread, or refused with a failed report put on
    /// `records` and its reason counted.
    pub fn on_command(&mut self, cmd: RolloutCommand, records: &dyn Outbox) {
        let version = self.model.as_ref().map_or(0, |m| m.version);
        if let Err(refusal) = command_check(&cmd) {
            self.reject(refusal.reason());
            tracing::warn!(edge = %self.id, "rollout command refused: {refusal}");
            let report = self.report(cmd.id, version, RolloutOutcome::Failed(refusal.to_string()));
            records.put(&report).ok();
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
                records.put(&report).ok();
            }
        }
    }

    /// Counts a refused message under `reason`.
    pub fn reject(&mut self, reason: &'static str) {
        *self.rejected.entry(reason).or_insert(0) += 1;
    }

    /// Takes a model version if it fits this edge and the followed
    /// learner session; counts it under its reason otherwise.
    pub fn on_model(&mut self, model: ElmModel) {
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

    /// An `exec` request: PS(τ) of the model in force run as a job, the
    /// report the answer (or why it cannot run).
    pub fn on_exec(&mut self, req: ExecRequest, responder: Box<dyn ExecReply>) {
        let Some(model) = self.model.clone() else {
            responder.reply_err("this edge has no model yet");
            return;
        };
        let theta = match model.predict(&req.task) {
            Ok(t) => t,
            Err(e) => {
                responder.reply_err(&e.to_string());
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
                responder.reply_err(&e.to_string());
            }
        }
    }

    /// Moves jobs to the control thread, reports finished ones, drains timing samples.
    pub fn pump(&mut self, records: &dyn Outbox) {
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
                    RolloutOutcome::Faulted(format!(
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
                        responder.reply(&report);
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
    fn deliver(&mut self, records: &dyn Outbox, report: RolloutReport) {
        self.undelivered.push_back(report);
        if self.undelivered.len() > MAX_UNDELIVERED {
            self.undelivered.pop_front();
            self.records_dropped += 1;
        }
        self.flush(records);
    }

    /// Sends the held records if a subscriber is known.
    pub fn flush(&mut self, records: &dyn Outbox) {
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

#[cfg(test)]
mod tests {
    use std::cell::RefCell;

    use skillmem_robots::robot::arm2::Arm2Robot;
    use skillmem_robots::robot::shapes::ShapeFamily;
    use skillmem_shared::dmp::DmpConfig;

    use super::*;
    use crate::link::link;
    use crate::rt::control_loop::{ControlLoop, Step};

    /// Reports kept in order; `open` says whether anyone subscribes.
    #[derive(Default)]
    struct Sent {
        open: std::cell::Cell<bool>,
        reports: RefCell<Vec<RolloutReport>>,
    }

    impl Outbox for Sent {
        fn has_subscribers(&self) -> bool {
            self.open.get()
        }
        fn put(&self, report: &RolloutReport) -> Result<(), OutboxError> {
            self.reports.borrow_mut().push(report.clone());
            Ok(())
        }
    }

    type Core = EdgeCore<Arm2Robot>;
    type Loop = ControlLoop<<Arm2Robot as Robot>::Station>;

    fn core() -> (Core, Loop) {
        let robot = Arm2Robot::default();
        let (rt, comms) = link(4096);
        let control = ControlLoop::new(robot.station(), rt);
        let core = EdgeCore::new(
            NodeId::new("edge-1").expect("valid"),
            &NodeId::new("arm2").expect("valid"),
            robot,
            comms,
            None,
            std::thread::current(),
            1000,
        );
        (core, control)
    }

    fn command(seq: u64) -> RolloutCommand {
        let dmp = DmpConfig::default();
        RolloutCommand {
            id: RolloutId { session: 7, seq },
            task: Task(vec![ShapeFamily::shape_of_index(50), 1.0]),
            theta: Theta::zeros(2, dmp.params_per_dof()),
            dmp,
        }
    }

    /// Plays what the control side holds until it idles.
    fn play(control: &mut Loop) {
        while control.step() == Step::Played {}
    }

    #[test]
    fn a_bad_command_is_refused_with_a_report_and_its_reason_counted() {
        let (mut core, _control) = core();
        let out = Sent::default();
        out.open.set(true);
        let mut nan = command(1);
        nan.theta.of_dof_mut(0)[3] = f64::NAN;
        core.on_command(nan, &out);
        let mut outside = command(2);
        outside.task.0[1] = 9.0; // 9 kg: outside the task space
        core.on_command(outside, &out);
        let reports = out.reports.borrow();
        assert_eq!(reports.len(), 2);
        for (r, seq) in reports.iter().zip([1, 2]) {
            assert_eq!(r.id.seq, seq);
            assert!(matches!(r.outcome, RolloutOutcome::Failed(_)), "{r:?}");
        }
        let RolloutOutcome::Failed(why) = &reports[0].outcome else {
            unreachable!()
        };
        assert!(why.contains("θ[3]"), "{why}");
        assert_eq!(core.rejected().get("not_finite"), Some(&1));
        assert_eq!(core.rejected().get("refused"), Some(&1));
        assert!(core.nothing_done());
    }

    #[test]
    fn a_good_command_runs_and_its_record_is_reported() {
        let (mut core, mut control) = core();
        let out = Sent::default();
        out.open.set(true);
        core.on_command(command(1), &out);
        assert!(out.reports.borrow().is_empty(), "nothing refused");
        core.pump(&out); // hands the job over
        play(&mut control);
        core.pump(&out);
        let reports = out.reports.borrow();
        assert_eq!(reports.len(), 1);
        let RolloutOutcome::Done(record) = &reports[0].outcome else {
            panic!("{:?}", reports[0].outcome)
        };
        assert_eq!((reports[0].id.seq, record.q.channels()), (1, 2));
        assert!(record.q.len() > 10);
    }

    #[test]
    fn reports_wait_for_a_subscriber_in_a_bounded_outbox_oldest_dropped() {
        let (mut core, mut control) = core();
        let out = Sent::default();
        let n = MAX_UNDELIVERED as u64 + 3;
        for seq in 1..=n {
            core.on_command(command(seq), &out);
            core.pump(&out);
            play(&mut control);
            core.pump(&out);
        }
        assert!(out.reports.borrow().is_empty(), "nobody subscribed");
        let held = core.status_update();
        assert_eq!(
            (held.records_held, held.records_dropped),
            (MAX_UNDELIVERED as u64, 3)
        );
        out.open.set(true);
        core.flush(&out);
        let seqs: Vec<u64> = out.reports.borrow().iter().map(|r| r.id.seq).collect();
        assert_eq!(
            seqs,
            (4..=n).collect::<Vec<_>>(),
            "the oldest three dropped"
        );
        assert_eq!(core.status_update().records_held, 0);
    }

    #[test]
    fn a_model_is_taken_only_from_a_live_learner_and_if_it_fits() {
        let (mut core, _control) = core();
        let space = Arm2Robot::default().task_space();
        let per_dof = DmpConfig::default().params_per_dof();
        let model = |learner: &str, version: u64| ElmModel {
            skill: "arm2".into(),
            version,
            samples: version,
            dof: 2,
            per_dof,
            dmp: DmpConfig::default(),
            lead: None,
            input: skillmem_shared::model::ElmInput::new(space.clone(), 4, 1),
            beta: vec![0.0; 4 * 2 * per_dof],
            learner: learner.into(),
            session: 1,
        };
        core.on_model(model("learner-1", 1));
        assert!(core.model().is_none(), "no live learner yet");
        assert_eq!(core.rejected().values().sum::<u64>(), 1);
        core.learner_alive("learner-1", true);
        core.on_model(model("learner-1", 1));
        assert_eq!(core.model().map(|m| m.version), Some(1));
        let mut other = model("learner-1", 2);
        other.skill = "affetto".into();
        core.on_model(other);
        assert_eq!(core.model().map(|m| m.version), Some(1), "another skill's");
        assert_eq!(core.rejected().values().sum::<u64>(), 2);
    }
}
