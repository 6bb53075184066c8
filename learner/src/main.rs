//! `skillmem-learner`: the learning side (ILC, skill memory, experiments).
//!
//! `skillmem-learner experiment fig7 --plant arm2 --reps N --samples M --seed S --out DIR`
//! runs the bootstrapping experiment of the paper's Fig. 7 in this process
//! and writes `DIR/fig7.csv` (see [`skillmem_learner::experiment::fig7`]).

use std::path::PathBuf;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use skillmem_learner::experiment::fig7;

#[derive(Parser)]
#[command(
    name = "skillmem-learner",
    version,
    about = "skillmem's learner: ILC, OS-ELM skill memory, bootstrapping, experiments"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one of the paper's experiments and write CSV and a markdown summary.
    #[command(subcommand)]
    Experiment(Experiment),
}

#[derive(Clone, Copy, ValueEnum)]
enum PlantKind {
    /// The compliant 2-DOF planar arm.
    Arm2,
}

#[derive(Subcommand)]
enum Experiment {
    /// Fig. 7: test error with θ = PS(τ) and ILC rollouts per training task,
    /// as samples are consolidated into the skill memory.
    ///
    /// Writes DIR/fig7.csv (rep,n,test_mse,zero_ffwd_mse,rollouts),
    /// DIR/fig7_tasks.csv and DIR/fig7.md.
    Fig7 {
        /// Plant model.
        #[arg(long, value_enum, default_value = "arm2")]
        plant: PlantKind,
        /// Repetitions (each with its own seed for task order and hidden weights).
        #[arg(long, default_value_t = 10)]
        reps: usize,
        /// Training samples consolidated per repetition.
        #[arg(long, default_value_t = 15)]
        samples: usize,
        /// Master seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output directory.
        #[arg(long, default_value = "out/fig7")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// ILC stop tolerance, absolute joint MSE in rad² (default: the skill's, 1e-5).
        #[arg(long)]
        tolerance: Option<f64>,
    },
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Experiment(Experiment::Fig7 {
            plant: PlantKind::Arm2,
            reps,
            samples,
            seed,
            out,
            threads,
            tolerance,
        }) => {
            anyhow::ensure!(reps > 0, "--reps must be at least 1");
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
                .min(reps);
            let config = fig7::Fig7Config {
                reps,
                samples,
                seed,
                tolerance_mse: tolerance,
            };
            let start = Instant::now();
            eprintln!("fig7: {reps} repetitions × {samples} samples on {threads} threads");
            let result = fig7::run(&config, threads, &|r| {
                let rollouts: usize = r.tasks.iter().map(|t| t.rollouts).sum();
                eprintln!(
                    "  rep {} done after {:.1} s: {} ILC rollouts, final test_mse {:.3e}",
                    r.rep,
                    start.elapsed().as_secs_f64(),
                    rollouts,
                    r.test_mse.last().copied().unwrap_or(f64::NAN)
                );
            })?;
            let summary = fig7::write(&result, &out)?;
            println!("{summary}");
            eprintln!(
                "wrote {} in {:.1} s",
                out.join("fig7.csv").display(),
                start.elapsed().as_secs_f64()
            );
            Ok(())
        }
    }
}
