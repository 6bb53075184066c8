//! Simulated edge processes, spawned for demos, experiments and tests.
//!
//! Each is `<this executable> edge-worker --id edge-i --listen tcp/127.0.0.1:P_i
//! --connect tcp/127.0.0.1:P_learner` (the learner binary embeds the edge's
//! `run`, [`skillmem_edge::cli`]), in max pacing. Since zenoh 1.9 peers do
//! not relay, so each edge connects to the learner directly. Children are
//! killed when their [`EdgeProcesses`] drops.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use anyhow::Context;
use skillmem_shared::msg::NodeId;

/// Spawned edge processes; killed on drop.
pub struct EdgeProcesses {
    children: Vec<Child>,
    ids: Vec<NodeId>,
}

impl EdgeProcesses {
    /// Spawns `count` edges named `edge-1…` listening on `first_port…`,
    /// connecting to `learner_port`, with `program` (default: this executable
    /// with the `edge-worker` subcommand).
    pub fn spawn(
        count: usize,
        first_port: u16,
        learner_port: u16,
        program: Option<PathBuf>,
        pacing: &str,
    ) -> anyhow::Result<Self> {
        let (program, prefix): (PathBuf, Vec<&str>) = match program {
            Some(p) => (p, vec!["run"]),
            None => (
                std::env::current_exe().context("cannot find this executable")?,
                vec!["edge-worker"],
            ),
        };
        let mut children = Vec::with_capacity(count);
        let mut ids = Vec::with_capacity(count);
        for i in 0..count {
            let id = NodeId::new(&format!("edge-{}", i + 1))?;
            let port = first_port + i as u16;
            let child = Command::new(&program)
                .args(&prefix)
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
                .with_context(|| format!("cannot start {}", program.display()))?;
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
