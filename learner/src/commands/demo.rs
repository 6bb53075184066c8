//! `skillmem-learner demo`: the whole system on this machine
//! ([`skillmem_lab::demo`]).

use std::path::PathBuf;

use skillmem_lab::demo::{self, DemoConfig};

/// A learner and simulated arm2 edges over loopback zenoh, a training
/// session, the test set after every model version.
#[derive(clap::Args, Clone)]
pub struct DemoArgs {
    /// Training samples.
    #[arg(long, default_value_t = 8)]
    samples: usize,
    /// Simulated edges (processes).
    #[arg(long, default_value_t = 2)]
    edges: usize,
    /// Seed of the tasks and the memory.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    /// Learner port on 127.0.0.1; the edges use the next ones.
    #[arg(long, default_value_t = 7447)]
    port: u16,
    /// Edge program (e.g. target/release/skillmem-edge); default: this binary's edge-worker.
    #[arg(long)]
    edge_bin: Option<PathBuf>,
    /// Record every rollout (per edge) and task into DIR/demo.mcap.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

impl DemoArgs {
    /// Runs the demo and prints its table.
    pub fn run(self) -> anyhow::Result<()> {
        let DemoArgs {
            samples,
            edges,
            seed,
            out,
            port,
            edge_bin,
            record,
        } = self;
        anyhow::ensure!(edges > 0, "--edges must be at least 1");
        let summary = demo::run(&DemoConfig {
            samples,
            edges,
            seed,
            out: out.clone(),
            port,
            edge_program: edge_bin,
            record,
        })?;
        println!("{}", demo::table(&summary));
        eprintln!("wrote {}", out.join("summary.json").display());
        Ok(())
    }
}
