//! The hardware path: a learner (this test), an edge with
//! `[plant] kind = "affetto-udp"` in realtime pacing, and `affetto-sim` serving
//! the simulated arm over Affetto's UDP protocol — three processes on
//! loopback, each with its own ports.
//!
//! * tracking on the UDP path agrees with the in-process simulation (same
//!   task, same plant seed) within 10 % MSE;
//! * datagrams from another address than the robot's, garbage or
//!   well-formed, are refused and counted;
//! * an edge that starts before its robot waits with vented valves, no fault;
//! * a silent robot sends the edge to its safe state within its time-out,
//!   and the rollout fails saying so.

use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::runner::RolloutRunner;
use skillmem_lab::service::edges::{EdgeLink, RemoteRunner};
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_shared::dmp::Theta;
use skillmem_shared::msg::NodeId;
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig};

const EXE: &str = env!("CARGO_BIN_EXE_skillmem-learner");

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn affetto_sim(robot_port: u16, controller_port: u16) -> Killed {
    Killed(
        Command::new(EXE)
            .args(["affetto-sim", "--robot-port", &robot_port.to_string()])
            .args(["--controller", &format!("127.0.0.1:{controller_port}")])
            .args(["--model", "smooth"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("affetto-sim starts"),
    )
}

mod common;

#[test]
fn the_udp_path_tracks_like_the_simulation_and_goes_safe_when_the_robot_falls_silent() {
    let (zenoh_port, robot_port, sensor_port) = (17_560, 17_570, 17_571);
    let node = Arc::new(Node::open(&ZenohConfig::loopback(zenoh_port, &[])).expect("zenoh opens"));
    let skill = NodeId::new("affetto").expect("valid");
    let link = EdgeLink::new(node.clone(), skill, Duration::from_secs(60)).expect("link");
    let mut program = EdgeProgram {
        path: PathBuf::from(EXE),
        subcommand: vec!["edge-worker".into()],
    }
    .with_plant(PlantKind::AffettoUdp);
    program.subcommand.extend([
        "--robot".into(),
        format!("127.0.0.1:{robot_port}"),
        "--robot-listen".into(),
        format!("127.0.0.1:{sensor_port}"),
        "--sensor-timeout-ms".into(),
        "200".into(),
        // The smooth model's PIDF gains against a smooth `affetto-sim`: two
        // identical rollouts on it differ by < 0.3 % (on flow by up to 47 %,
        // too much for a 10 % comparison of three rollouts).
        "--affetto-model".into(),
        "smooth".into(),
    ]);
    let edges = EdgeProcesses::spawn(&program, "udp-", 1, zenoh_port + 1, zenoh_port, "realtime")
        .expect("edge starts");
    let live = link.wait_for_edges(1, Duration::from_secs(60));
    assert_eq!(live.len(), 1, "edge alive: {live:?}");
    let edge = edges.ids()[0].clone();
    // The edge came up before the robot: it vents and waits, no fault.
    std::thread::sleep(Duration::from_millis(400));
    let s = common::wait_status(&node, "affetto", &edge, |_| true).expect("status");
    assert_eq!(
        (s.faults, s.state),
        (0, skillmem_shared::msg::EdgeState::Idle),
        "{s:?}"
    );
    let sim = affetto_sim(robot_port, sensor_port);

    // Tracking, PIDF alone, the same task both ways; the first rollout of
    // each brings the arm from where it was (fallen over UDP, at rest in
    // process) and is not compared.
    let spec = affetto_spec(0);
    let zero = Theta::zeros(6, spec.dmp.params_per_dof());
    let task = Task(vec![0.5, 2.0]);
    let mut remote = RemoteRunner {
        link: link.clone(),
        edge: edge.clone(),
        dmp: spec.dmp.clone(),
    };
    let mut local = LocalRunner::new(
        AffettoRobot::of_model(skillmem_robots::plant::affetto::AffettoModel::Smooth),
        spec.dmp.clone(),
    );
    let mean_mse = |runner: &mut dyn RolloutRunner| -> f64 {
        runner.rollout(&task, &zero).expect("warm-up rollout");
        let m: Vec<f64> = (0..3)
            .map(|_| runner.rollout(&task, &zero).expect("rollout").mse())
            .collect();
        eprintln!("MSE {m:.3?}");
        m.iter().sum::<f64>() / m.len() as f64
    };
    let udp = mean_mse(&mut remote);
    let sim_mse = mean_mse(&mut local);
    eprintln!("PIDF-only MSE, shape 0.5, T = 2 s: UDP {udp:.3} %², in process {sim_mse:.3} %²");
    assert!(
        (udp / sim_mse - 1.0).abs() <= 0.10,
        "UDP {udp} vs in process {sim_mse} %²"
    );

    // Datagrams on the edge's sensor port from another host: refused
    // unread, counted, whatever they hold.
    let garbage = UdpSocket::bind("127.0.0.1:0").expect("socket");
    let well_formed = "50 0 0 50 0 0 50 0 0 50 0 0 50 0 0 50 0 0";
    for g in [&b"hello"[..], b"1 2 3", &[0xff; 40], well_formed.as_bytes()] {
        garbage
            .send_to(g, ("127.0.0.1", sensor_port))
            .expect("send");
    }
    let s = common::wait_status(&node, "affetto", &edge, |s| s.packets_wrong_source >= 4)
        .expect("foreign datagrams counted");
    assert_eq!(
        (s.packets_wrong_source, s.malformed_packets),
        (4, 0),
        "{s:?}"
    );
    assert!(s.sensor_packets > 100, "{s:?}");
    assert_eq!(s.faults, 0);

    // The robot falls silent mid-rollout: the rollout fails within the
    // time-out (plus a tick) and the edge reports its safe state.
    drop(sim);
    let started = Instant::now();
    let err = remote
        .rollout(&task, &zero)
        .expect_err("a silent robot cannot finish a rollout");
    let took = started.elapsed();
    let text = format!("{:?}", err.0);
    assert!(text.contains("no sensor data"), "{text}");
    // Within the time-out, plus the report's way back.
    assert!(
        took < Duration::from_millis(200 + 100),
        "failed after {took:?}"
    );
    let s = common::wait_status(&node, "affetto", &edge, |s| {
        s.state == skillmem_shared::msg::EdgeState::Safe
    })
    .expect("safe state");
    assert_eq!(s.faults, 1);
    assert!(
        s.last_fault
            .as_deref()
            .is_some_and(|f| f.contains("no sensor data")),
        "{s:?}"
    );
}
