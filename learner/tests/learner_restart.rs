//! Fault test: a learner killed with SIGKILL in the middle of a training
//! session, restarted on the same `--memory`, finishes the session with no
//! consolidated sample lost and the same memory as a session that was never
//! interrupted (issue 10: durable memory, learner restart).
//!
//! Processes: one arm2 edge (`edge-worker`, max pacing) that keeps running
//! throughout, and `skillmem-learner train` processes on the same port: a
//! reference run to completion, then a run killed as soon as it reports its
//! second model version, then the same command again. The edge follows each
//! learner's new session (its status's `model_session`).
//!
//! And a learner that only serves (`serve --memory`), killed and started
//! again: the same PS(τ), bit for bit, under a new session the edge follows.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::store::{self, export};
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::keys;
use skillmem_shared::msg::{EdgeStatus, NodeId, PredictRequest};
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig};

mod common;

const SAMPLES: &str = "8";

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner"))
}

fn train(port: u16, memory: &Path) -> Command {
    learner("train", port, memory)
}

/// `skillmem-learner <command>` on `port`, connected to the edge on the next
/// one, with `--memory memory` (and `train`'s session flags).
fn learner(command: &str, port: u16, memory: &Path) -> Command {
    let mut c = Command::new(exe());
    c.arg(command);
    if command == "train" {
        c.args([
            "--samples",
            SAMPLES,
            "--seed",
            "5",
            "--min-edges",
            "1",
            "--wait-s",
            "30",
        ]);
    }
    c.args([
        "--skill",
        "arm2",
        "--listen",
        &format!("tcp/127.0.0.1:{port}"),
        "--connect",
        &format!("tcp/127.0.0.1:{}", port + 1),
        "--memory",
    ])
    .arg(memory)
    .stdin(Stdio::null())
    .stdout(Stdio::null());
    c
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skillmem-restart-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `c` to completion (≤ 120 s); returns its stderr.
fn run(c: Command) -> String {
    common::run_to_end(c, Duration::from_secs(120))
}

/// The arm2 edge `edge-1` (max pacing) on `port + 1`, connected to the learner's `port`.
fn edge(port: u16) -> EdgeProcesses {
    let program = EdgeProgram {
        path: exe(),
        subcommand: vec!["edge-worker".into()],
    };
    EdgeProcesses::spawn(&program, "edge-", 1, port + 1, port, "max").expect("edge")
}

/// A zenoh node on `port + 5` connected to the edge — opened once the edge
/// listens: a peer does not retry its `connect` endpoints.
fn monitor(port: u16) -> Node {
    Node::open(&ZenohConfig::loopback(port + 5, &[port + 1])).expect("zenoh")
}

/// `edge-1`'s status once `ready` holds of it (bounded).
fn edge_at(monitor: &Node, what: &str, ready: &dyn Fn(&EdgeStatus) -> bool) -> EdgeStatus {
    let edge = NodeId::new("edge-1").expect("valid");
    common::wait_status(monitor, "arm2", &edge, ready).unwrap_or_else(|| {
        // What it reports instead, to tell a lost version from a refused one.
        let key = keys::status(&NodeId::new("arm2").expect("valid"), &edge);
        let now = monitor
            .query_raw(&key, Duration::from_secs(2))
            .ok()
            .and_then(|r| r.into_iter().next())
            .map(|j| String::from_utf8_lossy(&j).into_owned());
        panic!("the edge did not report {what}; its status: {now:?}")
    })
}

#[test]
fn a_learner_killed_mid_session_resumes_on_its_memory_and_loses_nothing() {
    let port = 17_630;
    let _edge = edge(port);
    let (reference, crashed) = (temp("reference"), temp("crashed"));

    // The session uninterrupted.
    run(train(port, &reference));
    // The edge's status: it follows each learner's session.
    let monitor = monitor(port);
    let edge_at = |what: &str, ready: &dyn Fn(&EdgeStatus) -> bool| edge_at(&monitor, what, ready);
    let first = edge_at("the reference's last version", &|s| s.model_version == 8);

    // The same session, killed (SIGKILL) right after its second version.
    let mut child = train(port, &crashed)
        .stderr(Stdio::piped())
        .spawn()
        .expect("learner starts");
    let stderr = child.stderr.take().expect("piped");
    let mut seen = Vec::new();
    for line in BufReader::new(stderr).lines().map_while(Result::ok) {
        seen.push(line.clone());
        if line.contains("version 2 from") {
            child.kill().expect("SIGKILL");
            break;
        }
    }
    let _ = child.wait();
    let (before, _, _) = store::inspect(&crashed, store::fresh_state).expect("inspect");
    let done_before = before.samples;
    assert!(
        (2..8).contains(&done_before),
        "killed after {done_before} samples: {seen:?}"
    );

    eprintln!("killed after {done_before} consolidated samples");
    // The edge left the finished session for the new one (a version lower
    // than the one it held: a new session, not a version jump) and kept
    // running while no learner was there. The kill may come between a
    // sample's journal entry and its publication: version 1 or later.
    let mid = edge_at("the killed learner's versions", &|s| {
        (1..=done_before).contains(&s.model_version) && s.model_session != first.model_session
    });
    // Restarted: it resumes, redoing only the task(s) in flight.
    let log = run(train(port, &crashed));
    assert!(
        log.contains(&format!(
            "resuming session 5: {done_before} of {SAMPLES} tasks consolidated already"
        )),
        "{log}"
    );
    let a = export::export(&reference).expect("export reference");
    let b = export::export(&crashed).expect("export crashed");
    assert_eq!(a.entries.len(), 8);
    // Every sample once, in the same order, with the same θ*, and so the same
    // memory, bit for bit.
    assert_eq!(b.entries, a.entries);
    let (_, sa, _) = store::inspect(&reference, store::fresh_state).expect("inspect");
    let (_, sb, _) = store::inspect(&crashed, store::fresh_state).expect("inspect");
    assert_eq!(sa, sb);
    let end = edge_at("the resumed session's last version", &|s| {
        s.model_version == 8 && s.rollouts > mid.rollouts && s.model_session != mid.model_session
    });
    assert_eq!(end.faults, 0);
    let _ = std::fs::remove_dir_all(&reference);
    let _ = std::fs::remove_dir_all(&crashed);
}

/// A learner that only serves (`serve --memory`), killed with SIGKILL and
/// started again on the same directory, serves the same memory — the same
/// PS(τ), bit for bit — under a new session, which the edge (running all
/// along) follows.
#[test]
fn a_serving_learner_killed_and_restarted_serves_the_same_memory_as_a_new_session() {
    let port = 17_640;
    let _edge = edge(port);
    let memory = temp("served");
    run(train(port, &memory));

    let monitor = monitor(port);
    let skill = NodeId::new("arm2").expect("valid");
    let edge_at = |what: &str, ready: &dyn Fn(&EdgeStatus) -> bool| edge_at(&monitor, what, ready);
    let trained = edge_at("the session's last version", &|s| s.model_version == 8);
    let serve = || {
        let mut c = learner("serve", port, &memory);
        c.arg("--connect")
            .arg(format!("tcp/127.0.0.1:{}", port + 5))
            .stderr(Stdio::null());
        common::KillOnDrop::spawn(c)
    };
    let probe = Task(vec![ShapeFamily::shape_of_index(42), 0.7]);
    let predict = || -> Theta {
        let query = keys::predict(&skill);
        assert!(monitor
            .wait_queryable(&query, Duration::from_secs(20))
            .expect("matching"));
        monitor
            .query(
                &query,
                &PredictRequest {
                    task: probe.clone(),
                },
                Duration::from_secs(5),
            )
            .expect("query")
            .into_iter()
            .flatten()
            .next()
            .expect("a prediction")
    };

    let mut first = serve();
    let a = edge_at("the first server's session", &|s| {
        s.model_version == 8 && s.model_session != trained.model_session
    });
    let theta_a = predict();
    first.kill();
    let mut second = serve();
    let b = edge_at("the restarted server's session", &|s| {
        s.model_version == 8 && s.model_session != a.model_session
    });
    let theta_b = predict();
    second.kill();
    let bits = |t: &Theta| t.values().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&theta_a), bits(&theta_b));
    assert!(!theta_a.is_zero());
    assert_eq!(b.faults, 0);
    assert_eq!(b.model_learner.as_deref(), Some("learner-1"));
    let _ = std::fs::remove_dir_all(&memory);
}
