//! `skillmem-learner demo`: the whole system on one machine, embedded defaults.
//!
//! A learner (this process) and `edges` simulated arm2 edges (child
//! processes, max pacing) over loopback zenoh in peer mode, multicast
//! scouting off, no router: the learner listens on `tcp/127.0.0.1:PORT`, edge
//! i on `PORT + i` and connects to the learner. The learner waits for the
//! edges' liveliness tokens, trains `samples` random arm2 tasks in one session
//! (each edge its own task; one shared memory), then runs the fixed fig7 test
//! set (shapes #1, #25, #50, #75, #100 × loads 0, 1, 2 kg) with every model
//! version n = 0..samples, spread over the edges. The memory is durable, in
//! `DIR/memory` (made new each run; see [`crate::store`]).
//!
//! `DIR/summary.json`: `{"edges": [{"id", "rollouts"}], "samples",
//! "test_mse": [n = 0..samples], "zero_ffwd_mse", "tasks": [...], "wall_s",
//! "memory_dir"}`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use skillmem_shared::msg::NodeId;
use skillmem_transport::{Node, ZenohConfig};

use crate::record::Recorder;
use crate::service::learner::LearnerService;
use crate::service::session::{evaluate, train};
use crate::service::spawn::{EdgeProcesses, EdgeProgram};
use crate::skill::Skill;
use crate::skills::arm2::ARM2;

/// Demo parameters.
#[derive(Clone, Debug)]
pub struct DemoConfig {
    /// Training samples.
    pub samples: usize,
    /// Edge processes.
    pub edges: usize,
    /// Seed of the tasks and the memory's hidden weights.
    pub seed: u64,
    /// Output directory.
    pub out: PathBuf,
    /// Learner port; edges use the next ones.
    pub port: u16,
    /// Edge program (`skillmem-edge`); default: this executable's `edge-worker`.
    pub edge_program: Option<PathBuf>,
    /// Record every rollout and task into `DIR/demo.mcap`.
    pub record: Option<PathBuf>,
}

/// One edge in the summary.
#[derive(Clone, Debug, Serialize)]
pub struct EdgeSummary {
    /// Edge name.
    pub id: String,
    /// Rollouts it ran.
    pub rollouts: u64,
}

/// One training task in the summary.
#[derive(Clone, Debug, Serialize)]
pub struct TaskSummary {
    /// Consolidation order, 1-based.
    pub n: usize,
    /// Edge that learnt it.
    pub edge: String,
    /// Shape s.
    pub shape: f64,
    /// Load, kg.
    pub load_kg: f64,
    /// ILC rollouts.
    pub rollouts: usize,
    /// MSE with PS(τ), rad².
    pub first_mse: f64,
    /// Best MSE, rad².
    pub best_mse: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DemoSummary {
    /// Edges and their rollouts.
    pub edges: Vec<EdgeSummary>,
    /// Samples consolidated.
    pub samples: usize,
    /// Mean test MSE after n samples, n = 0..samples, rad².
    pub test_mse: Vec<f64>,
    /// Mean test MSE with zero feed-forward, rad².
    pub zero_ffwd_mse: f64,
    /// Training tasks.
    pub tasks: Vec<TaskSummary>,
    /// Wall time, s.
    pub wall_s: f64,
    /// The durable memory's directory (`skillmem-learner memory inspect` it).
    pub memory_dir: PathBuf,
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Runs the demo and writes `DIR/summary.json`.
pub fn run(cfg: &DemoConfig) -> anyhow::Result<DemoSummary> {
    let start = Instant::now();
    let recorder = cfg
        .record
        .as_ref()
        .map(|dir| Recorder::create(&dir.join("demo.mcap"), ARM2.name))
        .transpose()?;
    let node = Arc::new(
        Node::open(&ZenohConfig::loopback(cfg.port, &[])).with_context(|| {
            format!(
                "cannot open zenoh on tcp/127.0.0.1:{} (is another demo running? use --port)",
                cfg.port
            )
        })?,
    );
    // The demo's memory is durable too, in its output folder, and new each
    // run (a second run would otherwise resume the first one's memory).
    let memory_dir = cfg.out.join("memory");
    match std::fs::remove_dir_all(&memory_dir) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(e).with_context(|| format!("cannot clear {}", memory_dir.display())),
    }
    let (skill, _) = Skill::open((ARM2.spec)(cfg.seed), &memory_dir)?;
    let service = LearnerService::start_with(
        node,
        skill,
        NodeId::new("learner")?,
        Duration::from_secs(60),
    )?;
    eprintln!(
        "demo: learner on tcp/127.0.0.1:{}, starting {} simulated arm2 edges",
        cfg.port, cfg.edges
    );
    let program = match &cfg.edge_program {
        Some(p) => EdgeProgram::skillmem_edge(p.clone()),
        None => EdgeProgram::this_executable()?,
    };
    let _edges = EdgeProcesses::spawn(&program, "edge-", cfg.edges, cfg.port + 1, cfg.port, "max")?;
    let live = service
        .link()
        .wait_for_edges(cfg.edges, Duration::from_secs(60));
    anyhow::ensure!(
        live.len() >= cfg.edges,
        "only {} of {} edges came up within 60 s",
        live.len(),
        cfg.edges
    );
    service.greet_new_edges(Duration::ZERO);
    // Version 0, the untrained memory: θ = 0, i.e. zero feed-forward.
    let untrained = service.latest();

    let tasks = crate::seeds::session_tasks(cfg.seed, cfg.samples, ARM2.sample);
    let bar = ProgressBar::new(cfg.samples as u64);
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} samples, ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let plain = !std::io::stderr().is_terminal();
    let session = train(
        &service,
        tasks,
        &live,
        &|edge, r| {
            let line = format!(
                "sample {} from {edge}: {} rollouts, MSE {:.2e} → {:.2e} rad²",
                r.version, r.rollouts, r.first_mse, r.best_mse
            );
            if plain {
                eprintln!("  {line}");
            }
            bar.set_message(line);
            bar.inc(1);
        },
        recorder.as_ref(),
    )?;
    bar.finish_and_clear();

    eprintln!(
        "demo: evaluating {} model versions on the 15-task test set",
        session.snapshots.len() + 1
    );
    let test = (ARM2.test_set)();
    let mut models = vec![untrained];
    models.extend(session.snapshots.iter().cloned());
    let mse = evaluate(service.link(), &live, &models, &test, recorder.as_ref())?;
    if let Some(r) = recorder {
        r.finish_and_report()?;
    }
    let test_mse: Vec<f64> = mse.iter().map(|m| mean(m)).collect();
    let zero_ffwd_mse = test_mse[0];

    let per_edge = service.link().rollouts_per_edge();
    let summary = DemoSummary {
        edges: live
            .iter()
            .map(|e| EdgeSummary {
                id: e.to_string(),
                rollouts: per_edge.get(e).copied().unwrap_or(0),
            })
            .collect(),
        samples: session.snapshots.len(),
        test_mse,
        zero_ffwd_mse,
        tasks: session
            .reports
            .iter()
            .enumerate()
            .map(|(i, (edge, r))| TaskSummary {
                n: i + 1,
                edge: edge.to_string(),
                shape: r.task.0[0],
                load_kg: r.task.0[1],
                rollouts: r.rollouts,
                first_mse: r.first_mse,
                best_mse: r.best_mse,
            })
            .collect(),
        wall_s: start.elapsed().as_secs_f64(),
        memory_dir,
    };
    write(&summary, &cfg.out)?;
    Ok(summary)
}

fn write(summary: &DemoSummary, dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("summary.json");
    std::fs::write(&path, serde_json::to_vec_pretty(summary)?)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// The final table.
#[must_use]
pub fn table(s: &DemoSummary) -> String {
    let mut out = String::new();
    out += &format!("{:<10} {:>9}\n", "edge", "rollouts");
    for e in &s.edges {
        out += &format!("{:<10} {:>9}\n", e.id, e.rollouts);
    }
    out += &format!(
        "\n{:>3} {:>14} {:>12}\n",
        "n", "test_mse rad²", "/ zero ffwd"
    );
    for (n, t) in s.test_mse.iter().enumerate() {
        out += &format!("{n:>3} {t:>14.4e} {:>12.4}\n", t / s.zero_ffwd_mse);
    }
    out += &format!("\nwall time {:.1} s\n", s.wall_s);
    out
}
