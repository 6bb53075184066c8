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
