//! Fault test: the router of the router topology restarts. A learner and an
//! edge, both clients of it, lose each other while it is down and find each
//! other again when it is back (zenoh clients reconnect and redeclare), and
//! training goes on: the edge takes the learner's next model version.

use std::sync::Arc;
use std::time::{Duration, Instant};

use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::msg::NodeId;
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig, ZenohMode};

mod common;

const PORT: u16 = 17_690;

fn router() -> Node {
    Node::open(&ZenohConfig {
        config_file: None,
        mode: ZenohMode::Router,
        listen: vec![format!("tcp/127.0.0.1:{PORT}")],
        connect: Vec::new(),
        multicast_scouting: false,
    })
    .expect("the router starts")
}

fn client() -> ZenohConfig {
    ZenohConfig {
        config_file: None,
        mode: ZenohMode::Client,
        listen: Vec::new(),
        connect: vec![format!("tcp/127.0.0.1:{PORT}")],
        multicast_scouting: false,
    }
}

#[test]
fn everyone_reconnects_after_a_router_restart() {
    let first = router();
    let service = LearnerService::start(
        Arc::new(Node::open(&client()).expect("the learner connects")),
        arm2_spec(3),
        NodeId::new("learner-1").expect("valid"),
        Duration::from_secs(60),
    )
    .expect("service");
    let dir = std::env::temp_dir().join(format!("skillmem-rr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let _edge = common::EdgeChild::start(
        &dir,
        "edge-1",
        &format!("mode = \"client\"\nconnect = [\"tcp/127.0.0.1:{PORT}\"]"),
    );
    let edge = NodeId::new("edge-1").expect("valid");
    let link = service.link();
    assert_eq!(
        link.wait_for_edges(1, Duration::from_secs(30)),
        vec![edge.clone()]
    );
    service.greet_new_edges(Duration::ZERO);
    let task = |i: usize| Task(vec![ShapeFamily::shape_of_index(1 + 29 * i), 0.5]);
    train(
        &service,
        vec![task(0)],
        std::slice::from_ref(&edge),
        &|_, _| {},
        None,
    )
    .expect("before the restart");

    // The router goes away: the learner sees the edge's token go.
    drop(first);
    let gone = Instant::now();
    while link.live().contains(&edge) {
        assert!(
            gone.elapsed() < Duration::from_secs(20),
            "the edge never went away"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // It comes back on the same address: everyone reconnects on their own.
    let _second = router();
    let back = link.wait_for_edges(1, Duration::from_secs(30));
    assert_eq!(
        back,
        vec![edge.clone()],
        "the edge is back through the new router"
    );
    service.greet_new_edges(Duration::ZERO);
    train(
        &service,
        vec![task(1)],
        std::slice::from_ref(&edge),
        &|_, _| {},
        None,
    )
    .expect("after the restart");
    let s = common::wait_status(link.node(), "arm2", &edge, |s| s.model_version == 2)
        .expect("the edge follows the learner's next version");
    assert_eq!(s.model_version, 2);
    let _ = std::fs::remove_dir_all(&dir);
}
