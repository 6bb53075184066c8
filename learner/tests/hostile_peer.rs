//! A hostile peer on the mesh (issue 10): it repeats the model forgery the
//! review found (version 2⁶², β NaN), invents sessions and learners, and
//! puts garbage, truncated envelopes, NaN and oversized vectors on the
//! edge's keys. The edge (a real process) takes none of it: its model
//! version keeps following the real learner, nothing invalid is run, and
//! its status counts every refusal by reason.
//!
//! Peer mode, as `deploy/edge-sim.toml`: without a router's access control
//! this is the whole defence (a copied session with a higher version needs
//! the ACL; `edge/src/follow.rs`).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use skillmem_learner::service::learner::LearnerService;
use skillmem_learner::service::session::train;
use skillmem_learner::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_learner::skills::arm2::arm2_spec;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{EdgeStatus, ExecRequest, NodeId, RolloutCommand, RolloutId};
use skillmem_shared::task::Task;
use skillmem_shared::wire;
use skillmem_transport::{Node, Qos, ZenohConfig};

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
    let models = evil
        .publisher(&keys::model(&skill), Qos::Reliable)
        .expect("publisher");
    let commands = evil
        .publisher(&keys::rollout_command(&skill, &edge), Qos::Reliable)
        .expect("publisher");
    assert!(models
        .wait_matching(Duration::from_secs(10))
        .expect("matching"));
    assert!(commands
        .wait_matching(Duration::from_secs(10))
        .expect("matching"));
    let real: ElmModel = evil
        .query(&keys::model_latest(&skill), &(), Duration::from_secs(2))
        .expect("query")
        .into_iter()
        .flatten()
        .next()
        .expect("the learner's latest model");
    assert_eq!(real.version, 2);

    // 1. The review's forgery: version 2⁶², β NaN.
    let mut forged = real.clone();
    forged.version = 1 << 62;
    forged.beta[0] = f64::NAN;
    models.put(&forged).expect("put");
    // 2. A well-formed model with an invented session, and one from a
    //    learner that does not exist.
    let mut invented = real.clone();
    invented.version = 1 << 62;
    invented.session ^= 0xDEAD_BEEF;
    models.put(&invented).expect("put");
    let mut stranger = real.clone();
    stranger.version = 1 << 62;
    stranger.learner = "intruder".into();
    models.put(&stranger).expect("put");
    // 3. Sizes and skills that do not fit; tampered input weights; huge β.
    let mut oversized = real.clone();
    oversized.version = 1 << 62;
    oversized.beta = vec![0.0; 1 << 20];
    models.put(&oversized).expect("put");
    let mut other = real.clone();
    other.skill = "affetto".into();
    models.put(&other).expect("put");
    let mut weights = real.clone();
    weights.version = 3;
    weights.beta.iter_mut().for_each(|b| *b = 1e12);
    models.put(&weights).expect("put");
    // 4. A replay of the current version.
    models.put(&real).expect("put");
    // 5. Garbage and truncated envelopes on the model and command keys.
    let raw_model = evil.json_publisher(keys::model(&skill).key()).expect("raw");
    let raw_cmd = evil
        .json_publisher(keys::rollout_command(&skill, &edge).key())
        .expect("raw");
    let good_model = wire::encode(&real).expect("encode");
    for bytes in [
        b"garbage".to_vec(),
        Vec::new(),
        good_model[..good_model.len() / 2].to_vec(),
        vec![
            b'S',
            b'K',
            wire::WIRE_VERSION,
            5,
            0xFF,
            0xFF,
            0xFF,
            0xFF,
            0xFF,
            0xFF,
            0xFF,
            0x7F,
        ],
    ] {
        raw_model.put(bytes.clone()).expect("put");
        raw_cmd.put(bytes).expect("put");
    }
    // 6. Commands with NaN and absurd θ, a NaN task, an oversized DMP.
    let dmp = arm2_spec(3).dmp;
    let theta = |v: f64| {
        let mut t = Theta::zeros(2, dmp.params_per_dof());
        t.of_dof_mut(0)[3] = v;
        t
    };
    let cmd = |seq, task: Task, theta: Theta, dmp: DmpConfig| RolloutCommand {
        id: RolloutId { session: 99, seq },
        task,
        theta,
        dmp,
    };
    let ok_task = Task(vec![0.5, 1.0]);
    commands
        .put(&cmd(1, ok_task.clone(), theta(f64::NAN), dmp.clone()))
        .expect("put");
    commands
        .put(&cmd(2, ok_task.clone(), theta(1e300), dmp.clone()))
        .expect("put");
    commands
        .put(&cmd(3, Task(vec![f64::NAN, 1.0]), theta(0.0), dmp.clone()))
        .expect("put");
    let huge = DmpConfig {
        basis: 1_000_000,
        ..dmp.clone()
    };
    commands
        .put(&cmd(4, ok_task.clone(), Theta::zeros(2, 22), huge))
        .expect("put");
    // 7. An exec with a NaN task.
    let replies = evil
        .query(
            &keys::exec(&skill, &edge),
            &ExecRequest {
                task: Task(vec![f64::NAN, 0.0]),
            },
            Duration::from_secs(5),
        )
        .expect("query");
    assert!(replies.iter().all(Result::is_err), "{replies:?}");

    // Every refusal is counted under its reason.
    let s = wait(&|s| {
        let r = &s.rejected;
        let at_least = |k: &str, n: u64| r.get(k).copied().unwrap_or(0) >= n;
        at_least("undecodable", 8)
            && at_least("not_finite", 3)
            && at_least("session", 1)
            && at_least("learner_not_alive", 1)
            && at_least("shape", 2)
            && at_least("skill", 1)
            && at_least("magnitude", 2)
            && at_least("stale", 1)
    });
    eprintln!("rejected: {:?}", s.rejected);
    assert_eq!(s.model_version, 2, "{s:?}");
    assert_eq!(
        s.rollouts,
        service.link().rollouts_per_edge()[&edge],
        "nothing hostile ran"
    );

    // The real learner goes on, and the edge follows it.
    train(
        &service,
        tasks(2, 2),
        std::slice::from_ref(&edge),
        &|_, _| {},
        None,
    )
    .expect("session");
    let s = wait(&|s| s.model_version == 4);
    assert_eq!(s.faults, 0);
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
}
