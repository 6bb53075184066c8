//! `skillmem-edge`: the robot-side process.
//!
//! * `skillmem-edge run` — the edge process: the control loop of a plant and
//!   the zenoh node that takes rollout commands from a learner
//!   ([`skillmem_edge::node`]);
//! * `skillmem-edge simulate` — open-loop replay of actuator torques through
//!   the arm2 model ([`skillmem_edge::simulate`]).
//!
//! Input errors exit with code 2 and a message naming the file and line or
//! field; other failures exit with code 1.

use std::fs::File;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use skillmem_edge::cli::{run_edge, RunArgs};
use skillmem_edge::config::ConfigError;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::plant::arm2::Arm2Params;
use skillmem_robots::simulate::{check_load, read_torques, replay, write_states, SimulateError};

#[derive(Parser)]
#[command(
    name = "skillmem-edge",
    version,
    about = "skillmem's robot-side process: plants, feedback control, rollouts"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the edge: the fixed-rate control loop and the zenoh node.
    ///
    /// With --config, the TOML file (see deploy/edge.toml); the flags override
    /// it. Without, the flags and the embedded defaults: peer mode on
    /// loopback, multicast scouting off, max pacing.
    Run(RunArgs),
    /// Serve the simulated Affetto arm over Affetto's UDP protocol, in wall-clock time.
    ///
    /// A stand-in robot for an edge with `[plant] kind = "affetto-udp"`: command
    /// packets (12 integers 0–255) in on --robot-port, sensor packets (18
    /// values: q in %, p_a, p_b in kPa per joint) out to --controller at
    /// 100 Hz. Malformed datagrams are counted and ignored. Prints its
    /// counters as JSON when stopped (SIGINT/SIGTERM).
    AffettoSim(skillmem_edge::affetto_sim::SimArgs),
    /// Replay actuator torques open loop through a plant model (no controller).
    ///
    /// IN.csv has header `t,tau1,tau2`, rows 1 ms apart, torques in N·m held
    /// for one millisecond each. The arm starts at rest with all joint angles
    /// zero (straight along +x, gravity along −y). OUT.csv has header
    /// `t,q_a1,q_p1,q_a2,q_p2` (rad), one row per input row: the state after
    /// applying it. Input errors exit with code 2, naming the line.
    Simulate {
        /// Plant model (arm2: the only one with a torque replay).
        #[arg(long, default_value = "arm2")]
        plant: PlantKind,
        /// Point load at the tip, kg.
        #[arg(long, default_value_t = 0.0)]
        load: f64,
        /// Input torques CSV.
        #[arg(long, value_name = "IN.csv")]
        torques: PathBuf,
        /// Output states CSV.
        #[arg(long, value_name = "OUT.csv")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| {
                c.downcast_ref::<SimulateError>().is_some()
                    || c.downcast_ref::<ConfigError>().is_some()
            }) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => {
            tracing_subscriber::fmt()
                .with_env_filter(
                    tracing_subscriber::EnvFilter::try_from_default_env()
                        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,zenoh=warn")),
                )
                .with_writer(std::io::stderr)
                .init();
            run_edge(args)
        }
        Command::AffettoSim(args) => skillmem_edge::affetto_sim::run(&args),
        Command::Simulate {
            plant,
            load,
            torques,
            out,
        } => {
            anyhow::ensure!(
                plant == PlantKind::Arm2,
                "simulate replays torques through arm2 only, not {plant}"
            );
            check_load(load)?;
            let params = Arm2Params::with_load(load);
            let file = File::open(&torques)
                .with_context(|| format!("cannot open {}", torques.display()))?;
            let series = read_torques(file, params.step_s)
                .with_context(|| format!("in {}", torques.display()))?;
            let states = replay(params, &series);
            let file =
                File::create(&out).with_context(|| format!("cannot create {}", out.display()))?;
            write_states(file, &states)
                .with_context(|| format!("cannot write {}", out.display()))?;
            Ok(())
        }
    }
}
