//! `skillmem-learner demo`: the whole system on this machine
//! ([`skillmem_lab::demo`]).

use std::path::PathBuf;

use skillmem_lab::demo::{self, DemoConfig};

/// A learner and simulated edges over loopback zenoh, a training session
/// per skill, the test set after every model version.
#[derive(clap::Args, Clone)]
pub struct DemoArgs {
    /// The skills to train, comma-separated (arm2, affetto), all in this one
    /// learner at once, each on --edges edges of its plant; with several,
    /// each writes into DIR/<skill>/ [default: arm2].
    #[arg(long, value_delimiter = ',', default_value = "arm2")]
    skills: Vec<String>,
    /// Training samples.
    #[arg(long, default_value_t = 8)]
    samples: usize,
    /// Simulated edges (processes) per skill.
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
    /// Record every rollout (per edge) and task into DIR/demo.mcap (several
    /// skills: DIR/<skill>/demo.mcap).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

impl DemoArgs {
    /// Runs the demo and prints its table.
    pub fn run(self) -> anyhow::Result<()> {
        let DemoArgs {
            skills,
            samples,
            edges,
            seed,
            out,
            port,
            edge_bin,
            record,
        } = self;
        anyhow::ensure!(edges > 0, "--edges must be at least 1");
        let skills = skills
            .iter()
            .map(|name| skillmem_lab::skills::find(name))
            .collect::<Result<Vec<_>, _>>()?;
        for (i, s) in skills.iter().enumerate() {
            anyhow::ensure!(
                !skills[..i].iter().any(|t| t.name == s.name),
                "--skills names {} twice",
                s.name
            );
        }
        let several = skills.len() > 1;
        let summaries = demo::run(&DemoConfig {
            skills,
            samples,
            edges,
            seed,
            out: out.clone(),
            port,
            edge_program: edge_bin,
            record,
        })?;
        for summary in &summaries {
            println!("{}", demo::table(summary));
            let dir = if several {
                out.join(&summary.skill)
            } else {
                out.clone()
            };
            eprintln!("wrote {}", dir.join("summary.json").display());
        }
        Ok(())
    }
}
