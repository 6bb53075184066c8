//! `skillmem-learner serve` and `train`: the learner service, without or
//! with a training session ([`skillmem_lab::service`]).
//!
//! The learner's configuration file (`--config`, deploy/learner.toml) gives
//! every setting; each flag given overrides its field (as the edge's do).
//! A file with `[[skill]]` tables (deploy/learner-multi.toml) serves each of
//! its skills in this one process, on one zenoh session: each its own
//! memory, keys, model versions and, with `train`, session (one thread
//! each).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use skillmem_lab::config::{LearnerConfig, SessionConfig};
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::retry::RetryPolicy;
use skillmem_lab::service::session::train_session;
use skillmem_lab::skill::SkillSpec;
use skillmem_lab::skills::{self, SkillDef};
use skillmem_shared::msg::NodeId;
use skillmem_transport::{Node, ZenohConfig};

/// The learner service's settings: a file, and flags over it.
#[derive(clap::Args, Clone)]
pub struct ServiceArgs {
    /// Learner configuration file (TOML, see deploy/learner.toml, or
    /// deploy/learner-multi.toml for several skills); the flags below
    /// override it, field by field (a session flag, every skill's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Learner name [default: learner-1, or the file's].
    #[arg(long)]
    id: Option<NodeId>,
    /// Skill to serve, arm2 or affetto [default: arm2, or the file's; of a
    /// file of several skills, that one alone].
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
    /// state recovered from it at start-up; created if absent (one skill
    /// only).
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

    /// `serve`: the service until Ctrl-C.
    pub fn run(self) -> anyhow::Result<()> {
        let shutdown = shutdown_flag()?;
        let settings = service_settings(&self)?;
        let node = open_node(&settings)?;
        let services = settings
            .skills
            .iter()
            .map(|served| start_service(&node, &settings.id, served, serve_spec(served)?))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let names: Vec<&str> = settings.skills.iter().map(|s| s.skill.name).collect();
        eprintln!(
            "learner {} serving skill {}; Ctrl-C stops",
            settings.id,
            names.join(", ")
        );
        serve_until(&services, &shutdown);
        Ok(())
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
    /// Attempts of a rollout whose plant faulted (the edge went to its safe
    /// state, e.g. its robot fell silent), the first included, each after
    /// the edge says its plant is ready again; then the task goes back to
    /// the end of the queue.
    #[arg(long, default_value_t = RetryPolicy::default().tries)]
    rollout_tries: u32,
    /// Times a task whose rollouts kept faulting is queued again before it
    /// is set aside (the session goes on without it, and exits 1 at its
    /// end); also the times a session that lost every edge waits for edges
    /// to come back.
    #[arg(long, default_value_t = RetryPolicy::default().requeues)]
    requeues: u32,
    /// Longest wait for a faulted edge's plant to be ready again, and for
    /// edges to come back after every edge was lost, s.
    #[arg(long, default_value_t = RetryPolicy::default().ready_wait_s)]
    ready_wait_s: f64,
    /// Record every rollout (per edge) and task of the session into
    /// DIR/<skill>-train.mcap (JSON messages with schemas).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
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
            rollout_tries,
            requeues,
            ready_wait_s,
        } = self;
        anyhow::ensure!(rollout_tries >= 1, "--rollout-tries must be at least 1");
        anyhow::ensure!(
            ready_wait_s.is_finite() && ready_wait_s >= 0.0,
            "--ready-wait-s must be a finite number of seconds ≥ 0"
        );
        let retry = RetryPolicy {
            tries: rollout_tries,
            ready_wait_s,
            requeues,
        };
        let shutdown = shutdown_flag()?;
        let settings = service_settings(&args)?;
        let node = open_node(&settings)?;
        // Every skill's service first, so that each answers (status,
        // predict, its latest model) while any of them trains.
        let mut runs = Vec::new();
        for served in &settings.skills {
            let s = &served.session;
            let session = SessionConfig {
                samples: samples.unwrap_or(s.samples),
                seed: seed.unwrap_or(s.seed),
                min_edges: min_edges.unwrap_or(s.min_edges),
                wait_s: wait_s.unwrap_or(s.wait_s),
            };
            anyhow::ensure!(session.min_edges >= 1, "--min-edges must be at least 1");
            let mut service = start_service(
                &node,
                &settings.id,
                served,
                (served.skill.spec)(session.seed),
            )?;
            service.set_retry(retry);
            runs.push((served.skill, session, service));
        }
        let tagged = runs.len() > 1;
        let runs_ref = &runs;
        std::thread::scope(|scope| {
            let sessions: Vec<_> = runs_ref
                .iter()
                .map(|(skill, session, service)| {
                    let record = record.as_deref();
                    scope.spawn(move || train_skill(skill, session, service, record, tagged))
                })
                .collect();
            sessions
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(anyhow::anyhow!("a session panicked")))
                })
                .collect::<anyhow::Result<Vec<()>>>()
        })?;
        if keep_serving {
            let services: Vec<LearnerService> = runs.into_iter().map(|r| r.2).collect();
            serve_until(&services, &shutdown);
        }
        Ok(())
    }
}

/// One skill's training session on its live edges (`tagged`: its log lines
/// name the skill, as when a learner trains several).
fn train_skill(
    skill: &SkillDef,
    session: &SessionConfig,
    service: &LearnerService,
    record: Option<&std::path::Path>,
    tagged: bool,
) -> anyhow::Result<()> {
    let tag = if tagged {
        format!("{}: ", skill.name)
    } else {
        String::new()
    };
    let recorder = record
        .map(|dir| {
            skillmem_lab::record::Recorder::create(
                &dir.join(format!("{}-train.mcap", skill.name)),
                skill.name,
            )
        })
        .transpose()?;
    let SessionConfig {
        samples,
        seed,
        min_edges,
        wait_s,
    } = *session;
    let live = service
        .link()
        .wait_for_edges(min_edges, Duration::from_secs(wait_s));
    anyhow::ensure!(
        live.len() >= min_edges,
        "{tag}only {} of {min_edges} edges within {wait_s} s",
        live.len()
    );
    service.greet_new_edges(Duration::ZERO);
    let tasks = skillmem_lab::seeds::session_tasks(seed, samples, skill.sample);
    let left = skillmem_lab::service::session::remaining(service, seed, tasks.clone());
    if left.len() < samples {
        eprintln!(
            "{tag}resuming session {seed}: {} of {samples} tasks consolidated already",
            samples - left.len()
        );
    }
    eprintln!("{tag}training {} tasks on {} edges", left.len(), live.len());
    let result = train_session(
        service,
        seed,
        tasks,
        &live,
        &|edge, r| {
            eprintln!(
                "{tag}  version {} from {edge}: {} rollouts, MSE {:.2e} → {:.2e} {}",
                r.version, r.rollouts, r.first_mse, r.best_mse, skill.mse_unit
            );
        },
        recorder.as_ref(),
    )?;
    eprintln!(
        "{tag}session done: model version {}; {} rollouts retried after a plant fault, {} tasks re-queued, {} set aside",
        service.latest().version,
        result.retries,
        result.requeues,
        result.set_aside.len()
    );
    // Before this learner can leave: its edges hold its last version.
    let behind = service.settle(Duration::from_secs(2));
    if !behind.is_empty() {
        eprintln!("{tag}edges not at the last version within 2 s: {behind:?}");
    }
    if let Some(r) = recorder {
        r.finish_and_report()?;
    }
    anyhow::ensure!(
        result.set_aside.is_empty(),
        "{tag}{} of {} tasks not learnt, their rollouts faulting after every retry: {}",
        result.set_aside.len(),
        left.len(),
        result
            .set_aside
            .iter()
            .map(|(t, why)| format!("{:?} ({why})", t.0))
            .collect::<Vec<_>>()
            .join("; ")
    );
    Ok(())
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

/// One skill the learner serves: its definition, session and memory.
struct Served {
    skill: &'static SkillDef,
    /// Its `[session]` (or `[skill.session]`), or the defaults.
    session: SessionConfig,
    memory: Option<PathBuf>,
}

/// What a learner service runs with: its configuration file (or the
/// defaults), with the flags given over it.
struct Settings {
    id: NodeId,
    zenoh: ZenohConfig,
    skills: Vec<Served>,
}

/// The service's settings: the file's fields, each flag given overriding
/// its field.
fn service_settings(args: &ServiceArgs) -> anyhow::Result<Settings> {
    let file = args
        .config
        .as_deref()
        .map(LearnerConfig::load)
        .transpose()?;
    let id = match (&args.id, &file) {
        (Some(id), _) => id.clone(),
        (None, Some(c)) => c.id.clone(),
        (None, None) => NodeId::new("learner-1")?,
    };
    let (zenoh, mut skills) = match file {
        Some(c) => (
            c.zenoh,
            c.skills
                .into_iter()
                .map(|s| {
                    Ok(Served {
                        skill: skills::find(s.skill.as_str())?,
                        session: s.session,
                        memory: s.memory_dir,
                    })
                })
                .collect::<anyhow::Result<Vec<_>>>()?,
        ),
        None => (
            default_zenoh(),
            vec![Served {
                skill: skills::find(skillmem_lab::config::DEFAULT_SKILL)?,
                session: SessionConfig::default(),
                memory: None,
            }],
        ),
    };
    if let Some(name) = &args.skill {
        let skill = skills::find(name)?;
        match skills.iter().position(|s| s.skill.name == skill.name) {
            Some(i) => skills = vec![skills.swap_remove(i)],
            // One skill: the flag overrides its name.
            None if skills.len() == 1 => skills[0].skill = skill,
            None => anyhow::bail!(
                "--skill {name}: the file serves {}",
                skills
                    .iter()
                    .map(|s| s.skill.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
    if let Some(dir) = &args.memory {
        anyhow::ensure!(
            skills.len() == 1,
            "--memory {} is one skill's directory; this learner serves {} skills (--skill picks one)",
            dir.display(),
            skills.len()
        );
        skills[0].memory = Some(dir.clone());
    }
    Ok(Settings {
        id,
        zenoh: args.zenoh(zenoh),
        skills,
    })
}

/// The skill's spec for `serve`: a memory directory keeps the settings it
/// was made with (`meta.json`: hidden units, ridge, forgetting, weight
/// seed — e.g. `train --seed 5`'s), and `serve` serves it with those; a
/// new memory gets the skill's defaults (seed 1).
fn serve_spec(served: &Served) -> anyhow::Result<SkillSpec> {
    let mut spec = (served.skill.spec)(1);
    if let Some(dir) = &served.memory {
        if let Some(meta) = skillmem_lab::store::read_meta(dir)
            .with_context(|| format!("memory directory {}", dir.display()))?
        {
            spec.memory = meta.memory;
        }
    }
    Ok(spec)
}

/// The learner's one zenoh session, shared by every skill it serves.
fn open_node(settings: &Settings) -> anyhow::Result<Arc<Node>> {
    Ok(Arc::new(
        Node::open(&settings.zenoh).context("cannot open the zenoh session")?,
    ))
}

fn start_service(
    node: &Arc<Node>,
    id: &NodeId,
    served: &Served,
    spec: SkillSpec,
) -> anyhow::Result<LearnerService> {
    let skill = match &served.memory {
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
    LearnerService::start_with(node.clone(), skill, id.clone(), Duration::from_secs(60))
}

/// Greets every service's edges as they join (woken by their liveliness),
/// and looks at `shutdown` at least every 100 ms.
fn serve_until(services: &[LearnerService], shutdown: &AtomicBool) {
    let wait = Duration::from_millis(100) / services.len().max(1) as u32;
    while !shutdown.load(Ordering::Relaxed) {
        for service in services {
            service.greet_new_edges(wait);
        }
    }
}
