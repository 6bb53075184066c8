//! `skillmem-edge affetto-sim`: the simulated Affetto arm served over
//! Affetto's own UDP protocol, in wall-clock time — a stand-in robot for the
//! lab and for CI.
//!
//! ```text
//! every 1 ms (absolute deadlines, sleeping): take every waiting datagram
//!     (a command packet → the 12 valve codes; anything else counted and
//!     skipped), run the physics up to the wall clock (1 ms steps)
//! watchdog: no command packet for --watchdog-ms → every valve vented
//!     (code 0) until the next command packet
//! every 10 ms: send the sensor packet (q, p_a, p_b per joint, raw: the
//!     controller filters, as affctrllib does) to the controller
//! every --redraw-s seconds: draw a new transport delay (the robot does not
//!     know where a rollout starts, so the delay varies on a clock instead)
//! ```
//!
//! The arm starts at its rest pose with vented chambers and falls until a
//! controller commands it, as the robot would. The watchdog is the robot
//! side's own guard, which a real valve board needs too: the controller's
//! safe state (vent on a sensor time-out) travels the same link that failed,
//! and without it a robot holds its last valve codes through an outage. It stops on SIGINT/SIGTERM
//! and prints its counters as one JSON line.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use skillmem_robots::plant::affetto::wire::{self, CONTROLLER_PORT, MAX_SENSOR_BYTES, ROBOT_PORT};
use skillmem_robots::plant::affetto::{AffettoModel, AffettoParams, AffettoSim};

use crate::rt::pacing::Pacer;

/// Arguments of `affetto-sim`.
#[derive(Args, Clone, Debug)]
pub struct SimArgs {
    /// UDP port the simulated robot listens on for command packets.
    #[arg(long, default_value_t = ROBOT_PORT)]
    pub robot_port: u16,
    /// Address the robot listens on.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::LOCALHOST))]
    pub bind: IpAddr,
    /// Where sensor packets go: the controller's (the edge's) address.
    #[arg(long, default_value_t = SocketAddr::from(([127, 0, 0, 1], CONTROLLER_PORT)))]
    pub controller: SocketAddr,
    /// Seed of the sensor noise and the transport delays.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// smooth model: a new transport delay every this many seconds (the
    /// flow model's delay varies per packet on its own).
    #[arg(long, default_value_t = 10.0)]
    pub redraw_s: f64,
    /// The pneumatics model: flow (as hard as the robot) or smooth.
    #[arg(long, default_value_t = AffettoModel::default())]
    pub model: AffettoModel,
    /// Command silence after which the robot vents every valve by itself,
    /// ms (the controller commands at 30 Hz, every 33 ms); 0: never.
    #[arg(long, default_value_t = 200)]
    pub watchdog_ms: u64,
}

/// What the simulated robot saw and did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SimCounters {
    /// Command packets applied.
    pub commands: u64,
    /// Datagrams that were not command packets.
    pub malformed: u64,
    /// Sensor packets sent.
    pub sensor_packets: u64,
    /// Times the watchdog vented the valves (a command silence of
    /// `--watchdog-ms`).
    pub watchdog_vents: u64,
    /// Seconds simulated.
    pub seconds: f64,
}

/// Serves the simulated arm until `shutdown` is set.
pub fn serve(args: &SimArgs, shutdown: &AtomicBool) -> anyhow::Result<SimCounters> {
    let addr = SocketAddr::new(args.bind, args.robot_port);
    let socket = UdpSocket::bind(addr).with_context(|| format!("cannot bind {addr}"))?;
    socket
        .set_nonblocking(true)
        .context("cannot make the socket non-blocking")?;
    let mut sim = AffettoSim::new(AffettoParams {
        seed: args.seed,
        ..AffettoParams::of_model(args.model)
    })?;
    let h = sim.params().physics_step_s;
    let sensor_every = (1.0 / (sim.params().sensor.sample_rate_hz * h))
        .round()
        .max(1.0) as u64;
    let redraw_every = (args.redraw_s / h).round().max(1.0) as u64;
    let mut counters = SimCounters::default();
    let mut pacer = Pacer::with_spin(Duration::from_secs_f64(h), Duration::ZERO);
    let start = Instant::now();
    let mut steps: u64 = 0;
    let (mut buf, mut out) = ([0u8; 1024], [0u8; MAX_SENSOR_BYTES]);
    let watchdog = (args.watchdog_ms > 0).then(|| Duration::from_millis(args.watchdog_ms));
    // The last command packet, and whether the watchdog has vented since.
    let (mut last_command, mut vented) = (Instant::now(), true);
    while !shutdown.load(Ordering::Relaxed) {
        let _ = pacer.wait();
        while let Ok((n, _)) = socket.recv_from(&mut buf) {
            match wire::parse_command(&buf[..n]) {
                Ok(codes) => {
                    sim.set_codes(&codes);
                    counters.commands += 1;
                    (last_command, vented) = (Instant::now(), false);
                }
                Err(_) => counters.malformed += 1,
            }
        }
        if !vented && watchdog.is_some_and(|w| last_command.elapsed() >= w) {
            sim.set_codes(&[0; wire::COMMAND_VALUES]);
            counters.watchdog_vents += 1;
            vented = true;
            eprintln!(
                "affetto-sim: no command for {} ms: every valve vented",
                args.watchdog_ms
            );
        }
        let due = (start.elapsed().as_secs_f64() / h) as u64;
        while steps < due {
            sim.physics_step();
            steps += 1;
            if steps.is_multiple_of(redraw_every) {
                sim.new_rollout();
            }
            if steps.is_multiple_of(sensor_every) {
                let n = wire::format_sensor(&sim.packet(), &mut out);
                // A controller that is not there yet is no error of the robot's.
                if socket.send_to(&out[..n], args.controller).is_ok() {
                    counters.sensor_packets += 1;
                }
            }
        }
        let _ = pacer.advance(Instant::now());
    }
    counters.seconds = steps as f64 * h;
    Ok(counters)
}

/// Runs `affetto-sim` until SIGINT or SIGTERM; prints the counters as JSON.
pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, shutdown.clone())
            .context("cannot install a signal handler")?;
    }
    eprintln!(
        "affetto-sim: robot on udp {}:{}, sensor packets to {} at 100 Hz; Ctrl-C stops",
        args.bind, args.robot_port, args.controller
    );
    let counters = serve(args, &shutdown)?;
    println!("{}", serde_json::to_string(&counters)?);
    Ok(())
}
