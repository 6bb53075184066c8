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
//! `DIR/summary.json`: `{"skill", "edges": [{"id", "rollouts"}], "samples",
//! "test_mse": [n = 0..samples], "zero_ffwd_mse", "tasks": [...], "wall_s",
//! "memory_dir"}`.
//!
//! With several skills (`--skills arm2,affetto`) the one learner serves and
//! trains each at once (a thread per session, one zenoh session), each on
//! `edges` edges of its own plant (`<skill>-edge-i`, ports after the
//! previous skill's), its memory, summary and recording in `DIR/<skill>/`
//! and its test set that skill's (Affetto: fig9's nine tasks).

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
use crate::skills::SkillDef;

/// Demo parameters.
#[derive(Clone, Debug)]
pub struct DemoConfig {
    /// The skills to train, each on its own edges (the README's demo: arm2).
    pub skills: Vec<&'static SkillDef>,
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
    /// Record every rollout and task into `DIR/demo.mcap` (several skills:
    /// `DIR/<skill>/demo.mcap`).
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
    /// The task, by its axes' names (arm2: `shape`, `load_kg`; Affetto:
    /// `shape`, `duration_s`).
    #[serde(flatten)]
    pub task: std::collections::BTreeMap<String, f64>,
    /// ILC rollouts.
    pub rollouts: usize,
    /// MSE with PS(τ), in the skill's unit (arm2 rad², Affetto %²).
    pub first_mse: f64,
    /// Best MSE.
    pub best_mse: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct DemoSummary {
    /// The skill.
    pub skill: String,
    /// Edges and their rollouts.
    pub edges: Vec<EdgeSummary>,
    /// Samples consolidated.
    pub samples: usize,
    /// Mean test MSE after n samples, n = 0..samples, in the skill's unit.
    pub test_mse: Vec<f64>,
    /// Mean test MSE with zero feed-forward.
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

/// Runs the demo and writes each skill's `summary.json`.
pub fn run(cfg: &DemoConfig) -> anyhow::Result<Vec<DemoSummary>> {
    anyhow::ensure!(!cfg.skills.is_empty(), "the demo needs a skill");
    let start = Instant::now();
    let node = Arc::new(
        Node::open(&ZenohConfig::loopback(cfg.port, &[])).with_context(|| {
            format!(
                "cannot open zenoh on tcp/127.0.0.1:{} (is another demo running? use --port)",
                cfg.port
            )
        })?,
    );
    let several = cfg.skills.len() > 1;
    // Every skill's service first, then a session per skill at once.
    let services = cfg
        .skills
        .iter()
        .map(|skill| {
            let dir = if several {
                cfg.out.join(skill.name)
            } else {
                cfg.out.clone()
            };
            // The demo's memory is durable too, in its output folder, and new
            // each run (a second run would otherwise resume the first one's).
            let memory_dir = dir.join("memory");
            match std::fs::remove_dir_all(&memory_dir) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(e).with_context(|| format!("cannot clear {}", memory_dir.display()))
                }
            }
            let (learning, _) = Skill::open((skill.spec)(cfg.seed), &memory_dir)?;
            let service = LearnerService::start_with(
                node.clone(),
                learning,
                NodeId::new("learner")?,
                Duration::from_secs(60),
            )?;
            Ok((*skill, dir, memory_dir, service))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let summaries = std::thread::scope(|scope| {
        let runs: Vec<_> = services
            .iter()
            .enumerate()
            .map(|(i, (skill, dir, memory_dir, service))| {
                let first_port = cfg.port + 1 + (i * cfg.edges) as u16;
                scope.spawn(move || {
                    run_skill(
                        cfg, skill, service, first_port, dir, memory_dir, start, several,
                    )
                })
            })
            .collect();
        runs.into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("a demo session panicked")))
            })
            .collect::<anyhow::Result<Vec<_>>>()
    })?;
    Ok(summaries)
}

/// One skill's part of the demo: its edges, its session, its test set.
#[allow(clippy::too_many_arguments)]
fn run_skill(
    cfg: &DemoConfig,
    skill: &SkillDef,
    service: &LearnerService,
    first_port: u16,
    dir: &Path,
    memory_dir: &Path,
    start: Instant,
    several: bool,
) -> anyhow::Result<DemoSummary> {
    let tag = if several {
        format!("{}: ", skill.name)
    } else {
        String::new()
    };
    let recorder = cfg
        .record
        .as_ref()
        .map(|d| {
            let d = if several {
                d.join(skill.name)
            } else {
                d.clone()
            };
            Recorder::create(&d.join("demo.mcap"), skill.name)
        })
        .transpose()?;
    eprintln!(
        "demo: {tag}learner on tcp/127.0.0.1:{}, starting {} simulated {} edges",
        cfg.port, cfg.edges, skill.plant
    );
    let program = match &cfg.edge_program {
        Some(p) => EdgeProgram::skillmem_edge(p.clone()),
        None => EdgeProgram::this_executable()?,
    }
    .with_plant(skill.plant);
    let prefix = if several {
        format!("{}-edge-", skill.name)
    } else {
        "edge-".to_string()
    };
    let _edges = EdgeProcesses::spawn(&program, &prefix, cfg.edges, first_port, cfg.port, "max")?;
    let live = service
        .link()
        .wait_for_edges(cfg.edges, Duration::from_secs(60));
    anyhow::ensure!(
        live.len() >= cfg.edges,
        "{tag}only {} of {} edges came up within 60 s",
        live.len(),
        cfg.edges
    );
    service.greet_new_edges(Duration::ZERO);
    // Version 0, the untrained memory: θ = 0, i.e. zero feed-forward.
    let untrained = service.latest();
    let tasks = crate::seeds::session_tasks(cfg.seed, cfg.samples, skill.sample);
    let bar = if several {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(cfg.samples as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} samples, ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let plain = several || !std::io::stderr().is_terminal();
    let session = train(
        service,
        tasks,
        &live,
        &|edge, r| {
            let line = format!(
                "sample {} from {edge}: {} rollouts, MSE {:.2e} → {:.2e} {}",
                r.version, r.rollouts, r.first_mse, r.best_mse, skill.mse_unit
            );
            if plain {
                eprintln!("  {tag}{line}");
            }
            bar.set_message(line);
            bar.inc(1);
        },
        recorder.as_ref(),
    )?;
    bar.finish_and_clear();
    let test = (skill.test_set)();
    eprintln!(
        "demo: {tag}evaluating {} model versions on the {}-task test set",
        session.snapshots.len() + 1,
        test.len()
    );
    let mut models = vec![untrained];
    models.extend(session.snapshots.iter().cloned());
    let mse = evaluate(service.link(), &live, &models, &test, recorder.as_ref())?;
    if let Some(r) = recorder {
        r.finish_and_report()?;
    }
    let test_mse: Vec<f64> = mse.iter().map(|m| mean(m)).collect();
    for ((model, per_task), &m) in models.iter().zip(&mse).zip(&test_mse) {
        service.publish_progress(&skillmem_shared::msg::Progress::Test {
            learner: service.id().to_string(),
            model_version: model.version,
            samples: model.samples,
            test_mse: m,
            per_task: per_task.clone(),
        });
    }
    let zero_ffwd_mse = test_mse[0];
    let per_edge = service.link().rollouts_per_edge();
    let axes = (skill.spec)(cfg.seed).space.axes().to_vec();
    let summary = DemoSummary {
        skill: skill.name.to_string(),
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
                task: axes
                    .iter()
                    .map(|a| a.name.clone())
                    .zip(r.task.0.iter().copied())
                    .collect(),
                rollouts: r.rollouts,
                first_mse: r.first_mse,
                best_mse: r.best_mse,
            })
            .collect(),
        wall_s: start.elapsed().as_secs_f64(),
        memory_dir: memory_dir.to_path_buf(),
    };
    write(&summary, dir)?;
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
    let mut out = format!("skill {}\n\n", s.skill);
    out += &format!("{:<16} {:>9}\n", "edge", "rollouts");
    for e in &s.edges {
        out += &format!("{:<16} {:>9}\n", e.id, e.rollouts);
    }
    out += &format!("\n{:>3} {:>14} {:>12}\n", "n", "test_mse", "/ zero ffwd");
    for (n, t) in s.test_mse.iter().enumerate() {
        out += &format!("{n:>3} {t:>14.4e} {:>12.4}\n", t / s.zero_ffwd_mse);
    }
    out += &format!("\nwall time {:.1} s\n", s.wall_s);
    out
}
