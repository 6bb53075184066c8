//! The learner and edge processes over loopback zenoh.
//!
//! The learner runs in the test process (the library's service); the edges are
//! real processes (`skillmem-learner edge-worker`, the edge's `run`), killed
//! when the test ends. Every test has its own ports; every wait is on
//! liveliness or a reply, bounded in time — never a sleep to synchronise.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use skillmem_lab::record::Recorder;
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train;
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::keys;
use skillmem_shared::msg::{EdgeStatus, ExecRequest, LearnerStatus, NodeId, RolloutOutcome};
use skillmem_shared::task::Task;
use skillmem_shared::wire;
use skillmem_transport::{Node, ZenohConfig};

const WAIT: Duration = Duration::from_secs(60);

mod common;

fn wait_status(
    node: &Node,
    edge: &NodeId,
    ready: impl Fn(&EdgeStatus) -> bool,
) -> Option<EdgeStatus> {
    common::wait_status(node, "arm2", edge, ready)
}

fn program() -> EdgeProgram {
    EdgeProgram {
        path: PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner")),
        subcommand: vec!["edge-worker".into()],
    }
}

fn learner(port: u16) -> LearnerService {
    let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[])).expect("zenoh opens"));
    LearnerService::start(
        node,
        arm2_spec(3),
        NodeId::new("learner").expect("valid"),
        WAIT,
    )
    .expect("service starts")
}

fn tasks(n: usize) -> Vec<Task> {
    (0..n)
        .map(|i| {
            Task(vec![
                ShapeFamily::shape_of_index(1 + 23 * i),
                0.4 * i as f64,
            ])
        })
        .collect()
}

#[test]
fn two_edges_train_one_memory_and_both_contribute() {
    let port = 17_510;
    let service = learner(port);
    let edges = EdgeProcesses::spawn(&program(), "edge-", 2, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(2, WAIT);
    assert_eq!(live.len(), 2, "edges alive: {live:?}");
    service.greet_new_edges(Duration::ZERO);
    // The first edge's pushed status changes, collected during the session.
    let skill = NodeId::new("arm2").expect("valid");
    let (tx, pushed) = mpsc::channel();
    let _pushes = service
        .link()
        .node()
        .subscribe_raw(&keys::status(&skill, &edges.ids()[0]), move |json| {
            let _ = tx.send(json);
        })
        .expect("subscribe");
    // The learner's progress, as any client sees it.
    let (ptx, progress) = mpsc::channel();
    let _progress = service
        .link()
        .node()
        .subscribe_raw(&keys::all_progress(&skill), move |json| {
            let _ = ptx.send(json);
        })
        .expect("subscribe");
    let dir = std::env::temp_dir().join(format!("skillmem-train-rec-{}", std::process::id()));
    let recorder = Recorder::create(&dir.join("arm2-train.mcap"), "arm2").expect("recorder");
    let result = train(&service, tasks(4), &live, &|_, _| {}, Some(&recorder)).expect("session");
    assert_eq!(result.snapshots.last().map(|m| m.version), Some(4));
    // One progress message per rollout and per task, each task's count of
    // rollout messages its report's, the versions 1–4.
    let mut rollout_msgs: HashMap<String, usize> = HashMap::new();
    let mut task_msgs = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while task_msgs.len() < 4 {
        let json = progress
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .expect("progress before the deadline");
        let v: serde_json::Value = serde_json::from_slice(&json).expect("JSON");
        assert_eq!(v["learner"], "learner", "{v}");
        match v["kind"].as_str() {
            Some("rollout") => {
                assert!(v["mse"].as_f64().is_some_and(f64::is_finite), "{v}");
                assert!(v["delay_s"].as_f64().is_some(), "{v}");
                *rollout_msgs.entry(v["task"].to_string()).or_default() += 1;
            }
            Some("task") => task_msgs.push(v),
            other => panic!("unexpected progress kind {other:?}"),
        }
    }
    for (edge, report) in &result.reports {
        let task_v = serde_json::to_value(&report.task.0).expect("json");
        let task = task_v.to_string();
        let msg = task_msgs
            .iter()
            .find(|v| v["task"] == task_v)
            .expect("a task message per report");
        assert_eq!(msg["edge"], edge.as_str());
        assert_eq!(msg["rollouts"].as_u64(), Some(report.rollouts as u64));
        assert_eq!(msg["model_version"].as_u64(), Some(report.version));
        assert_eq!(
            rollout_msgs.get(&task).copied(),
            Some(report.rollouts),
            "{task}"
        );
    }
    let recorded = recorder.finish().expect("recording");
    // Every consolidated version reached the edge as a pushed change, with
    // its rollout count never going back.
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut versions = Vec::new();
    let mut rollouts = 0;
    while versions.last() != Some(&4) {
        let json = pushed
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .expect("a pushed status before the deadline");
        let s: EdgeStatus = wire::from_json(&json).expect("json");
        assert!(s.rollouts >= rollouts, "rollouts went back: {s:?}");
        rollouts = s.rollouts;
        if versions.last() != Some(&s.model_version) {
            versions.push(s.model_version);
        }
    }
    assert!(
        [1, 2, 3, 4].iter().all(|v| versions.contains(v)),
        "pushed versions {versions:?}"
    );
    let per_edge = service.link().rollouts_per_edge();
    for e in edges.ids() {
        assert!(
            per_edge.get(e).copied().unwrap_or(0) > 0,
            "{e} ran no rollout: {per_edge:?}"
        );
    }
    // The recording holds every rollout, on its edge's own channels, and
    // every consolidated task with the edge that learnt it.
    let bytes = std::fs::read(dir.join("arm2-train.mcap")).expect("recording");
    let mut signals: HashMap<String, u64> = HashMap::new();
    let mut learnt = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("message");
        let v: serde_json::Value = serde_json::from_slice(&m.data).expect("JSON");
        if m.channel.topic == "/learner/task" {
            learnt.push((v["n"].as_u64(), v["edge"].as_str().map(str::to_string)));
        } else {
            *signals.entry(m.channel.topic.clone()).or_default() += 1;
        }
    }
    let total: u64 = per_edge.values().sum();
    assert_eq!(recorded.rollouts, total);
    for e in edges.ids() {
        for signal in ["q_ref", "q", "u_ffwd", "u_fb"] {
            let topic = format!("/{e}/{signal}");
            assert_eq!(
                signals.get(&topic).copied(),
                per_edge.get(e).copied(),
                "{topic}"
            );
        }
    }
    assert_eq!(signals.len(), 4 * edges.ids().len(), "{signals:?}");
    learnt.sort();
    assert_eq!(
        learnt.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
        [1, 2, 3, 4].map(Some)
    );
    let by: Vec<String> = result.reports.iter().map(|(e, _)| e.to_string()).collect();
    let mut recorded_by: Vec<String> = learnt.into_iter().filter_map(|(_, e)| e).collect();
    let mut by_sorted = by;
    by_sorted.sort();
    recorded_by.sort();
    assert_eq!(recorded_by, by_sorted);
    let _ = std::fs::remove_dir_all(&dir);
    // Both edges received the final model version.
    for e in edges.ids() {
        let s = wait_status(service.link().node(), e, |s| s.model_version == 4);
        assert!(s.is_some(), "{e} never reported model version 4");
    }
    // The learner's status is JSON any client can read.
    let raw = service
        .link()
        .node()
        .query_raw(
            &keys::status(&skill, &NodeId::new("learner").expect("valid")),
            Duration::from_secs(2),
        )
        .expect("query");
    let status: LearnerStatus = wire::from_json(&raw[0]).expect("json");
    assert_eq!(
        (status.model_version, status.samples, status.edges.len()),
        (4, 4, 2)
    );
}

#[test]
fn a_late_joining_edge_receives_the_latest_model() {
    let port = 17_530;
    let service = learner(port);
    let _first =
        EdgeProcesses::spawn(&program(), "early-", 1, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(1, WAIT);
    train(&service, tasks(2), &live, &|_, _| {}, None).expect("session");
    assert_eq!(service.latest().version, 2);
    // Now a new edge joins: it asks for model/latest, and the learner greets it.
    let late = EdgeProcesses::spawn(&program(), "late-", 1, port + 5, port, "max").expect("spawn");
    assert_eq!(service.link().wait_for_edges(2, WAIT).len(), 2);
    service.greet_new_edges(Duration::ZERO);
    let s = wait_status(service.link().node(), &late.ids()[0], |s| {
        s.model_version == 2
    });
    assert!(s.is_some(), "the late edge never had model version 2");
}

#[test]
fn an_edge_executes_from_its_local_model_with_the_learner_stopped() {
    let port = 17_550;
    let service = learner(port);
    let edge = EdgeProcesses::spawn(&program(), "solo-", 1, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(1, WAIT);
    train(&service, tasks(3), &live, &|_, _| {}, None).expect("session");
    let trained = service.latest();
    assert!(
        wait_status(service.link().node(), &edge.ids()[0], |s| s.model_version
            == 3)
        .is_some()
    );
    // Stop the learner: its session closes, its liveliness token is gone.
    let node = service.link().node().clone();
    drop(service);
    if let Ok(node) = Arc::try_unwrap(node) {
        node.close().expect("close");
    }
    // A plain client (own port, connecting to the edge) asks the edge to run a task.
    let client = Node::open(&ZenohConfig::loopback(port + 9, &[port + 1])).expect("client");
    let skill = NodeId::new("arm2").expect("valid");
    let exec = keys::exec(&skill, &edge.ids()[0]);
    assert!(
        client.wait_queryable(&exec, WAIT).expect("query"),
        "edge exec not reachable"
    );
    let task = tasks(3)[1].clone();
    let replies = client
        .query(
            &exec,
            &ExecRequest { task: task.clone() },
            Duration::from_secs(30),
        )
        .expect("query");
    let report = replies
        .into_iter()
        .next()
        .expect("one reply")
        .expect("ok reply");
    assert_eq!(report.model_version, 3);
    let RolloutOutcome::Done(record) = report.outcome else {
        panic!("exec failed: {:?}", report.outcome);
    };
    // It used PS(τ) of the trained memory: far better than zero feed-forward on a trained task.
    let theta = trained.predict(&task).expect("in space");
    assert!(!theta.is_zero());
    let robot = skillmem_robots::robot::arm2::Arm2Robot::default();
    let zero = robot
        .execute(&task, &robot.zero_ffwd())
        .expect("runs")
        .mse();
    assert!(
        record.mse() < 0.5 * zero,
        "exec MSE {} vs zero-ffwd {zero}",
        record.mse()
    );
}

/// Pipelined rollouts (several commands in flight on one edge, as a test set
/// is run): every one comes back, in order, with its own record. Once a
/// finished job could be dropped when the control side held more jobs than
/// its return ring had room for; the edge now keeps at most
/// `link::MAX_IN_FLIGHT` there (its control thread asserts it in this build).
#[test]
fn a_burst_of_pipelined_rollouts_all_come_back() {
    use skillmem_lab::runner::RolloutRunner;
    use skillmem_lab::service::edges::RemoteRunner;
    use skillmem_shared::dmp::Theta;

    let port = 17_540;
    let service = learner(port);
    let _edges =
        EdgeProcesses::spawn(&program(), "edge-", 1, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(1, WAIT);
    assert_eq!(live.len(), 1);
    let spec = arm2_spec(3);
    let mut runner = RemoteRunner {
        link: service.link().clone(),
        edge: live[0].clone(),
        dmp: spec.dmp.clone(),
    };
    let jobs: Vec<(Task, Theta)> = (0..120)
        .map(|i| {
            let mut theta = Theta::zeros(2, spec.dmp.params_per_dof());
            theta.of_dof_mut(0)[5] = i as f64 * 1e-3;
            (
                Task(vec![ShapeFamily::shape_of_index(1 + i % 100), 1.0]),
                theta,
            )
        })
        .collect();
    let start = Instant::now();
    let records = runner.rollout_many(&jobs);
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    for (i, r) in records.iter().enumerate() {
        let r = r.as_ref().unwrap_or_else(|e| panic!("rollout {i}: {e}"));
        // Each record is its own job's: the feed-forward it played.
        let u0 = runner.rollout(&jobs[i].0, &jobs[i].1).expect("rollout");
        assert_eq!(r.u_ffwd, u0.u_ffwd, "rollout {i}");
        if i >= 10 {
            break;
        }
    }
    assert_eq!(records.len(), 120);
}

/// An edge killed (SIGKILL) in the middle of a session: its rollout in flight
/// fails at once (its liveliness token went away), its task goes to the
/// other edge, and the session consolidates every task.
#[test]
fn a_killed_edge_hands_its_task_to_another() {
    let port = 17_560;
    let service = learner(port);
    let mut edges =
        EdgeProcesses::spawn(&program(), "edge-", 2, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(2, WAIT);
    assert_eq!(live.len(), 2);
    service.greet_new_edges(Duration::ZERO);
    let victim = edges.ids()[0].clone();
    let (tx, rx) = mpsc::channel::<()>();
    let killer = std::thread::spawn(move || {
        // Kill the first edge as soon as the first task is consolidated.
        let _ = rx.recv_timeout(Duration::from_secs(30));
        edges.kill(0);
        edges
    });
    let start = Instant::now();
    let tx = std::sync::Mutex::new(Some(tx));
    let eight: Vec<Task> = (0..8)
        .map(|i| {
            Task(vec![
                ShapeFamily::shape_of_index(1 + 13 * i),
                (0.3 * i as f64) % 2.0,
            ])
        })
        .collect();
    let result = train(
        &service,
        eight,
        &live,
        &|_, _| {
            if let Some(tx) = tx.lock().expect("lock").take() {
                let _ = tx.send(());
            }
        },
        None,
    )
    .expect("the session completes on the surviving edge");
    let _edges = killer.join().expect("killer");
    assert_eq!(result.reports.len(), 8, "every task consolidated");
    assert_eq!(result.snapshots.last().map(|m| m.version), Some(8));
    // Well inside the 60 s rollout time-out: the loss was seen, not waited out.
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    let by_victim = result.reports.iter().filter(|(e, _)| *e == victim).count();
    assert!(by_victim < 8, "the surviving edge learnt the rest");
}

/// The session's only edge is killed mid-session and comes back (restarted
/// under its name): the session waits for it and learns every task.
#[test]
fn a_session_whose_only_edge_comes_back_learns_every_task() {
    let port = 17_830;
    let service = learner(port);
    let edges = EdgeProcesses::spawn(&program(), "edge-", 1, port + 1, port, "max").expect("spawn");
    let live = service.link().wait_for_edges(1, WAIT);
    assert_eq!(live.len(), 1);
    service.greet_new_edges(Duration::ZERO);
    let (tx, rx) = mpsc::channel::<()>();
    let (killed_tx, killed) = mpsc::channel::<()>();
    let killed = std::sync::Mutex::new(killed);
    let restarter = std::thread::spawn(move || {
        let mut edges = edges;
        let _ = rx.recv_timeout(Duration::from_secs(30));
        edges.kill(0);
        let _ = killed_tx.send(());
        std::thread::sleep(Duration::from_millis(500));
        // The same name on another port: the edge restarted.
        let again =
            EdgeProcesses::spawn(&program(), "edge-", 1, port + 5, port, "max").expect("respawn");
        (edges, again)
    });
    let tx = std::sync::Mutex::new(Some(tx));
    let started = Instant::now();
    let result = train(
        &service,
        tasks(4),
        &live,
        &|_, _| {
            // After the first task: the edge dies before the next rollout.
            if let Some(tx) = tx.lock().expect("lock").take() {
                let _ = tx.send(());
                let _ = killed
                    .lock()
                    .expect("lock")
                    .recv_timeout(Duration::from_secs(30));
            }
        },
        None,
    )
    .expect("the session waits for its edge and completes");
    let _edges = restarter.join().expect("restarter");
    assert_eq!(result.reports.len(), 4, "every task consolidated");
    assert_eq!(result.snapshots.last().map(|m| m.version), Some(4));
    // It waited for the restart (half a second after the kill).
    assert!(
        started.elapsed() >= Duration::from_millis(500),
        "{:?}",
        started.elapsed()
    );
}

/// A record nobody subscribes to (the learner or the router away when the
/// rollout ends) is held by the edge and delivered once a subscriber is
/// back; the status counts what is held.
#[test]
fn a_record_nobody_hears_is_held_and_delivered_later() {
    use skillmem_shared::dmp::Theta;
    use skillmem_shared::msg::{RolloutCommand, RolloutId, RolloutReport};
    use skillmem_transport::Qos;

    let port = 17_580;
    // No learner: the test's node sends a command and does not listen yet.
    let node = Node::open(&ZenohConfig::loopback(port, &[])).expect("zenoh");
    let edges = EdgeProcesses::spawn(&program(), "edge-", 1, port + 1, port, "max").expect("spawn");
    let edge = edges.ids()[0].clone();
    let skill = NodeId::new("arm2").expect("valid");
    let commands = node
        .publisher(&keys::rollout_command(&skill, &edge), Qos::Reliable)
        .expect("publisher");
    assert!(commands.wait_matching(WAIT).expect("matching"));
    let spec = arm2_spec(3);
    let id = RolloutId { session: 5, seq: 1 };
    commands
        .put(&RolloutCommand {
            id,
            task: Task(vec![0.3, 1.0]),
            theta: Theta::zeros(2, spec.dmp.params_per_dof()),
            dmp: spec.dmp.clone(),
        })
        .expect("put");
    let held = wait_status(&node, &edge, |s| s.rollouts == 1 && s.records_held == 1);
    assert!(held.is_some(), "the edge holds the record nobody heard");
    // A subscriber comes: the held record arrives.
    let (tx, rx) = mpsc::channel::<RolloutReport>();
    let _records = node
        .subscribe(&keys::rollout_report(&skill, &edge), move |m| {
            if let Ok(r) = m {
                let _ = tx.send(r);
            }
        })
        .expect("subscribe");
    let report = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("the held record arrives");
    assert_eq!(report.id, id);
    assert!(matches!(report.outcome, RolloutOutcome::Done(_)));
    let s = wait_status(&node, &edge, |s| s.records_held == 0).expect("status");
    assert_eq!(s.records_dropped, 0);
}
