//! `skillmem-learner serve` and `train`: the learner service, without or
//! with a training session ([`skillmem_lab::service`]).
//!
//! The learner's configuration file (`--config`, deploy/learner.toml) gives
//! every setting; each flag given overrides its field (as the edge's do).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use skillmem_lab::config::{LearnerConfig, SessionConfig};
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train_session;
use skillmem_lab::skill::SkillSpec;
use skillmem_lab::skills::{self, SkillDef};
use skillmem_shared::msg::NodeId;
use skillmem_transport::{Node, ZenohConfig};

/// The learner service's settings: a file, and flags over it.
#[derive(clap::Args, Clone)]
pub struct ServiceArgs {
    /// Learner configuration file (TOML, see deploy/learner.toml); the flags
    /// below override it, field by field.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Learner name [default: learner-1, or the file's].
    #[arg(long)]
    id: Option<NodeId>,
    /// Skill to serve, arm2 or affetto [default: arm2, or the file's].
    #[arg(long)]
    skill: Option<String>,
    /// zenoh endpoint to listen on (repeatable) [default: tcp/127.0.0.1:7447,
    /// or the file's].
    #[arg(long)]
    listen: Vec<String>,
    /// zenoh endpoint to connect to (repeatable) [default: none, or the file's].
    #[arg(long)]
    connect: Vec<String>,
    /// A zenoh JSON5 configuration file (deploy/zenoh/*.json5) instead of the
    /// endpoints.
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// The durable skill memory: every consolidated sample journalled here
    /// (flushed before its model version is published), snapshots, and the
    /// state recovered from it at start-up; created if absent.
    #[arg(long, value_name = "DIR")]
    memory: Option<PathBuf>,
}

impl ServiceArgs {
    /// `base` (the file's, or the default) with the flags given over it.
    fn zenoh(&self, mut z: ZenohConfig) -> ZenohConfig {
        if !self.listen.is_empty() {
            z.listen = self.listen.clone();
        }
        if !self.connect.is_empty() {
            z.connect = self.connect.clone();
        }
        if self.zenoh_config.is_some() {
            z.config_file = self.zenoh_config.clone();
            if self.listen.is_empty() {
                z.listen.clear();
            }
        }
        z
    }
}

/// The learner's zenoh endpoints without a file: listen on 7447, connect nowhere.
pub fn default_zenoh() -> ZenohConfig {
    let mut z = ZenohConfig::loopback(0, &[]);
    z.listen = vec!["tcp/127.0.0.1:7447".to_string()];
    z
}

/// `train`: the service with a training session over the live edges.
#[derive(clap::Args, Clone)]
pub struct TrainArgs {
    #[command(flatten)]
    service: ServiceArgs,
    /// Training samples [default: 8, or the file's].
    #[arg(long)]
    samples: Option<usize>,
    /// Seed of the tasks and the memory [default: 1, or the file's].
    #[arg(long)]
    seed: Option<u64>,
    /// Edges to wait for before training [default: 1, or the file's].
    #[arg(long)]
    min_edges: Option<usize>,
    /// How long to wait for them, s [default: 60, or the file's].
    #[arg(long)]
    wait_s: Option<u64>,
    /// Keep serving after the session (until Ctrl-C).
    #[arg(long)]
    keep_serving: bool,
    /// Record every rollout (per edge) and task of the session into
    /// DIR/<skill>-train.mcap (JSON messages with schemas).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

impl ServiceArgs {
    /// `serve`: the service until Ctrl-C.
    pub fn run(self) -> anyhow::Result<()> {
        let args = self;
        let shutdown = shutdown_flag()?;
        let settings = service_settings(&args)?;
        let service = start_service(&settings, serve_spec(&settings)?)?;
        eprintln!(
            "learner {} serving skill {}; Ctrl-C stops",
            settings.id, settings.skill.name
        );
        serve_until(&service, &shutdown);
        Ok(())
    }
}

impl TrainArgs {
    /// Waits for the edges, trains the session's tasks, then serves on if asked.
    pub fn run(self) -> anyhow::Result<()> {
        let TrainArgs {
            service: args,
            samples,
            seed,
            min_edges,
            wait_s,
            keep_serving,
            record,
        } = self;
        let shutdown = shutdown_flag()?;
        let settings = service_settings(&args)?;
        let skill = settings.skill;
        let recorder = record
            .map(|dir| {
                skillmem_lab::record::Recorder::create(
                    &dir.join(format!("{}-train.mcap", skill.name)),
                    skill.name,
                )
            })
            .transpose()?;
        let s = &settings.session;
        let samples = samples.unwrap_or(s.samples);
        let seed = seed.unwrap_or(s.seed);
        let min_edges = min_edges.unwrap_or(s.min_edges);
        let wait_s = wait_s.unwrap_or(s.wait_s);
        anyhow::ensure!(min_edges >= 1, "--min-edges must be at least 1");
        let service = start_service(&settings, (settings.skill.spec)(seed))?;
        let live = service
            .link()
            .wait_for_edges(min_edges, Duration::from_secs(wait_s));
        anyhow::ensure!(
            live.len() >= min_edges,
            "only {} of {min_edges} edges within {wait_s} s",
            live.len()
        );
        service.greet_new_edges(Duration::ZERO);
        let tasks = skillmem_lab::seeds::session_tasks(seed, samples, skill.sample);
        let left = skillmem_lab::service::session::remaining(&service, seed, tasks.clone());
        if left.len() < samples {
            eprintln!(
                "resuming session {seed}: {} of {samples} tasks consolidated already",
                samples - left.len()
            );
        }
        eprintln!("training {} tasks on {} edges", left.len(), live.len());
        let _result = train_session(
            &service,
            seed,
            tasks,
            &live,
            &|edge, r| {
                eprintln!(
                    "  version {} from {edge}: {} rollouts, MSE {:.2e} → {:.2e} {}",
                    r.version, r.rollouts, r.first_mse, r.best_mse, skill.mse_unit
                );
            },
            recorder.as_ref(),
        )?;
        eprintln!("session done: model version {}", service.latest().version);
        if let Some(r) = recorder {
            r.finish_and_report()?;
        }
        if keep_serving {
            serve_until(&service, &shutdown);
        }
        Ok(())
    }
}

/// A flag set by SIGINT and SIGTERM.
fn shutdown_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, flag.clone())
            .context("cannot install a signal handler")?;
    }
    Ok(flag)
}

/// What a learner service runs with: its configuration file (or the
/// defaults), with the flags given over it.
struct Settings {
    id: NodeId,
    skill: &'static SkillDef,
    zenoh: ZenohConfig,
    /// The file's `[session]`, or the defaults.
    session: SessionConfig,
    memory: Option<PathBuf>,
}

/// The service's settings: the file's fields, each flag given overriding
/// its field.
fn service_settings(args: &ServiceArgs) -> anyhow::Result<Settings> {
    let file = args
        .config
        .as_deref()
        .map(LearnerConfig::load)
        .transpose()?;
    let skill = match (&args.skill, &file) {
        (Some(name), _) => skills::find(name)?,
        (None, Some(c)) => skills::find(c.skill.as_str())?,
        (None, None) => skills::find("arm2")?,
    };
    let id = match (&args.id, &file) {
        (Some(id), _) => id.clone(),
        (None, Some(c)) => c.id.clone(),
        (None, None) => NodeId::new("learner-1")?,
    };
    let (zenoh, session, memory_dir) = match file {
        Some(c) => (c.zenoh, c.session, c.memory_dir),
        None => (default_zenoh(), SessionConfig::default(), None),
    };
    Ok(Settings {
        id,
        skill,
        zenoh: args.zenoh(zenoh),
        session,
        memory: args.memory.clone().or(memory_dir),
    })
}

/// The skill's spec for `serve`: a memory directory keeps the settings it
/// was made with (`meta.json`: hidden units, ridge, forgetting, weight
/// seed — e.g. `train --seed 5`'s), and `serve` serves it with those; a
/// new memory gets the skill's defaults (seed 1).
fn serve_spec(settings: &Settings) -> anyhow::Result<SkillSpec> {
    let mut spec = (settings.skill.spec)(1);
    if let Some(dir) = &settings.memory {
        if let Some(meta) = skillmem_lab::store::read_meta(dir)
            .with_context(|| format!("memory directory {}", dir.display()))?
        {
            spec.memory = meta.memory;
        }
    }
    Ok(spec)
}

fn start_service(settings: &Settings, spec: SkillSpec) -> anyhow::Result<LearnerService> {
    let skill = match &settings.memory {
        Some(dir) => {
            let (skill, r) = skillmem_lab::skill::Skill::open(spec, dir)
                .with_context(|| format!("memory directory {}", dir.display()))?;
            eprintln!(
                "memory {}: version {} ({}{} journal entries replayed{})",
                dir.display(),
                skill.memory().version(),
                r.snapshot_records
                    .map_or(String::new(), |n| format!("snapshot of {n} entries + ")),
                r.replayed,
                if r.torn_bytes > 0 {
                    format!("; a torn last record of {} bytes dropped", r.torn_bytes)
                } else {
                    String::new()
                }
            );
            skill
        }
        None => skillmem_lab::skill::Skill::new(spec)?,
    };
    let node = Arc::new(Node::open(&settings.zenoh).context("cannot open the zenoh session")?);
    LearnerService::start_with(node, skill, settings.id.clone(), Duration::from_secs(60))
}

/// Greets edges as they join (woken by their liveliness), and looks at
/// `shutdown` at least every 100 ms.
fn serve_until(service: &LearnerService, shutdown: &AtomicBool) {
    while !shutdown.load(Ordering::Relaxed) {
        service.greet_new_edges(Duration::from_millis(100));
    }
}
