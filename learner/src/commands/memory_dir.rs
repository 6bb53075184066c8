//! `skillmem-learner memory inspect|export|import`: the durable skill
//! memory of a `--memory DIR` ([`skillmem_lab::store`]).

use std::path::PathBuf;

use anyhow::Context;
use skillmem_lab::store::{self, export};

/// What to do with a memory directory.
#[derive(clap::Subcommand)]
pub enum MemoryCommand {
    /// Print what DIR holds, as JSON: skill, version, samples, journal
    /// entries, the delay prior, how a learner would recover it (snapshot,
    /// entries replayed, a torn last record), and its settings. Changes nothing.
    Inspect {
        /// The memory directory.
        dir: PathBuf,
    },
    /// Write DIR's memory (settings and every journal entry, floats exact)
    /// as one JSON file.
    Export {
        /// The memory directory.
        dir: PathBuf,
        /// Output file (default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print θ = PS(τ) of DIR's memory for the task τ as JSON: `{"skill",
    /// "version", "task", "dof", "per_dof", "theta": [[…K + 2 values…] per
    /// DOF]}`, every value written so that it reads back to the same bits
    /// (Python's `skillmem.Memory.open(DIR).predict(τ)` gives the same).
    Predict {
        /// The memory directory.
        dir: PathBuf,
        /// τ, its axes' values separated by commas (arm2: shape,load_kg;
        /// Affetto: shape,duration_s).
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        task: Vec<f64>,
    },
    /// Create the memory directory DIR (absent or empty) from an exported
    /// FILE; its PS(τ) is bit-identical to the exported one.
    Import {
        /// The exported JSON file.
        file: PathBuf,
        /// The new memory directory.
        dir: PathBuf,
    },
}

impl MemoryCommand {
    /// Runs the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            MemoryCommand::Inspect { dir } => {
                let (inspection, _, _) = store::inspect(&dir, store::fresh_state)?;
                println!("{}", serde_json::to_string_pretty(&inspection)?);
            }
            MemoryCommand::Export { dir, out } => {
                let file = export::export(&dir)?;
                let json = serde_json::to_string(&file)?;
                match out {
                    Some(path) => {
                        std::fs::write(&path, json + "\n")
                            .with_context(|| format!("cannot write {}", path.display()))?;
                        eprintln!(
                            "exported {} entries of {} into {}",
                            file.entries.len(),
                            dir.display(),
                            path.display()
                        );
                    }
                    None => println!("{json}"),
                }
            }
            MemoryCommand::Predict { dir, task } => {
                let (inspection, state, _) = store::inspect(&dir, store::fresh_state)?;
                let task = skillmem_shared::task::Task(task);
                let theta = state.memory.predict(&task).map_err(|e| {
                    anyhow::anyhow!(
                        "--task {:?} for the memory of {}: {e}",
                        task.0,
                        dir.display()
                    )
                })?;
                let rows: Vec<&[f64]> = (0..theta.dof()).map(|j| theta.of_dof(j)).collect();
                let out = serde_json::json!({
                    "skill": inspection.skill,
                    "version": inspection.version,
                    "task": task.0,
                    "dof": theta.dof(),
                    "per_dof": theta.per_dof(),
                    "theta": rows,
                });
                println!("{out}");
            }
            MemoryCommand::Import { file, dir } => {
                let text = std::fs::read_to_string(&file)
                    .with_context(|| format!("cannot read {}", file.display()))?;
                let export: export::Export = serde_json::from_str(&text).map_err(|e| {
                    anyhow::anyhow!("{}:{}:{}: {e}", file.display(), e.line(), e.column())
                })?;
                let version = export::import(&export, &dir)?;
                eprintln!(
                    "imported {} entries into {} (model version {version})",
                    export.entries.len(),
                    dir.display()
                );
            }
        }
        Ok(())
    }
}
