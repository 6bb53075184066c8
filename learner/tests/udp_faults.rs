//! The robot link behind a bad network: `affetto-sim` and an `affetto-udp`
//! edge with an impairment proxy between them (in this test: loss,
//! duplicates, reordering and blackouts, in both directions), and a learner
//! training over it.
//!
//! * two 300 ms blackouts mid-session, on top of 5 % loss and 5 %
//!   duplicates: the rollouts in flight fault, are retried once the edge's
//!   plant is ready, and the session learns every task;
//! * well-formed sensor packets from another address are refused and
//!   counted, as are the gaps and the repeated packets;
//! * during a 2 s blackout `affetto-sim` vents by its own watchdog.

use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session;
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_robots::kind::PlantKind;
use skillmem_shared::msg::{EdgeStatus, NodeId};
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig};

const EXE: &str = env!("CARGO_BIN_EXE_skillmem-learner");

/// What the proxy does to each datagram.
#[derive(Clone, Copy)]
struct Impairment {
    loss: f64,
    duplicate: f64,
    /// Held back and sent after the next datagram.
    reorder: f64,
}

/// One direction of the proxy: datagrams to `inbound` go on to `to`, from
/// `inbound`'s own address; nothing passes while `blackout` is set.
struct Pipe {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Pipe {
    fn start(
        inbound: UdpSocket,
        to: SocketAddr,
        imp: Impairment,
        blackout: Arc<AtomicBool>,
        seed: u64,
    ) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        inbound
            .set_read_timeout(Some(Duration::from_millis(20)))
            .expect("timeout");
        let thread = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let mut buf = [0u8; 2048];
                let mut held: Option<Vec<u8>> = None;
                while !stop.load(Ordering::Relaxed) {
                    let Ok((n, _)) = inbound.recv_from(&mut buf) else {
                        continue;
                    };
                    if blackout.load(Ordering::Relaxed) || rng.random_bool(imp.loss) {
                        continue;
                    }
                    let packet = buf[..n].to_vec();
                    if held.is_none() && rng.random_bool(imp.reorder) {
                        held = Some(packet);
                        continue;
                    }
                    let copies = if rng.random_bool(imp.duplicate) { 2 } else { 1 };
                    for _ in 0..copies {
                        let _ = inbound.send_to(&packet, to);
                    }
                    if let Some(h) = held.take() {
                        let _ = inbound.send_to(&h, to);
                    }
                }
            })
        };
        Self {
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for Pipe {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Asks for the edge's status until `ready` holds of it (at most 20 s):
/// the link counters change without a status push.
fn poll_status(
    service: &LearnerService,
    edge: &NodeId,
    ready: impl Fn(&EdgeStatus) -> bool,
) -> Option<EdgeStatus> {
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        if let Some(s) = service
            .link()
            .edge_status(edge, Duration::from_secs(1))
            .filter(|s| ready(s))
        {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    None
}

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_session_survives_loss_duplicates_and_blackouts_and_the_robot_vents_by_itself() {
    let (zenoh_port, robot_port, sensor_port) = (17_800, 17_810, 17_811);
    let (proxy_sensor, proxy_command) = (17_812, 17_813);
    let local = |p: u16| SocketAddr::from(([127, 0, 0, 1], p));
    // The proxy: sim → proxy_sensor → edge; edge → proxy_command → sim.
    let blackout = Arc::new(AtomicBool::new(false));
    let imp = Impairment {
        loss: 0.05,
        duplicate: 0.05,
        reorder: 0.02,
    };
    let sensors = Pipe::start(
        UdpSocket::bind(local(proxy_sensor)).expect("proxy socket"),
        local(sensor_port),
        imp,
        blackout.clone(),
        1,
    );
    let commands = Pipe::start(
        UdpSocket::bind(local(proxy_command)).expect("proxy socket"),
        local(robot_port),
        imp,
        blackout.clone(),
        2,
    );

    let node = Arc::new(Node::open(&ZenohConfig::loopback(zenoh_port, &[])).expect("zenoh opens"));
    let mut program = EdgeProgram {
        path: PathBuf::from(EXE),
        subcommand: vec!["edge-worker".into()],
    }
    .with_plant(PlantKind::AffettoUdp);
    program.subcommand.extend([
        "--robot".into(),
        local(proxy_command).to_string(),
        "--robot-listen".into(),
        local(sensor_port).to_string(),
        "--sensor-from".into(),
        local(proxy_sensor).to_string(),
        "--affetto-model".into(),
        "smooth".into(),
    ]);
    let edges = EdgeProcesses::spawn(&program, "net-", 1, zenoh_port + 1, zenoh_port, "realtime")
        .expect("edge starts");
    let edge = edges.ids()[0].clone();
    let sim = Killed(
        Command::new(EXE)
            .args(["affetto-sim", "--robot-port", &robot_port.to_string()])
            .args(["--controller", &local(proxy_sensor).to_string()])
            .args(["--model", "smooth", "--watchdog-ms", "200"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("affetto-sim starts"),
    );

    // A learner with short tasks and a short ILC, so that the session is
    // a few rollouts of 1.6 s in realtime.
    let mut spec = affetto_spec(3);
    spec.ilc.stop.max_rollouts = 3;
    spec.probe_task = None;
    spec.ilc.fixed_delay_s = Some(0.333);
    let service = LearnerService::start_with(
        node.clone(),
        Skill::new(spec).expect("skill"),
        NodeId::new("learner-net").expect("id"),
        Duration::from_secs(30),
    )
    .expect("learner");
    let live = service.link().wait_for_edges(1, Duration::from_secs(60));
    assert_eq!(live.len(), 1, "edge alive: {live:?}");
    // The robot is talking through the proxy.
    poll_status(&service, &edge, |s| s.sensor_packets > 50).expect("packets");

    // Well-formed sensor packets from a host that is not the robot.
    let intruder = UdpSocket::bind("127.0.0.1:0").expect("socket");
    let packet = "50 0 0 50 0 0 50 0 0 50 0 0 50 0 0 50 0 0";
    for _ in 0..5 {
        intruder
            .send_to(packet.as_bytes(), local(sensor_port))
            .expect("send");
    }
    let s = poll_status(&service, &edge, |s| s.packets_wrong_source >= 5)
        .expect("foreign packets counted");
    assert_eq!(s.packets_wrong_source, 5, "{s:?}");

    // Two 300 ms blackouts while the session runs.
    let done = Arc::new(AtomicBool::new(false));
    let outages = {
        let (blackout, done) = (blackout.clone(), done.clone());
        std::thread::spawn(move || {
            for at in [Duration::from_secs(3), Duration::from_secs(5)] {
                std::thread::sleep(at);
                if done.load(Ordering::Relaxed) {
                    return;
                }
                blackout.store(true, Ordering::Relaxed);
                std::thread::sleep(Duration::from_millis(300));
                blackout.store(false, Ordering::Relaxed);
            }
        })
    };
    let started = Instant::now();
    let tasks = vec![Task(vec![0.5, 1.6]), Task(vec![0.2, 1.6])];
    let result = session::train(&service, tasks, &live, &|_, _| {}, None)
        .expect("the session survives the blackouts");
    done.store(true, Ordering::Relaxed);
    outages.join().expect("outages");
    eprintln!(
        "session: {:?}, {} retries, {} re-queues, {} set aside",
        started.elapsed(),
        result.retries,
        result.requeues,
        result.set_aside.len()
    );
    assert_eq!(result.reports.len(), 2, "both tasks learnt");
    assert!(result.set_aside.is_empty(), "{:?}", result.set_aside);
    assert!(result.retries >= 1, "a blackout mid-rollout is retried");
    let s = poll_status(&service, &edge, |_| true).expect("status");
    eprintln!(
        "edge: {} faults, {} gaps, {} repeated, {} foreign",
        s.faults, s.sensor_gaps, s.repeated_packets, s.packets_wrong_source
    );
    assert!(s.faults >= 1, "{s:?}");
    assert!(s.sensor_gaps >= 1 && s.repeated_packets >= 1, "{s:?}");

    // A 2 s blackout: the edge's vent command cannot get through; the
    // robot's watchdog vents.
    blackout.store(true, Ordering::Relaxed);
    std::thread::sleep(Duration::from_secs(2));
    blackout.store(false, Ordering::Relaxed);
    drop((sensors, commands));
    let mut sim = sim;
    let pid = sim.0.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    let out = std::mem::replace(&mut sim.0, Command::new("true").spawn().expect("true"))
        .wait_with_output()
        .expect("affetto-sim ends");
    let text = String::from_utf8_lossy(&out.stdout);
    let counters: serde_json::Value = serde_json::from_str(text.trim()).expect("counters JSON");
    assert!(
        counters["watchdog_vents"].as_u64().is_some_and(|n| n >= 1),
        "{text}"
    );
}
