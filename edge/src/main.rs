//! `skillmem-edge`: the robot-side process.
//!
//! `skillmem-edge simulate` replays actuator torques open loop through the
//! arm2 model (see [`skillmem_edge::simulate`] for the file formats). Input
//! errors exit with code 2 and a message naming the line; other failures
//! exit with code 1.

use std::fs::File;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use skillmem_edge::plant::arm2::Arm2Params;
use skillmem_edge::simulate::{check_load, read_torques, replay, write_states, SimulateError};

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

#[derive(Clone, Copy, ValueEnum)]
enum PlantKind {
    /// The compliant 2-DOF planar arm (DESIGN.md §4).
    Arm2,
}

#[derive(Subcommand)]
enum Command {
    /// Replay actuator torques open loop through a plant model (no controller).
    ///
    /// IN.csv has header `t,tau1,tau2`, rows 1 ms apart, torques in N·m held
    /// for one millisecond each. The arm starts at rest with all joint angles
    /// zero (straight along +x, gravity along −y). OUT.csv has header
    /// `t,q_a1,q_p1,q_a2,q_p2` (rad), one row per input row: the state after
    /// applying it. Input errors exit with code 2, naming the line.
    Simulate {
        /// Plant model.
        #[arg(long, value_enum, default_value = "arm2")]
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
            if e.chain()
                .any(|c| c.downcast_ref::<SimulateError>().is_some())
            {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate {
            plant: PlantKind::Arm2,
            load,
            torques,
            out,
        } => {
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
