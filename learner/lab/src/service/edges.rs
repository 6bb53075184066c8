//! The learner's link to its edges.
//!
//! Commands go to `edge/<id>/cmd` (one reliable publisher per edge, declared
//! on first use and waited on until the edge's subscriber is known, so that
//! the first command is not lost); every edge's reports arrive on one
//! subscriber (`edge/*/record`) and are routed by [`RolloutId`] to the thread
//! that waits for them. Live edges come from liveliness tokens.

use skillmem_shared::sync::lock;
use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::keys;
use skillmem_shared::msg::EdgeStatus;
use skillmem_shared::msg::{NodeId, RolloutCommand, RolloutId, RolloutOutcome, RolloutReport};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;
use skillmem_shared::wire;
use skillmem_transport::{Handle, Node, Publisher, Qos, TransportError};
use thiserror::Error;

use crate::runner::{RolloutRunner, RunnerError};

/// Why a remote rollout failed.
#[derive(Debug, Error)]
pub enum RemoteError {
    /// The transport failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The edge did not answer in time.
    #[error("edge {edge} did not report rollout {seq} within {timeout_s} s")]
    Timeout {
        /// Edge.
        edge: NodeId,
        /// Rollout sequence number.
        seq: u64,
        /// Timeout.
        timeout_s: f64,
    },
    /// The edge could not run it.
    #[error("edge {edge} refused the rollout: {reason}")]
    Refused {
        /// Edge.
        edge: NodeId,
        /// Its reason.
        reason: String,
    },
    /// The rollout started and the edge's plant failed during it (its
    /// safe state): the same rollout may run once the plant is back.
    #[error("edge {edge}'s plant faulted during the rollout: {reason}")]
    Faulted {
        /// Edge.
        edge: NodeId,
        /// Its reason.
        reason: String,
    },
    /// No subscriber for the edge's commands.
    #[error("edge {0} is not listening for commands")]
    NotListening(NodeId),
    /// The edge's liveliness token went away (it died, or the network
    /// between us did) before its record came: the rollout is lost.
    #[error("edge {0} was lost before it reported the rollout")]
    EdgeLost(NodeId),
}

impl RemoteError {
    /// True if `e` (a runner's error) says the edge is gone or does not
    /// answer — [`RemoteError::EdgeLost`], [`RemoteError::Timeout`],
    /// [`RemoteError::NotListening`]: its task belongs on another edge. (A
    /// liveliness token is all it takes to look like an edge; one that
    /// never listens or answers must cost a task's time-out, not the
    /// session.)
    #[must_use]
    pub fn is_edge_unavailable(e: &(dyn std::error::Error + 'static)) -> bool {
        Self::in_chain(e, |r| {
            matches!(
                r,
                Self::EdgeLost(_) | Self::Timeout { .. } | Self::NotListening(_)
            )
        })
    }

    /// True if `e` (a runner's error) is a [`RemoteError::Faulted`]: a
    /// rollout worth trying again on the same edge.
    #[must_use]
    pub fn is_plant_fault(e: &(dyn std::error::Error + 'static)) -> bool {
        Self::in_chain(e, |r| matches!(r, Self::Faulted { .. }))
    }

    /// True if `e` or one of its causes is a `RemoteError` that `is` holds of.
    fn in_chain(e: &(dyn std::error::Error + 'static), is: impl Fn(&Self) -> bool) -> bool {
        let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
        while let Some(err) = cur {
            if err.downcast_ref::<Self>().is_some_and(&is) {
                return true;
            }
            cur = err.source();
        }
        false
    }
}

/// A rollout sent and not reported yet: the edge it went to, θ's DOF (the
/// record's channels) and its waiter.
struct Waiting {
    edge: NodeId,
    dof: usize,
    tx: mpsc::Sender<RolloutReport>,
}

#[derive(Default)]
struct Shared {
    waiting: Mutex<HashMap<RolloutId, Waiting>>,
    live: Mutex<BTreeSet<NodeId>>,
    changed: Condvar,
    rollouts: Mutex<HashMap<NodeId, u64>>,
    joined: Mutex<Vec<NodeId>>,
    /// Reports refused, by reason ([`LearnerStatus::rejected`]).
    ///
    /// [`LearnerStatus::rejected`]: skillmem_shared::msg::LearnerStatus::rejected
    rejected: Mutex<BTreeMap<&'static str, u64>>,
}

impl Shared {
    fn reject(&self, reason: &'static str) {
        *lock(&self.rejected).entry(reason).or_insert(0) += 1;
    }

    /// Routes `report`, put on `key`, to the rollout that waits for it —
    /// if it comes from the edge that rollout was sent to and its record is
    /// one the ILC can use. A refused report leaves the rollout waiting
    /// (the edge's own report may still come; the time-out bounds it).
    fn on_report(&self, key: &str, report: RolloutReport) {
        let mut waiting = lock(&self.waiting);
        let Some(w) = waiting.get(&report.id) else {
            drop(waiting);
            tracing::debug!(key, seq = report.id.seq, "report of no rollout waiting");
            return self.reject("unsolicited");
        };
        if keys::edge_of_report(key).as_ref() != Some(&w.edge) || report.edge != w.edge {
            let edge = w.edge.clone();
            drop(waiting);
            tracing::warn!(key, claims = %report.edge, "report for a rollout sent to {edge} refused");
            return self.reject("impostor");
        }
        if let RolloutOutcome::Done(record) = &report.outcome {
            if let Err(e) = record.check(w.dof) {
                drop(waiting);
                tracing::warn!(key, "rollout record refused: {e}");
                return self.reject(e.reason());
            }
        }
        if let Some(w) = waiting.remove(&report.id) {
            let _ = w.tx.send(report);
        }
    }
}

/// The learner's link to every edge of one skill.
pub struct EdgeLink {
    node: Arc<Node>,
    skill: NodeId,
    session: u64,
    seq: AtomicU64,
    shared: Arc<Shared>,
    publishers: Mutex<HashMap<NodeId, Arc<Publisher<RolloutCommand>>>>,
    timeout: Duration,
    _handles: Vec<Handle>,
}

impl EdgeLink {
    /// Subscribes to reports and edge liveliness. `timeout` bounds each rollout.
    pub fn new(
        node: Arc<Node>,
        skill: NodeId,
        timeout: Duration,
    ) -> Result<Arc<Self>, TransportError> {
        let shared = Arc::new(Shared::default());
        let reports = {
            let shared = shared.clone();
            node.subscribe_keyed(&keys::all_rollout_reports(&skill), move |key, m| match m {
                Ok(report) => shared.on_report(key, report),
                Err(e) => {
                    tracing::warn!(key, "undecodable rollout report: {e}");
                    shared.reject("undecodable");
                }
            })?
        };
        let alive = {
            let shared = shared.clone();
            node.watch_liveliness(&keys::alive_edges(&skill), move |edge, alive| {
                let mut live = lock(&shared.live);
                if alive {
                    if live.insert(edge.clone()) {
                        lock(&shared.joined).push(edge);
                    }
                } else {
                    live.remove(&edge);
                    drop(live);
                    // Its rollouts in flight will never report: dropping
                    // their senders wakes their waiters with EdgeLost now,
                    // not at the time-out.
                    lock(&shared.waiting).retain(|_, w| w.edge != edge);
                }
                shared.changed.notify_all();
            })?
        };
        let session = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64 ^ u64::from(std::process::id()));
        Ok(Arc::new(Self {
            node,
            skill,
            session,
            seq: AtomicU64::new(1),
            shared,
            publishers: Mutex::new(HashMap::new()),
            timeout,
            _handles: vec![reports, alive],
        }))
    }

    /// The skill it serves.
    #[must_use]
    pub fn skill(&self) -> &NodeId {
        &self.skill
    }

    /// The zenoh node.
    #[must_use]
    pub fn node(&self) -> &Arc<Node> {
        &self.node
    }

    /// Edges alive now.
    #[must_use]
    pub fn live(&self) -> Vec<NodeId> {
        lock(&self.shared.live).iter().cloned().collect()
    }

    /// Edges that joined since the last call (for republishing the model);
    /// if none has, waits up to `within` for one to join.
    #[must_use]
    pub fn take_joined(&self, within: Duration) -> Vec<NodeId> {
        let mut joined = Vec::new();
        // Under the live lock: the liveliness callback's order, live then joined.
        let _live = self.wait_live(within, |_| {
            joined = std::mem::take(&mut *lock(&self.shared.joined));
            !joined.is_empty()
        });
        joined
    }

    /// Reports refused so far, by reason.
    #[must_use]
    pub fn rejected(&self) -> BTreeMap<String, u64> {
        lock(&self.shared.rejected)
            .iter()
            .map(|(k, v)| ((*k).to_string(), *v))
            .collect()
    }

    /// Rollouts each edge has reported.
    #[must_use]
    pub fn rollouts_per_edge(&self) -> HashMap<NodeId, u64> {
        lock(&self.shared.rollouts).clone()
    }

    /// `edge`'s status, asked for on its queryable (`None`: no answer
    /// within `timeout`, or none that parses).
    #[must_use]
    pub fn edge_status(&self, edge: &NodeId, timeout: Duration) -> Option<EdgeStatus> {
        let key = keys::status(&self.skill, edge);
        self.node
            .query_raw(&key, timeout)
            .ok()?
            .into_iter()
            .filter_map(|j| wire::from_json::<EdgeStatus>(&j).ok())
            .max_by_key(|s| s.model_version)
    }

    /// Waits until at least `n` edges are alive, at most `timeout`.
    pub fn wait_for_edges(&self, n: usize, timeout: Duration) -> Vec<NodeId> {
        let live = self.wait_live(timeout, |live| live.len() >= n);
        live.iter().cloned().collect()
    }

    /// Waits on changes of liveliness until `done` holds of the live set or
    /// `timeout` passes; returns holding the set's lock.
    fn wait_live(
        &self,
        timeout: Duration,
        mut done: impl FnMut(&BTreeSet<NodeId>) -> bool,
    ) -> MutexGuard<'_, BTreeSet<NodeId>> {
        let deadline = Instant::now() + timeout;
        let mut live = lock(&self.shared.live);
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if done(&live) || left.is_zero() {
                return live;
            }
            live = self
                .shared
                .changed
                .wait_timeout(live, left)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }

    fn publisher(&self, edge: &NodeId) -> Result<Arc<Publisher<RolloutCommand>>, RemoteError> {
        if let Some(p) = lock(&self.publishers).get(edge) {
            return Ok(p.clone());
        }
        let p = Arc::new(
            self.node
                .publisher(&keys::rollout_command(&self.skill, edge), Qos::Reliable)?,
        );
        // A put before the edge's subscriber is known would be lost.
        if !p.wait_matching(Duration::from_secs(10))? {
            return Err(RemoteError::NotListening(edge.clone()));
        }
        lock(&self.publishers).insert(edge.clone(), p.clone());
        Ok(p)
    }

    /// Sends τ with θ to `edge`; [`EdgeLink::wait`] takes its record.
    pub fn send(
        &self,
        edge: &NodeId,
        task: &Task,
        theta: &Theta,
        dmp: &DmpConfig,
    ) -> Result<Pending, RemoteError> {
        let publisher = self.publisher(edge)?;
        let id = RolloutId {
            session: self.session,
            seq: self.seq.fetch_add(1, Ordering::Relaxed),
        };
        let (tx, rx) = mpsc::channel();
        lock(&self.shared.waiting).insert(
            id,
            Waiting {
                edge: edge.clone(),
                dof: theta.dof(),
                tx,
            },
        );
        // After the insert: an edge lost from here on has its entry removed
        // by the liveliness callback; one lost before is caught here.
        if !lock(&self.shared.live).contains(edge) {
            lock(&self.shared.waiting).remove(&id);
            return Err(RemoteError::EdgeLost(edge.clone()));
        }
        let cmd = RolloutCommand {
            id,
            task: task.clone(),
            theta: theta.clone(),
            dmp: dmp.clone(),
        };
        if let Err(e) = publisher.put(&cmd) {
            lock(&self.shared.waiting).remove(&id);
            return Err(e.into());
        }
        Ok(Pending {
            id,
            edge: edge.clone(),
            rx,
        })
    }

    /// Waits (at most the link's time-out) for a sent rollout's record.
    pub fn wait(&self, pending: Pending) -> Result<RolloutRecord, RemoteError> {
        let Pending { id, edge, rx } = pending;
        let report = rx.recv_timeout(self.timeout).map_err(|e| {
            lock(&self.shared.waiting).remove(&id);
            match e {
                mpsc::RecvTimeoutError::Disconnected => RemoteError::EdgeLost(edge.clone()),
                mpsc::RecvTimeoutError::Timeout => RemoteError::Timeout {
                    edge: edge.clone(),
                    seq: id.seq,
                    timeout_s: self.timeout.as_secs_f64(),
                },
            }
        })?;
        *lock(&self.shared.rollouts).entry(edge.clone()).or_insert(0) += 1;
        match report.outcome {
            RolloutOutcome::Done(record) => Ok(record),
            RolloutOutcome::Failed(reason) => Err(RemoteError::Refused { edge, reason }),
            RolloutOutcome::Faulted(reason) => Err(RemoteError::Faulted { edge, reason }),
        }
    }

    /// Runs τ with θ on `edge` and waits for the record.
    pub fn rollout(
        &self,
        edge: &NodeId,
        task: &Task,
        theta: &Theta,
        dmp: &DmpConfig,
    ) -> Result<RolloutRecord, RemoteError> {
        let pending = self.send(edge, task, theta, dmp)?;
        self.wait(pending)
    }

    /// Runs the jobs that `next` hands out (index, τ, θ) on `edge`, keeping
    /// up to [`PIPELINE_DEPTH`] commands in flight, and gives each result to
    /// `done` with its index, in the order sent. The edge queues what it
    /// receives and runs it back to back, so that the hop and the building
    /// of the next job overlap the current rollout instead of adding to it.
    pub fn pipeline<'j>(
        &self,
        edge: &NodeId,
        dmp: &DmpConfig,
        mut next: impl FnMut() -> Option<(usize, &'j Task, &'j Theta)>,
        mut done: impl FnMut(usize, Result<RolloutRecord, RemoteError>),
    ) {
        let mut in_flight = VecDeque::with_capacity(PIPELINE_DEPTH);
        loop {
            while in_flight.len() < PIPELINE_DEPTH {
                let Some((i, task, theta)) = next() else {
                    break;
                };
                match self.send(edge, task, theta, dmp) {
                    Ok(p) => in_flight.push_back((i, p)),
                    Err(e) => done(i, Err(e)),
                }
            }
            let Some((i, p)) = in_flight.pop_front() else {
                return;
            };
            done(i, self.wait(p));
        }
    }
}

/// Commands kept in flight per edge by [`EdgeLink::pipeline`]: two would
/// cover the hop; a few more absorb the jitter of a loaded machine.
pub const PIPELINE_DEPTH: usize = 4;

/// A rollout sent and not yet reported ([`EdgeLink::send`]).
#[derive(Debug)]
pub struct Pending {
    id: RolloutId,
    edge: NodeId,
    rx: mpsc::Receiver<RolloutReport>,
}

/// The rollout runner of one edge.
pub struct RemoteRunner {
    /// The link.
    pub link: Arc<EdgeLink>,
    /// The edge.
    pub edge: NodeId,
    /// The skill's DMP (sent with each θ).
    pub dmp: DmpConfig,
}

impl RolloutRunner for RemoteRunner {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        self.link
            .rollout(&self.edge, task, theta, &self.dmp)
            .map_err(|e| RunnerError(Box::new(e)))
    }

    /// Pipelined on the edge ([`EdgeLink::pipeline`]).
    fn rollout_many(&mut self, jobs: &[(Task, Theta)]) -> Vec<Result<RolloutRecord, RunnerError>> {
        let mut results: Vec<Option<Result<RolloutRecord, RunnerError>>> =
            jobs.iter().map(|_| None).collect();
        let mut queue = jobs.iter().enumerate();
        self.link.pipeline(
            &self.edge,
            &self.dmp,
            || queue.next().map(|(i, (t, th))| (i, t, th)),
            |i, r| results[i] = Some(r.map_err(|e| RunnerError(Box::new(e)))),
        );
        collect(results)
    }
}

fn collect(
    results: Vec<Option<Result<RolloutRecord, RunnerError>>>,
) -> Vec<Result<RolloutRecord, RunnerError>> {
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(RunnerError("rollout not run".into()))))
        .collect()
}

/// Idle edges shared by several runners.
pub struct EdgePool {
    idle: Mutex<Vec<NodeId>>,
    freed: Condvar,
}

impl EdgePool {
    /// A pool of `edges`, all idle.
    #[must_use]
    pub fn new(edges: Vec<NodeId>) -> Arc<Self> {
        Arc::new(Self {
            idle: Mutex::new(edges),
            freed: Condvar::new(),
        })
    }

    fn take(&self) -> NodeId {
        let mut idle = lock(&self.idle);
        loop {
            if let Some(e) = idle.pop() {
                return e;
            }
            idle = self
                .freed
                .wait(idle)
                .unwrap_or_else(PoisonError::into_inner);
        }
    }

    fn give(&self, edge: NodeId) {
        lock(&self.idle).push(edge);
        self.freed.notify_one();
    }
}

/// A runner that sends each rollout to whichever edge of a pool is idle
/// (deterministic plants: the same record whichever edge runs it).
pub struct PooledRunner {
    /// The link.
    pub link: Arc<EdgeLink>,
    /// The pool.
    pub pool: Arc<EdgePool>,
    /// The skill's DMP.
    pub dmp: DmpConfig,
}

impl PooledRunner {
    fn run_one(&self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let edge = self.pool.take();
        let result = self.link.rollout(&edge, task, theta, &self.dmp);
        self.pool.give(edge);
        result.map_err(|e| RunnerError(Box::new(e)))
    }
}

impl RolloutRunner for PooledRunner {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        self.run_one(task, theta)
    }

    /// One worker per idle pool edge holds its edge for the batch and keeps
    /// it busy with the next jobs, pipelined ([`EdgeLink::pipeline`]).
    fn rollout_many(&mut self, jobs: &[(Task, Theta)]) -> Vec<Result<RolloutRecord, RunnerError>> {
        let workers = lock(&self.pool.idle).len().clamp(1, jobs.len().max(1));
        let next = AtomicU64::new(0);
        let results: Vec<Mutex<Option<Result<RolloutRecord, RunnerError>>>> =
            jobs.iter().map(|_| Mutex::new(None)).collect();
        std::thread::scope(|s| {
            for _ in 0..workers {
                s.spawn(|| {
                    let edge = self.pool.take();
                    self.link.pipeline(
                        &edge,
                        &self.dmp,
                        || {
                            let i = next.fetch_add(1, Ordering::Relaxed) as usize;
                            jobs.get(i).map(|(t, th)| (i, t, th))
                        },
                        |i, r| *lock(&results[i]) = Some(r.map_err(|e| RunnerError(Box::new(e)))),
                    );
                    self.pool.give(edge);
                });
            }
        });
        collect(
            results
                .into_iter()
                .map(|r| r.into_inner().unwrap_or_else(PoisonError::into_inner))
                .collect(),
        )
    }
}
