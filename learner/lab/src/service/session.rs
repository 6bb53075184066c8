//! A training session: each live edge gets its own training task.
//!
//! One worker thread per edge takes the next task, gets θ₀ = PS(τ) and the
//! delay prior from the shared skill (locked briefly), iterates ILC with its
//! edge ([`crate::optimize::optimize`] through a
//! [`super::edges::RemoteRunner`]), then consolidates (τ, θ*) into the shared
//! memory (locked briefly, so consolidations are serialised) and publishes the
//! new model version to every edge. A task started while another is being
//! learnt begins from the model version current at its start. An edge lost
//! mid-task (its liveliness token gone: the rollout in flight fails at once
//! with `EdgeLost`), or one that never listens or answers (`NotListening`
//! after 10 s, `Timeout` after the rollout time-out: a liveliness token is
//! all it takes to look like an edge), gives its task back to the queue
//! ([`super::work_queue`]), for another edge; when every edge is lost with
//! tasks left, the session waits (the retry policy's `ready_wait_s`) for
//! edges to come back and goes on with them, at most `requeues` times, and
//! fails only if none does. A rollout whose plant faulted (the edge went to its
//! safe state, e.g. its robot's packets stopped) runs again once the edge
//! says its plant is ready, the task's ILC state kept ([`super::retry`]);
//! after the policy's tries the task goes back to the end of the queue, and
//! after its re-queues it is set aside ([`SessionResult::set_aside`]) while
//! the session goes on. A skill that probes its delay probes on the first
//! edge that answers; those that did not are left out of the session.

use skillmem_shared::sync::lock;
use std::collections::VecDeque;
use std::sync::atomic::Ordering;
use std::sync::{Mutex, PoisonError};
use std::time::Duration;

use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{NodeId, Progress};
use skillmem_shared::task::Task;

use super::edges::{EdgeLink, RemoteError, RemoteRunner};
use super::learner::LearnerService;
use super::retry::{chain, EdgeReady, RetryCounts, RetryPolicy, RetryingRunner};
use super::work_queue::WorkQueue;
use crate::optimize::{optimize_observed, RolloutSeen};
use crate::record::Recorder;
use crate::runner::RolloutRunner;
use crate::skill::{Skill, TaskReport};
use crate::store::SessionTag;

/// What a session produced.
#[derive(Clone, Debug, Default)]
pub struct SessionResult {
    /// Each task's report with the edge that learnt it, in consolidation order.
    pub reports: Vec<(NodeId, TaskReport)>,
    /// The model after each consolidation (`snapshots[n − 1]` has version n of this session).
    pub snapshots: Vec<ElmModel>,
    /// Rollouts run again after a plant fault.
    pub retries: u64,
    /// Tasks given back to the queue after their rollouts kept faulting.
    pub requeues: u64,
    /// Tasks set aside after their re-queues, with the last fault: not learnt.
    pub set_aside: Vec<(Task, String)>,
}

/// A task in the session's queue.
#[derive(Clone, Debug)]
struct Queued {
    tag: Option<SessionTag>,
    task: Task,
    /// Times it came back after its rollouts kept faulting.
    requeues: u32,
}

/// Joins scoped workers; the first error (or panic) wins.
fn join_all(
    workers: Vec<std::thread::ScopedJoinHandle<'_, anyhow::Result<()>>>,
    what: &str,
) -> anyhow::Result<()> {
    for w in workers {
        w.join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("a {what} worker panicked")))?;
    }
    Ok(())
}

/// Learns `tasks` with `edges`; `progress` is called after each
/// consolidation. With a `recorder`, every rollout (on its edge's channels)
/// and every consolidated task go into its MCAP file.
pub fn train(
    service: &LearnerService,
    tasks: Vec<Task>,
    edges: &[NodeId],
    progress: &(dyn Fn(&NodeId, &TaskReport) + Sync),
    recorder: Option<&Recorder>,
) -> anyhow::Result<SessionResult> {
    let queue = tasks.into_iter().map(|t| (None, t)).collect();
    run(service, queue, edges, progress, recorder)
}

/// The tasks of the session `seed` still to learn: those whose
/// [`SessionTag`] the skill's memory directory has not consolidated yet
/// (all of them without one), tagged.
#[must_use]
pub fn remaining(service: &LearnerService, seed: u64, tasks: Vec<Task>) -> Vec<(SessionTag, Task)> {
    let skill = lock(service.skill());
    tasks
        .into_iter()
        .enumerate()
        .map(|(i, t)| {
            (
                SessionTag {
                    seed,
                    index: i as u64,
                },
                t,
            )
        })
        .filter(|(tag, _)| skill.store().is_none_or(|s| !s.done().contains(tag)))
        .collect()
}

/// Learns the tasks of session `seed` that are not consolidated yet
/// ([`remaining`]), each consolidated with its tag: a learner restarted
/// on the same memory directory after a crash resumes the session, redoing
/// only the tasks that were in flight.
pub fn train_session(
    service: &LearnerService,
    seed: u64,
    tasks: Vec<Task>,
    edges: &[NodeId],
    progress: &(dyn Fn(&NodeId, &TaskReport) + Sync),
    recorder: Option<&Recorder>,
) -> anyhow::Result<SessionResult> {
    let queue = remaining(service, seed, tasks)
        .into_iter()
        .map(|(tag, t)| (Some(tag), t))
        .collect();
    run(service, queue, edges, progress, recorder)
}

fn run(
    service: &LearnerService,
    queue: VecDeque<(Option<SessionTag>, Task)>,
    edges: &[NodeId],
    progress: &(dyn Fn(&NodeId, &TaskReport) + Sync),
    recorder: Option<&Recorder>,
) -> anyhow::Result<SessionResult> {
    anyhow::ensure!(!edges.is_empty(), "no edge to train with");
    let queue = WorkQueue::new(queue.into_iter().map(|(tag, task)| Queued {
        tag,
        task,
        requeues: 0,
    }));
    let counts = RetryCounts::default();
    let policy = service.retry();
    // Why each edge that gave its task back did so (for the error if all did).
    let given_back = Mutex::new(Vec::<String>::new());
    let result = Mutex::new(SessionResult::default());
    let (ilc, dmp) = {
        let s = lock(service.skill());
        (s.spec().ilc.clone(), s.spec().dmp.clone())
    };
    // A skill whose delay comes from a probe measures it first, on the
    // first edge that answers; those that did not get no worker.
    let mut edges: Vec<&NodeId> = edges.iter().collect();
    if lock(service.skill()).needs_probe() {
        // Measured without holding the skill (a silent edge costs its wait).
        let spec = lock(service.skill()).spec().clone();
        let mut probed = false;
        let mut silent = Vec::new();
        for &edge in &edges {
            let mut runner = retrying(service, edge, &dmp, recorder, policy, &counts);
            match Skill::measure_probe(&spec, &mut runner) {
                Ok(d) => {
                    tracing::info!("delay probe on {edge}: {d:?}");
                    if let Some(d) = d {
                        lock(service.skill()).record_probe(d)?;
                    }
                    probed = true;
                    break;
                }
                Err(e) if RemoteError::is_edge_unavailable(&e) => {
                    let why = chain(&e);
                    tracing::warn!("delay probe on {edge} failed ({why}); trying the next edge");
                    lock(&given_back).push(format!("{edge}: {why}"));
                    silent.push(edge.clone());
                }
                Err(e) => return Err(e.into()),
            }
        }
        anyhow::ensure!(
            probed,
            "delay probe: no edge of the session answered ({})",
            lock(&given_back).join("; ")
        );
        edges.retain(|e| !silent.contains(e));
    }
    let mut edges: Vec<NodeId> = edges.into_iter().cloned().collect();
    // Rounds: when every edge of one has been lost with tasks left, the
    // session waits for edges to come back (an edge restarted, a network
    // healed) and goes on with them; at most the policy's re-queues more.
    let mut round = 0;
    loop {
        std::thread::scope(|scope| {
            let workers: Vec<_> = edges
                .iter()
                .map(|edge| {
                    let (queue, result, ilc, dmp, given_back, counts) =
                        (&queue, &result, &ilc, &dmp, &given_back, &counts);
                    scope.spawn(move || -> anyhow::Result<()> {
                        let mut runner = retrying(service, edge, dmp, recorder, policy, counts);
                        let mut maps = MapCache::new(dmp.clone());
                        loop {
                            let Some(taken) = queue.take() else {
                                return Ok(());
                            };
                            let Queued {
                                tag,
                                task,
                                requeues,
                            } = taken.task().clone();
                            let start = lock(service.skill()).begin_task(&task)?;
                            let mut seen = |r: &RolloutSeen| {
                                service.publish_progress(&Progress::Rollout {
                                    learner: service.id().to_string(),
                                    edge: edge.to_string(),
                                    task: task.0.clone(),
                                    rollout: r.rollout,
                                    mse: r.mse,
                                    delay_s: r.delay.seconds,
                                });
                            };
                            let outcome = match optimize_observed(
                                &mut runner,
                                &task,
                                start,
                                ilc,
                                &mut maps,
                                &mut seen,
                            ) {
                                Ok(o) => o,
                                // Its edge is gone or silent: the task goes
                                // back to the queue for another edge, this
                                // worker ends.
                                Err(e) if RemoteError::is_edge_unavailable(&e) => {
                                    let why = chain(&e);
                                    tracing::warn!(
                                        "edge {edge} lost during task {:?} ({why}): re-queued",
                                        task.0
                                    );
                                    lock(given_back).push(format!("{edge}: {why}"));
                                    taken.give_back();
                                    return Ok(());
                                }
                                // Its rollouts kept faulting: the task goes to
                                // the end of the queue (its ILC progress is
                                // lost), or, after its re-queues, aside.
                                Err(e) if RemoteError::is_plant_fault(&e) => {
                                    let why = chain(&e);
                                    if requeues < policy.requeues {
                                        tracing::warn!(
                                            "task {:?} on {edge}: {} faulted rollouts in a row ({why}): re-queued",
                                            task.0, policy.tries
                                        );
                                        counts.requeues.fetch_add(1, Ordering::Relaxed);
                                        taken.requeue(Queued {
                                            tag,
                                            task,
                                            requeues: requeues + 1,
                                        });
                                    } else {
                                        tracing::error!(
                                            "task {:?} set aside after {requeues} re-queues ({why})",
                                            task.0
                                        );
                                        lock(result).set_aside.push((task, why));
                                    }
                                    continue;
                                }
                                Err(e) => {
                                    return Err(anyhow::Error::new(e)
                                        .context(format!("training task {:?} on {edge}", task.0)))
                                }
                            };
                            let (report, snapshot) = {
                                let mut s = lock(service.skill());
                                let report = s.finish_session_task(&task, &outcome, tag)?;
                                (report, s.memory().snapshot())
                            };
                            service.publish(snapshot.clone());
                            service.greet_new_edges(Duration::ZERO);
                            progress(edge, &report);
                            let mut r = lock(result);
                            let n = r.reports.len() + 1;
                            if let Some(rec) = recorder {
                                rec.session_task(n, edge.as_str(), &report);
                            }
                            let task_progress = Progress::Task {
                                learner: service.id().to_string(),
                                edge: edge.to_string(),
                                n,
                                task: task.0.clone(),
                                rollouts: report.rollouts,
                                first_mse: report.first_mse,
                                best_mse: report.best_mse,
                                stop: format!("{:?}", report.reason),
                                delay_s: report.delay.seconds,
                                delay_source: format!("{:?}", report.delay.source),
                                model_version: report.version,
                            };
                            r.reports.push((edge.clone(), report));
                            r.snapshots.push(snapshot);
                            drop(r);
                            service.publish_progress(&task_progress);
                        }
                    })
                })
                .collect();
            join_all(workers, "training")
        })?;
        if queue.left() == 0 || round >= policy.requeues {
            break;
        }
        round += 1;
        let wait = Duration::from_secs_f64(policy.ready_wait_s);
        tracing::warn!(
            "{} tasks left and every edge of the session lost: waiting up to {wait:?} for edges",
            queue.left()
        );
        let live = service.link().wait_for_edges(1, wait);
        if live.is_empty() {
            break;
        }
        edges = live;
    }
    let left = queue.left();
    anyhow::ensure!(
        left == 0,
        "{left} training tasks left: every edge of the session was lost or did not answer ({})",
        lock(&given_back).join("; ")
    );
    let mut r = result.into_inner().unwrap_or_else(PoisonError::into_inner);
    r.snapshots.sort_by_key(|m| m.version);
    (r.retries, r.requeues) = counts.get();
    Ok(r)
}

/// The runner of `edge` ([`remote`]) with faulted rollouts retried.
fn retrying<'a>(
    service: &LearnerService,
    edge: &NodeId,
    dmp: &DmpConfig,
    recorder: Option<&'a Recorder>,
    policy: RetryPolicy,
    counts: &'a RetryCounts,
) -> RetryingRunner<'a> {
    let ready = EdgeReady {
        link: service.link().clone(),
        edge: edge.clone(),
    };
    RetryingRunner::new(
        remote(service.link(), edge, dmp, recorder),
        Box::new(ready),
        policy,
        counts,
    )
}

/// The runner of `edge`, recorded when there is a `recorder`.
fn remote<'a>(
    link: &std::sync::Arc<EdgeLink>,
    edge: &NodeId,
    dmp: &DmpConfig,
    recorder: Option<&'a Recorder>,
) -> Box<dyn RolloutRunner + Send + 'a> {
    let runner = Box::new(RemoteRunner {
        link: link.clone(),
        edge: edge.clone(),
        dmp: dmp.clone(),
    });
    match recorder {
        Some(r) => r.edge_runner(edge.as_str(), runner),
        None => runner,
    }
}

/// Joint MSE of every `(model, task)` pair with θ = model.PS(τ), spread over
/// `edges`; `mse[i][k]` for `models[i]` and `tasks[k]`; with a `recorder`,
/// every rollout is recorded.
pub fn evaluate(
    link: &std::sync::Arc<EdgeLink>,
    edges: &[NodeId],
    models: &[ElmModel],
    tasks: &[Task],
    recorder: Option<&Recorder>,
) -> anyhow::Result<Vec<Vec<f64>>> {
    let jobs: Mutex<VecDeque<(usize, usize)>> = Mutex::new(
        (0..models.len())
            .flat_map(|i| (0..tasks.len()).map(move |k| (i, k)))
            .collect(),
    );
    let out = Mutex::new(vec![vec![f64::NAN; tasks.len()]; models.len()]);
    std::thread::scope(|scope| {
        let workers: Vec<_> = edges
            .iter()
            .map(|edge| {
                let (jobs, out) = (&jobs, &out);
                scope.spawn(move || -> anyhow::Result<()> {
                    loop {
                        let Some((i, k)) = lock(jobs).pop_front() else {
                            return Ok(());
                        };
                        let model = &models[i];
                        let theta: Theta = model.predict(&tasks[k])?;
                        let mut runner = remote(link, edge, &model.dmp, recorder);
                        let mse = runner.rollout(&tasks[k], &theta)?.mse();
                        lock(out)[i][k] = mse;
                    }
                })
            })
            .collect();
        join_all(workers, "evaluation")
    })?;
    Ok(out.into_inner().unwrap_or_else(PoisonError::into_inner))
}
