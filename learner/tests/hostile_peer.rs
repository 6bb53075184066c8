//! A hostile peer on the mesh (issue 10): it repeats the model forgery the
//! review found (version 2⁶², β NaN), invents sessions and learners, and
//! puts garbage, truncated envelopes, NaN and oversized vectors on the
//! edge's keys. The edge (a real process) takes none of it: its model
//! version keeps following the real learner, nothing invalid is run, and
//! its status counts every refusal by reason. Then, while the peer floods
//! every key and answers each command with forged reports, the learner
//! trains on: it refuses every forged report and learns exactly what an
//! undisturbed in-process run learns.
//!
//! Peer mode, as `deploy/edge-sim.toml`: without a router's access control
//! this is the whole defence (a copied session with a higher version needs
//! the ACL; `edge/src/follow.rs`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::hostile::HostilePeer;
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train;
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::keys;
use skillmem_shared::msg::{EdgeStatus, NodeId};
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig};

mod common;

const WAIT: Duration = Duration::from_secs(60);

fn tasks(from: usize, n: usize) -> Vec<Task> {
    (from..from + n)
        .map(|i| Task(vec![ShapeFamily::shape_of_index(1 + 17 * i), 0.5]))
        .collect()
}

#[test]
fn a_hostile_peer_changes_nothing_the_edge_does() {
    let port = 17_650;
    let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[])).expect("zenoh"));
    let service = LearnerService::start(
        node,
        arm2_spec(3),
        NodeId::new("learner").expect("valid"),
        WAIT,
    )
    .expect("service");
    let program = EdgeProgram {
        path: PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner")),
        subcommand: vec!["edge-worker".into()],
    };
    let edges = EdgeProcesses::spawn(&program, "edge-", 1, port + 1, port, "max").expect("spawn");
    let edge = edges.ids()[0].clone();
    assert_eq!(service.link().wait_for_edges(1, WAIT).len(), 1);
    service.greet_new_edges(Duration::ZERO);
    train(
        &service,
        tasks(0, 2),
        std::slice::from_ref(&edge),
        &|_, _| {},
        None,
    )
    .expect("session");
    let wait = |ready: &dyn Fn(&EdgeStatus) -> bool| {
        common::wait_status(service.link().node(), "arm2", &edge, ready)
            .expect("the edge reports in time")
    };
    wait(&|s| s.model_version == 2);

    // The hostile peer: its own session, connected to the edge and the learner.
    let evil = Node::open(&ZenohConfig::loopback(port + 9, &[port, port + 1])).expect("zenoh");
    let skill = NodeId::new("arm2").expect("valid");
    let peer = HostilePeer::connect(evil, &skill, &edge, arm2_spec(3).dmp).expect("peer");
    assert_eq!(peer.real_model().version, 2);
    peer.volley().expect("volley");

    // Every refusal is counted under its reason.
    let expected = HostilePeer::expected_edge_rejections();
    let s = wait(&|s| {
        expected
            .iter()
            .all(|(k, n)| s.rejected.get(*k).copied().unwrap_or(0) >= *n)
    });
    eprintln!("rejected: {:?}", s.rejected);
    assert_eq!(s.model_version, 2, "{s:?}");
    assert_eq!(
        s.rollouts,
        service.link().rollouts_per_edge()[&edge],
        "nothing hostile ran"
    );

    // The real learner goes on under a flood: volleys back to back, and
    // every command answered by forged reports before the edge can.
    let before = service.link().rollouts_per_edge()[&edge];
    let mimic = peer.mimic().expect("mimic");
    let stop = AtomicBool::new(false);
    let (result, volleys) = std::thread::scope(|sc| {
        let flood = sc.spawn(|| {
            let mut n = 0u64;
            while !stop.load(Ordering::Relaxed) {
                peer.volley().expect("volley");
                n += 1;
            }
            n
        });
        let result = train(
            &service,
            tasks(2, 2),
            std::slice::from_ref(&edge),
            &|_, _| {},
            None,
        );
        stop.store(true, Ordering::Relaxed);
        (result.expect("session"), flood.join().expect("flood"))
    });
    let s = wait(&|s| s.model_version == 4);
    assert_eq!(s.faults, 0);
    let rollouts = service.link().rollouts_per_edge()[&edge] - before;
    // Every report that is not the edge's own is refused, once: per volley
    // 1 invented report and the edge's 4 refusals of its hostile commands
    // (5 of them in the first volley), and 4 forgeries for every command
    // the mimic answered — the learner's and the volleys'. Those of the
    // last rollout may still be on their way.
    let routed_elsewhere = 5 + 5 * volleys + 4 * mimic.answered();
    let mimicked = || {
        let r = service.link().rejected();
        ["impostor", "not_finite", "shape", "unsolicited"]
            .iter()
            .map(|k| r.get(*k).copied().unwrap_or(0))
            .sum::<u64>()
    };
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while mimicked() < routed_elsewhere && std::time::Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let refused = service.link().rejected();
    drop(mimic);
    eprintln!("{volleys} volleys over {rollouts} rollouts; the learner refused {refused:?}");
    assert!(volleys >= 1);
    let count = |k: &str| refused.get(k).copied().unwrap_or(0);
    for k in [
        "impostor",
        "not_finite",
        "shape",
        "undecodable",
        "unsolicited",
    ] {
        assert!(count(k) >= 1, "{k}: {refused:?}");
    }
    assert_eq!(
        count("impostor") + count("not_finite") + count("shape") + count("unsolicited"),
        routed_elsewhere,
        "every forged report was refused, once: {refused:?}"
    );
    // ... and learnt exactly what an undisturbed in-process run learns.
    let spec = arm2_spec(3);
    let mut reference = Skill::new(spec.clone()).expect("skill");
    let mut runner = LocalRunner::new(Arm2Robot::default(), spec.dmp.clone());
    for t in tasks(0, 4) {
        reference.train(&mut runner, &t).expect("train");
    }
    let want = reference.memory().snapshot();
    let got = result.snapshots.last().expect("a model");
    assert_eq!(got.version, 4);
    let bits = |b: &[f64]| b.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&got.beta),
        bits(&want.beta),
        "the memory the flood left"
    );
    // An edge that is only a liveliness token costs the session nothing but
    // its wait for a subscriber: its task goes to the real edge.
    let _ghost = peer.announce_ghost_edge().expect("token");
    let live = service.link().wait_for_edges(2, WAIT);
    assert_eq!(live.len(), 2, "{live:?}");
    let result = train(&service, tasks(4, 2), &live, &|_, _| {}, None).expect("session");
    assert_eq!(result.reports.len(), 2);
    assert!(
        result.reports.iter().all(|(e, _)| *e == edge),
        "only the real edge learns"
    );
    wait(&|s| s.model_version == 6);

    // Status replies carry each node's own key: one reply per node.
    let all = service
        .link()
        .node()
        .query_raw(
            &format!("{}/arm2/status/*", keys::ROOT),
            Duration::from_secs(2),
        )
        .expect("query");
    assert_eq!(all.len(), 2, "the learner's and the edge's");
    drop(peer);
}

/// A skill that probes its delay (Affetto) with a ghost edge first in the
/// session's list: the probe moves on to the real edge, which also learns
/// the task the ghost gave back — the same delay and memory as a session
/// without the ghost.
#[test]
fn a_ghost_edge_first_in_the_list_costs_the_probe_and_the_session_nothing_but_a_wait() {
    let port = 17_670;
    let program = EdgeProgram {
        path: PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner")),
        subcommand: vec!["edge-worker".into()],
    }
    .with_plant(PlantKind::Affetto);
    let session = |ghost: bool, port: u16| {
        let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[])).expect("zenoh"));
        let service = LearnerService::start(
            node,
            affetto_spec(3),
            NodeId::new("learner").expect("valid"),
            WAIT,
        )
        .expect("service");
        let _edges =
            EdgeProcesses::spawn(&program, "zz-real-", 1, port + 1, port, "max").expect("spawn");
        let ghost_node = Node::open(&ZenohConfig::loopback(port + 9, &[port])).expect("zenoh");
        let affetto = NodeId::new("affetto").expect("valid");
        let _token = ghost.then(|| {
            ghost_node
                .token(&keys::alive_edge(
                    &affetto,
                    &NodeId::new("aaa-ghost").expect("valid"),
                ))
                .expect("token")
        });
        let live = service.link().wait_for_edges(1 + usize::from(ghost), WAIT);
        assert_eq!(live.len(), 1 + usize::from(ghost), "{live:?}");
        let task = Task(vec![0.4, 8.0]);
        let result = train(&service, vec![task], &live, &|_, _| {}, None).expect("session");
        let delay = lock_skill(&service).delay().map(|d| d.seconds);
        let model = result.snapshots.last().expect("a model").clone();
        (result.reports[0].0.clone(), delay, model)
    };
    let (edge, delay, model) = session(true, port);
    assert_eq!(edge.as_str(), "zz-real-1");
    let (_, undisturbed_delay, undisturbed) = session(false, port + 20);
    assert!(delay.is_some(), "the probe measured a delay");
    assert_eq!(delay, undisturbed_delay);
    let bits = |b: &[f64]| b.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&model.beta), bits(&undisturbed.beta));
}

fn lock_skill(service: &LearnerService) -> std::sync::MutexGuard<'_, Skill> {
    service
        .skill()
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}
