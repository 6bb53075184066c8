//! Simulated edge processes, spawned for demos, experiments and tests.
//!
//! Each is `<this executable> edge-worker --id edge-i --listen tcp/127.0.0.1:P_i
//! --connect tcp/127.0.0.1:P_learner` (the learner binary embeds the edge's
//! `run`, `skillmem_edge::cli`), in max pacing. Since zenoh 1.9 peers do
//! not relay, so each edge connects to the learner directly. Children are
//! killed when their [`EdgeProcesses`] drops.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use anyhow::Context;
use skillmem_shared::msg::NodeId;

/// The program that runs an edge, and the subcommand before its arguments.
#[derive(Clone, Debug)]
pub struct EdgeProgram {
    /// Executable.
    pub path: PathBuf,
    /// Subcommand, e.g. `["run"]` for `skillmem-edge`, `["edge-worker"]` for the learner binary.
    pub subcommand: Vec<String>,
}

impl EdgeProgram {
    /// This executable's `edge-worker`.
    pub fn this_executable() -> anyhow::Result<Self> {
        Ok(Self {
            path: std::env::current_exe().context("cannot find this executable")?,
            subcommand: vec!["edge-worker".into()],
        })
    }

    /// A `skillmem-edge` binary.
    #[must_use]
    pub fn skillmem_edge(path: PathBuf) -> Self {
        Self {
            path,
            subcommand: vec!["run".into()],
        }
    }
}

impl EdgeProgram {
    /// The same program with more arguments for the edge's `run`.
    #[must_use]
    pub fn with_args(mut self, args: &[&str]) -> Self {
        self.subcommand
            .extend(args.iter().map(|a| (*a).to_string()));
        self
    }

    /// The same program driving `plant` (adds `--plant NAME` to its arguments).
    #[must_use]
    pub fn with_plant(mut self, plant: skillmem_robots::kind::PlantKind) -> Self {
        self.subcommand
            .extend(["--plant".into(), plant.name().into()]);
        self
    }
}

/// Spawned edge processes; killed on drop.
pub struct EdgeProcesses {
    children: Vec<Child>,
    ids: Vec<NodeId>,
}

impl EdgeProcesses {
    /// Spawns `count` edges named `<prefix>1…` listening on `first_port…`,
    /// connecting to `learner_port`, in the given pacing (`max` or `realtime`).
    pub fn spawn(
        program: &EdgeProgram,
        prefix: &str,
        count: usize,
        first_port: u16,
        learner_port: u16,
        pacing: &str,
    ) -> anyhow::Result<Self> {
        let mut children = Vec::with_capacity(count);
        let mut ids = Vec::with_capacity(count);
        for i in 0..count {
            let id = NodeId::new(&format!("{prefix}{}", i + 1))?;
            let port = first_port + i as u16;
            let child = Command::new(&program.path)
                .args(&program.subcommand)
                .args(["--id", id.as_str(), "--pacing", pacing])
                .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
                .args(["--connect", &format!("tcp/127.0.0.1:{learner_port}")])
                .env(
                    "RUST_LOG",
                    std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".into()),
                )
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .with_context(|| format!("cannot start {}", program.path.display()))?;
            children.push(child);
            ids.push(id);
        }
        Ok(Self { children, ids })
    }

    /// The edges' names.
    #[must_use]
    pub fn ids(&self) -> &[NodeId] {
        &self.ids
    }

    /// Kills one edge (tests of a vanished edge).
    pub fn kill(&mut self, index: usize) {
        if let Some(c) = self.children.get_mut(index) {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for EdgeProcesses {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
