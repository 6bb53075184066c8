//! `skillmem-learner`: the learning side (ILC, skill memory, experiments).
//!
//! * `demo` — a learner and two simulated edges over loopback zenoh
//!   ([`skillmem_lab::demo`]);
//! * `serve` / `train` — the learner service, without or with a training
//!   session ([`skillmem_lab::service`]);
//! * `experiment fig7|fig9|fig8b` — the paper's Fig. 7 (arm2) and Fig. 9
//!   (Affetto), in process or over K edges
//!   ([`skillmem_lab::experiment::bootstrap`]), and the Fig. 8b grid
//!   ([`skillmem_lab::experiment::fig8b`]);
//! * `affetto-sim` (hidden) — the edge's simulated Affetto behind UDP;
//! * `bench hop|rt` — benchmarks that need processes ([`bench`]);
//! * `edge-worker` (hidden) — the edge's `run`, so that this binary can spawn
//!   simulated edges.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

mod bench;
mod commands;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use skillmem_edge::cli::RunArgs;
use skillmem_lab::config::{LearnerConfig, SessionConfig};
use skillmem_lab::demo::{self, DemoConfig};
use skillmem_lab::experiment::bootstrap::{self, Figure, RunnerFactory};
use skillmem_lab::experiment::fig7::FIG7;
use skillmem_lab::experiment::fig8b;
use skillmem_lab::experiment::fig9::FIG9;
use skillmem_lab::service::edges::{EdgeLink, EdgePool, PooledRunner};
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train_session;
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skill::SkillSpec;
use skillmem_lab::skills::{self, SkillDef};
use skillmem_robots::kind::{PlantKind, PlantSettings};
use skillmem_shared::msg::NodeId;
use skillmem_shared::task::Task;
use skillmem_transport::{Node, ZenohConfig};

#[derive(Parser)]
#[command(
    name = "skillmem-learner",
    version,
    about = "skillmem's learner: ILC, OS-ELM skill memory, bootstrapping, experiments"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The whole system on this machine: a learner and simulated arm2 edges
    /// over loopback zenoh (peer mode, no router), a training session, the
    /// test set after every model version; writes DIR/summary.json.
    Demo {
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
    },
    /// The learner service without a session: the skill memory, model
    /// versions to edges, the predict and status queryables. With
    /// `--memory DIR`, the memory DIR holds, with the settings it was made
    /// with. Stops on Ctrl-C.
    Serve(ServiceArgs),
    /// The learner service with a training session over the live edges:
    /// each idle edge learns its own random task; one shared memory.
    Train {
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
    },
    /// Run one of the paper's experiments and write CSV and a markdown summary.
    #[command(subcommand)]
    Experiment(Experiment),
    /// The durable skill memory of `--memory DIR`: inspect, export, import.
    #[command(subcommand)]
    Memory(MemoryCommand),
    /// The edge's `run` (spawned by demo, experiments and tests).
    #[command(hide = true)]
    EdgeWorker(RunArgs),
    /// The edge's `affetto-sim` (spawned by tests).
    #[command(hide = true)]
    AffettoSim(skillmem_edge::affetto_sim::SimArgs),
    /// Benchmarks that need processes.
    #[command(subcommand)]
    Bench(Bench),
    /// The raw zenoh pong side of `bench hop`.
    #[command(hide = true)]
    BenchPong {
        /// Port to listen on.
        #[arg(long)]
        listen: u16,
        /// Port to connect to.
        #[arg(long)]
        connect: u16,
    },
}

#[derive(Subcommand)]
enum MemoryCommand {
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

#[derive(Subcommand)]
enum Bench {
    /// θ hop learner → edge beside a raw zenoh ping-pong (one-way = RTT/2,
    /// back to back and at 100 Hz, p50/p99).
    Hop {
        /// Round trips back to back (100 Hz: at most 500).
        #[arg(long, default_value_t = 5000)]
        count: usize,
        /// First port on 127.0.0.1.
        #[arg(long, default_value_t = 7470)]
        port: u16,
    },
    /// Period error of a 1 kHz realtime edge loop while the learner trains
    /// (with a second, max-pacing edge loading the machine).
    Rt {
        /// Seconds to run.
        #[arg(long, default_value_t = 30)]
        seconds: u64,
        /// First port on 127.0.0.1.
        #[arg(long, default_value_t = 7480)]
        port: u16,
        /// Max-pacing edges training beside it (a saturating load).
        #[arg(long, default_value_t = 0)]
        load_edges: usize,
        /// Flood every key with a hostile peer's forgeries and garbage, back
        /// to back, and forge reports for every command (issue 10).
        #[arg(long)]
        flood: bool,
    },
}

#[derive(clap::Args, Clone)]
struct ServiceArgs {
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
fn default_zenoh() -> ZenohConfig {
    let mut z = ZenohConfig::loopback(0, &[]);
    z.listen = vec!["tcp/127.0.0.1:7447".to_string()];
    z
}

/// The flags of a bootstrapping experiment (fig7).
#[derive(clap::Args, Clone)]
struct BootstrapArgs {
    /// Plant model (fig7: arm2; fig9: affetto).
    #[arg(long)]
    plant: Option<PlantKind>,
    /// arm2: what the PID's D term differentiates (measurement or error)
    /// [default: measurement].
    #[arg(long)]
    derivative: Option<skillmem_edge::cli::DerivativeArg>,
    /// Repetitions (each with its own seed for task order and hidden
    /// weights) [default: 10, the paper's; 2 with --quick].
    #[arg(long)]
    reps: Option<usize>,
    /// Training samples consolidated per repetition [default: the paper's,
    /// fig7 15, fig9 30; with --quick 10 and 6].
    #[arg(long)]
    samples: Option<usize>,
    /// Master seed (11: never used to choose a setting).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// A small run (tests, CI, a first look): fewer repetitions and samples.
    #[arg(long)]
    quick: bool,
    /// Output directory [default: out/<figure>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// ILC stop tolerance, absolute joint MSE in the skill's unit (default: the skill's).
    #[arg(long)]
    tolerance: Option<f64>,
    /// The ILC update law: pd (the paper's eq. 3) or lifted [default: the skill's, pd].
    #[arg(long)]
    law: Option<commands::ilc::LawArg>,
    /// The stop rule's stall rule: stop after this many rollouts without
    /// --min-gain progress of the best MSE [default: the skill's, 2].
    #[arg(long)]
    patience: Option<usize>,
    /// The stall rule's relative progress that counts [default: the skill's, 0.03].
    #[arg(long)]
    min_gain: Option<f64>,
    /// The paper's memory: every task axis scaled linearly into [−1, 1],
    /// H = 50, λ = 1e-3, no lead (Affetto's default takes ln T and 1/T as
    /// inputs, λ = 1, a lead of 333 ms).
    #[arg(long)]
    linear_input: bool,
    /// fig9: the duration's memory input, linear, log or log-reciprocal (ln T
    /// and 1/T, two inputs) [default: the skill's, log-reciprocal]; after --linear-input.
    #[arg(long)]
    duration_input: Option<skillmem_shared::task::AxisScale>,
    /// The memory's hidden units H [default: the skill's].
    #[arg(long)]
    hidden: Option<usize>,
    /// The memory's ridge λ [default: the skill's].
    #[arg(long)]
    ridge: Option<f64>,
    /// The memory's lead, ms: θ kept in the reference's time, delayed by it
    /// (0: none, θ as played, the paper's) [default: the skill's, Affetto
    /// 333, arm2 0].
    #[arg(long, value_name = "MS")]
    lead_ms: Option<f64>,
    /// Scales the skill's ILC gains k_P, k_D (training and oracle) [default: 1].
    #[arg(long)]
    ilc_gain_scale: Option<f64>,
    /// The stop rule's floor rule: stop a training task once its best MSE is
    /// within (1 + M) × the least MSE ILC reached on its 3 nearest
    /// consolidated tasks [default: the skill's, arm2 0.25, Affetto 0.5].
    #[arg(long, value_name = "M")]
    floor_margin: Option<f64>,
    /// The stop rule before issue 15: 3 rollouts without 1 % progress, no
    /// floor rule (the skills' default is 2 without 3 % and a floor margin:
    /// arm2 0.25, Affetto 0.5);
    /// --patience, --min-gain and --floor-margin apply after it.
    #[arg(long)]
    legacy_stop: bool,
    /// fig9: the simulated Affetto's pneumatics, flow or smooth [default: flow].
    #[arg(long)]
    model: Option<skillmem_robots::plant::affetto::AffettoModel>,
    /// Edge processes to run the rollouts on (0: in this process).
    #[arg(long, default_value_t = 0)]
    edges: usize,
    /// Learner port on 127.0.0.1 when --edges > 0; the edges use the next ones.
    #[arg(long, default_value_t = 7460)]
    port: u16,
    /// Edge program (e.g. target/release/skillmem-edge); default: this binary's edge-worker.
    #[arg(long)]
    edge_bin: Option<PathBuf>,
    /// Record every rollout and task into DIR/<figure>.mcap (JSON messages with schemas).
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Experiment {
    /// How hard a plant is on its skill's test set: feedback-only MSE,
    /// rollout-to-rollout scatter (repeat_mse), oscillation, probe delay.
    ///
    /// Writes DIR/plant.csv (shape,duration_s,pidf_mse,repeat_mse) and DIR/plant.md.
    Plant(commands::plant::PlantArgs),
    /// The memory's representation by cross-validation on converged samples
    /// of tuning seeds.
    ///
    /// Writes DIR/memory.csv, DIR/memory.md and the cache DIR/dataset.json.
    Memory(commands::memory::MemoryArgs),
    /// ILC alone on one task from zero feed-forward: the MSE of every
    /// rollout, with the skill's stop rule or for exactly --rollouts.
    ///
    /// Writes DIR/ilc.csv (rollout,mse,ratio_to_first) and DIR/ilc.md.
    Ilc(commands::ilc::IlcArgs),
    /// Fig. 7: test error with θ = PS(τ) and ILC rollouts per training task,
    /// as samples are consolidated into the skill memory.
    ///
    /// Writes DIR/fig7.csv (rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse),
    /// DIR/fig7_tasks.csv and DIR/fig7.md.
    Fig7(BootstrapArgs),
    /// Fig. 9: the same protocol on the simulated Affetto arm (6 joints,
    /// PIDF, τ = shape × duration; MSE in %² of the joint ranges).
    ///
    /// Writes DIR/fig9.csv (rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse),
    /// DIR/fig9_tasks.csv (with the delay used per task) and DIR/fig9.md.
    Fig9(BootstrapArgs),
    /// Every figure (fig5, fig6, fig7, fig8b, fig8ck, fig9) at the paper's
    /// protocol into DIR/<figure>/, and DIR/index.md linking them.
    Paper {
        /// Small sizes: a smoke run of every figure (about 10 s here in a dev build).
        #[arg(long)]
        quick: bool,
        /// Output directory.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
    /// Fig. 5c–k: the arm2 tip's path on shapes #1, #50, #100 at one load:
    /// target, zero feed-forward, and PS(τ) after 2 and after 10 samples.
    ///
    /// Writes DIR/fig5.csv (shape,samples,kind,t,x,y; x, y in m) and DIR/fig5.md.
    Fig5 {
        /// Plant model (arm2).
        #[arg(long)]
        plant: Option<PlantKind>,
        /// Tip load, kg (0–2).
        #[arg(long, default_value_t = 1.0)]
        load: f64,
        /// Seed of the memory and of the training tasks (11: not used to choose any setting).
        #[arg(long, default_value_t = 11)]
        seed: u64,
        /// What the PID's D term differentiates (measurement or error) [default: measurement].
        #[arg(long)]
        derivative: Option<skillmem_edge::cli::DerivativeArg>,
        /// Output directory.
        #[arg(long, default_value = "out/fig5")]
        out: PathBuf,
        /// Accepted for symmetry: the figure is small already (10 samples).
        #[arg(long)]
        quick: bool,
    },
    /// Fig. 6: ILC-optimised feed-forward for shapes #1, #50, #100 at one
    /// load, each played on all 100 shapes, beside zero feed-forward.
    ///
    /// Writes DIR/fig6.csv (optimized_for,shape,mse; optimized_for = none
    /// for zero feed-forward) and DIR/fig6.md.
    Fig6 {
        /// Plant model (arm2).
        #[arg(long)]
        plant: Option<PlantKind>,
        /// Tip load, kg (0–2).
        #[arg(long, default_value_t = 1.0)]
        load: f64,
        /// What the PID's D term differentiates (measurement or error) [default: measurement].
        #[arg(long)]
        derivative: Option<skillmem_edge::cli::DerivativeArg>,
        /// Accepted for symmetry: the figure is small already.
        #[arg(long)]
        quick: bool,
        /// Output directory.
        #[arg(long, default_value = "out/fig6")]
        out: PathBuf,
    },
    /// Fig. 8c–k: Affetto's hand path on shapes #1, #50, #100: target, zero
    /// feed-forward, and PS(τ) after 2 and after 20 samples.
    ///
    /// Writes DIR/fig8ck.csv (shape,samples,kind,t,x,y,z; m) and DIR/fig8ck.md.
    Fig8ck {
        /// Plant model (affetto).
        #[arg(long)]
        plant: Option<PlantKind>,
        /// Motion duration T of the shown tasks, s (1.6–26.6).
        #[arg(long, default_value_t = 5.0)]
        duration: f64,
        /// Seed of the memory and of the training tasks (11: not used to choose any setting).
        #[arg(long, default_value_t = 11)]
        seed: u64,
        /// Output directory.
        #[arg(long, default_value = "out/fig8ck")]
        out: PathBuf,
        /// Accepted for symmetry: the figure is small already (20 samples).
        #[arg(long)]
        quick: bool,
    },
    /// Fig. 8b: ILC alone on one Affetto task for every Gaussian window ×
    /// gain factor of a grid (k_P = factor × 8 kPa/%).
    ///
    /// Writes DIR/fig8b.csv (window,gain_factor,final_mse,rollouts,diverged)
    /// and DIR/fig8b.md.
    Fig8b {
        /// Plant model (affetto).
        #[arg(long)]
        plant: Option<PlantKind>,
        /// Shape index #1..#100.
        #[arg(long, default_value_t = 50)]
        shape: usize,
        /// Motion duration T, s (1.6–26.6).
        #[arg(long, default_value_t = 5.0)]
        duration: f64,
        /// Gaussian windows, control steps (comma-separated) [default: 5,10,20,40,80; --quick 10,20].
        #[arg(long, value_delimiter = ',')]
        windows: Vec<usize>,
        /// Gain factors (comma-separated) [default: 0.25,0.5,0.75,1,1.5,2; --quick 0.75,1.5].
        #[arg(long, value_delimiter = ',')]
        factors: Vec<f64>,
        /// Output directory.
        #[arg(long, default_value = "out/fig8b")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// A 2 × 2 grid instead of 5 × 6.
        #[arg(long)]
        quick: bool,
        /// The simulated arm's pneumatics, flow or smooth [default: flow].
        #[arg(long)]
        model: Option<skillmem_robots::plant::affetto::AffettoModel>,
    },
}

fn init_log() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .try_init();
}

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

/// `count` per 10,000 of `ticks`.
fn per_10k(count: u64, ticks: u64) -> f64 {
    count as f64 * 1e4 / ticks.max(1) as f64
}

fn main() -> anyhow::Result<()> {
    init_log();
    dispatch(Cli::parse().command)
}

/// The figures `experiment paper` runs, in order (the name is also the file
/// stem), with their arguments; the defaults are the paper's protocol, and
/// `paper --quick` passes `--quick` on.
const PAPER: [(&str, &[&str]); 6] = [
    ("fig5", &["--plant", "arm2"]),
    ("fig6", &["--plant", "arm2"]),
    ("fig7", &["--plant", "arm2"]),
    ("fig8b", &["--plant", "affetto", "--shape", "50"]),
    ("fig8ck", &["--plant", "affetto"]),
    ("fig9", &["--plant", "affetto"]),
];

/// `experiment paper`: every figure into `out`, and an index.
fn paper(out: &std::path::Path, quick: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let start = Instant::now();
    let mut index = String::from("# The paper's figures, reproduced by skillmem\n\n");
    index.push_str(if quick {
        "Quick sizes (`--quick`): smoke runs, not the paper's protocol.\n\n"
    } else {
        "At the paper's protocol (10 repetitions of the bootstrapping figures, held-out seed 11).\n\n"
    });
    for (i, (name, given)) in PAPER.iter().enumerate() {
        let (dir, stem) = (out.join(name), name);
        let mut given = given.to_vec();
        if quick {
            given.push("--quick");
        }
        let mut args = vec!["skillmem-learner", "experiment", name];
        args.extend_from_slice(&given);
        let dir_text = dir.display().to_string();
        args.extend(["--out", dir_text.as_str()]);
        eprintln!(
            "paper: [{}/{}] {name} ({:.0} s so far)",
            i + 1,
            PAPER.len(),
            start.elapsed().as_secs_f64()
        );
        let cli = Cli::try_parse_from(&args).with_context(|| format!("arguments of {name}"))?;
        dispatch(cli.command).with_context(|| format!("experiment {name}"))?;
        let summary = std::fs::read_to_string(dir.join(format!("{stem}.md"))).unwrap_or_default();
        let title = summary
            .lines()
            .next()
            .unwrap_or(name)
            .trim_start_matches("# ");
        index.push_str(&format!(
            "## {title}\n\n`skillmem-learner experiment {name} {}` — [numbers]({name}/{stem}.md), `{name}/{stem}.csv`, [SVG]({name}/{stem}.svg)\n\n",
            given.join(" ")
        ));
        if dir.join(format!("{stem}.png")).is_file() {
            index.push_str(&format!("![{title}]({name}/{stem}.png)\n\n"));
        }
    }
    index.push_str(&format!(
        "\nAll of it in {:.0} s.\n",
        start.elapsed().as_secs_f64()
    ));
    std::fs::write(out.join("index.md"), index).context("cannot write index.md")?;
    eprintln!("wrote {}", out.join("index.md").display());
    Ok(())
}

fn dispatch(command: Command) -> anyhow::Result<()> {
    match command {
        Command::EdgeWorker(args) => skillmem_edge::cli::run_edge(args),
        Command::AffettoSim(args) => skillmem_edge::affetto_sim::run(&args),
        Command::BenchPong { listen, connect } => bench::pong(listen, connect),
        Command::Bench(Bench::Hop { count, port }) => {
            let rows = bench::hop(port, count)?;
            println!("| rate | raw zenoh one-way p50 / p99 (µs) | θ hop p50 / p99 (µs) | θ hop p50 / raw p50 |");
            println!("|---|---|---|---|");
            for r in rows {
                println!(
                    "| {} | {:.1} / {:.1} | {:.1} / {:.1} | {:.2} |",
                    r.rate,
                    r.raw.p50_us,
                    r.raw.p99_us,
                    r.theta.p50_us,
                    r.theta.p99_us,
                    r.theta.p50_us / r.raw.p50_us
                );
            }
            Ok(())
        }
        Command::Bench(Bench::Rt {
            seconds,
            port,
            load_edges,
            flood,
        }) => {
            let r = bench::rt(port, seconds, load_edges, flood)?;
            let t = r.status.timing;
            println!(
                "realtime edge over {:.1} s while training ({} rollouts in all): {} ticks, {} overruns ({:.2} per 10,000), period error p50 {} µs, p99 {} µs, max {} µs; tick p50 {} µs, p99 {} µs; scheduling: {}",
                r.seconds,
                r.rollouts,
                t.ticks,
                t.overruns,
                per_10k(t.overruns, t.ticks),
                t.period_error_p50_us,
                t.period_error_p99_us,
                t.period_error_max_us,
                t.tick_p50_us,
                t.tick_p99_us,
                r.status.scheduling
            );
            let b = &r.baseline;
            println!(
                "bare sleeper beside it (same period, no work; {}): {} wake-ups, {} missed the next deadline ({:.2} per 10,000), latest {} µs",
                b.scheduling,
                b.ticks,
                b.late,
                per_10k(b.late, b.ticks),
                b.max_late_us
            );
            match r.steal_ms {
                Some(ms) => println!(
                    "steal time on CPU {} during the run: {ms} ms (the hypervisor ran something else; 10 ms resolution)",
                    r.cpu
                ),
                None => println!("steal time on CPU {}: not reported by this kernel", r.cpu),
            }
            if flood {
                println!(
                    "hostile flood: {} volleys ({:.1} per s); the realtime edge refused {:?} and holds model version {} (the learner's: {}), {} faults; the learner refused {:?}",
                    r.volleys,
                    r.volleys as f64 / r.seconds,
                    r.status.rejected,
                    r.status.model_version,
                    r.learner_version,
                    r.status.faults,
                    r.learner_rejected
                );
            }
            Ok(())
        }
        Command::Demo {
            samples,
            edges,
            seed,
            out,
            port,
            edge_bin,
            record,
        } => {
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
        Command::Serve(args) => {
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
        Command::Train {
            service: args,
            samples,
            seed,
            min_edges,
            wait_s,
            keep_serving,
            record,
        } => {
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
        Command::Memory(m) => memory_command(m),
        Command::Experiment(Experiment::Paper { quick, out }) => paper(&out, quick),
        Command::Experiment(Experiment::Plant(args)) => args.run(),
        Command::Experiment(Experiment::Memory(args)) => args.run(),
        Command::Experiment(Experiment::Ilc(args)) => args.run(),
        Command::Experiment(Experiment::Fig7(args)) => run_bootstrap(&FIG7, args),
        Command::Experiment(Experiment::Fig9(args)) => run_bootstrap(&FIG9, args),
        Command::Experiment(Experiment::Fig5 {
            plant,
            load,
            seed,
            derivative,
            out,
            quick: _,
        }) => {
            check_plant("fig5", PlantKind::Arm2, plant)?;
            check_load(load)?;
            let robot = skillmem_robots::robot::arm2::Arm2Robot {
                derivative: derivative.map_or_else(Default::default, Into::into),
                ..Default::default()
            };
            let panels = skillmem_lab::experiment::fig5::run(robot, load, seed)?;
            let summary = skillmem_lab::experiment::fig5::write(&panels, load, seed, &out)?;
            println!("{summary}");
            eprintln!("wrote {}", out.join("fig5.csv").display());
            Ok(())
        }
        Command::Experiment(Experiment::Fig8ck {
            plant,
            duration,
            seed,
            out,
            quick: _,
        }) => {
            check_plant("fig8ck", PlantKind::Affetto, plant)?;
            anyhow::ensure!(
                (1.6..=26.6).contains(&duration),
                "--duration {duration} s is outside 1.6–26.6 s"
            );
            let panels = skillmem_lab::experiment::fig8ck::run(duration, seed)?;
            let summary = skillmem_lab::experiment::fig8ck::write(&panels, duration, seed, &out)?;
            println!("{summary}");
            eprintln!("wrote {}", out.join("fig8ck.csv").display());
            Ok(())
        }
        Command::Experiment(Experiment::Fig6 {
            plant,
            load,
            derivative,
            out,
            quick: _,
        }) => {
            check_plant("fig6", PlantKind::Arm2, plant)?;
            check_load(load)?;
            let mut settings = PlantSettings::default();
            if let Some(d) = derivative {
                settings.derivative = d.into();
            }
            let start = Instant::now();
            eprintln!("fig6: ILC on shapes #1, #50, #100 at {load} kg, each played on 100 shapes");
            let result = skillmem_lab::experiment::fig6::run(load, &settings)?;
            let summary = skillmem_lab::experiment::fig6::write(&result, &out)?;
            println!("{summary}");
            eprintln!(
                "wrote {} in {:.1} s",
                out.join("fig6.csv").display(),
                start.elapsed().as_secs_f64()
            );
            Ok(())
        }
        Command::Experiment(Experiment::Fig8b {
            plant,
            shape,
            duration,
            windows,
            factors,
            out,
            threads,
            quick,
            model,
        }) => {
            check_plant("fig8b", PlantKind::Affetto, plant)?;
            let windows = given_or(windows, quick, &[5, 10, 20, 40, 80], &[10, 20]);
            let factors = given_or(
                factors,
                quick,
                &[0.25, 0.5, 0.75, 1.0, 1.5, 2.0],
                &[0.75, 1.5],
            );
            anyhow::ensure!(
                (1..=100).contains(&shape),
                "--shape must be 1..100, not {shape}"
            );
            let config = fig8b::Fig8bConfig {
                task: Task(vec![(shape - 1) as f64 / 99.0, duration]),
                windows,
                factors,
                model: model.unwrap_or_default(),
            };
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
            let start = Instant::now();
            let total = config.windows.len() * config.factors.len();
            eprintln!("fig8b: {total} cells on {threads} threads");
            let done = std::sync::atomic::AtomicUsize::new(0);
            let (delay, cells) = fig8b::run(&config, threads, &|c| {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                eprintln!(
                    "  [{n}/{total}] window {}, factor {}: {:.4} × PIDF-only in {} rollouts{} ({:.1} s)",
                    c.window,
                    c.factor,
                    c.final_mse / c.zero_mse,
                    c.rollouts,
                    if c.diverged { ", diverged" } else { "" },
                    start.elapsed().as_secs_f64()
                );
            })?;
            let summary = fig8b::write(&config, delay, &cells, &out)?;
            println!("{summary}");
            eprintln!("wrote {}", out.join("fig8b.csv").display());
            Ok(())
        }
    }
}

/// A figure's `--plant`, when given, must be the plant of its skill.
fn check_plant(figure: &str, want: PlantKind, given: Option<PlantKind>) -> anyhow::Result<()> {
    match given {
        Some(p) if p != want => anyhow::bail!(
            "{figure} is the {} skill's figure; --plant {p} is not its plant ({want})",
            want.default_skill()
        ),
        _ => Ok(()),
    }
}

/// arm2's `--load`, 0–2 kg.
/// `memory inspect|export|import`.
fn memory_command(command: MemoryCommand) -> anyhow::Result<()> {
    use skillmem_lab::store::{self, export};
    match command {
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

/// A list flag's values, else its default at full or `--quick` size.
fn given_or<T: Clone>(given: Vec<T>, quick: bool, full: &[T], small: &[T]) -> Vec<T> {
    match (given.is_empty(), quick) {
        (false, _) => given,
        (true, true) => small.to_vec(),
        (true, false) => full.to_vec(),
    }
}

fn check_load(load: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        (0.0..=2.0).contains(&load),
        "--load {load} kg is outside 0–2 kg"
    );
    Ok(())
}

/// A progress bar with ETA on stderr (plain lines when it is not a terminal).
fn task_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {what}, ETA {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

/// Runs a bootstrapping figure in process or over spawned edges and writes its reports.
fn run_bootstrap(figure: &Figure, args: BootstrapArgs) -> anyhow::Result<()> {
    let BootstrapArgs {
        plant,
        derivative,
        reps,
        samples,
        seed,
        quick,
        out,
        threads,
        tolerance,
        law,
        patience,
        min_gain,
        linear_input,
        duration_input,
        hidden,
        ridge,
        lead_ms,
        ilc_gain_scale,
        floor_margin,
        legacy_stop,
        model,
        edges,
        port,
        edge_bin,
        record,
    } = args;
    let skill = figure.skill;
    check_plant(figure.name, skill.plant, plant)?;
    let (reps, samples) = if quick {
        (
            reps.unwrap_or(figure.quick.0),
            samples.unwrap_or(figure.quick.1),
        )
    } else {
        (reps.unwrap_or(10), samples.unwrap_or(figure.samples))
    };
    anyhow::ensure!(reps > 0, "--reps must be at least 1");
    if let Some(f) = ilc_gain_scale {
        anyhow::ensure!(
            f > 0.0 && f.is_finite(),
            "--ilc-gain-scale must be positive, not {f}"
        );
    }
    if let Some(m) = floor_margin {
        anyhow::ensure!(
            m >= 0.0 && m.is_finite(),
            "--floor-margin must be ≥ 0, not {m}"
        );
    }
    if let Some(ms) = lead_ms {
        anyhow::ensure!(
            (0.0..=skillmem_shared::model_check::MAX_LEAD_S * 1e3).contains(&ms),
            "--lead-ms must lie in 0..={} ms, not {ms}",
            skillmem_shared::model_check::MAX_LEAD_S * 1e3
        );
    }
    anyhow::ensure!(
        derivative.is_none() || skill.plant == PlantKind::Arm2,
        "--derivative sets arm2's PID; {} runs on {}",
        figure.name,
        skill.plant
    );
    let recorder = match &record {
        Some(dir) => Some(skillmem_lab::record::Recorder::create(
            &dir.join(format!("{}.mcap", figure.name)),
            skill.name,
        )?),
        None => None,
    };
    anyhow::ensure!(
        model.is_none() || skill.plant == PlantKind::Affetto,
        "--model is the simulated Affetto's; {} runs on {}",
        figure.name,
        skill.plant
    );
    let mut settings = PlantSettings::default();
    if let Some(d) = derivative {
        settings.derivative = d.into();
    }
    if let Some(m) = model {
        anyhow::ensure!(
            edges == 0,
            "--model runs in this process; spawned edges (--edges) run their own default plant"
        );
        settings.affetto_model = m;
    }
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(figure.name));
    let threads = threads
        .unwrap_or_else(|| {
            if edges > 0 {
                edges
            } else {
                std::thread::available_parallelism().map_or(1, usize::from)
            }
        })
        .min(reps);
    let config = bootstrap::BootstrapConfig {
        reps,
        samples,
        seed,
        tolerance_mse: tolerance,
        law: law.map(commands::ilc::LawArg::law),
        stall: match (patience, min_gain) {
            (None, None) => None,
            (p, g) => {
                let spec = (skill.spec)(0).ilc.stop;
                Some((p.unwrap_or(spec.patience), g.unwrap_or(spec.min_gain)))
            }
        },
        linear_input,
        duration_scale: duration_input,
        hidden,
        ridge,
        lead_s: lead_ms.map(|ms| ms / 1e3),
        ilc_gain_scale,
        floor_margin,
        legacy_stop,
    };
    let start = Instant::now();
    eprintln!(
        "{}: {reps} repetitions × {samples} samples on {threads} threads, {edges} edge processes",
        figure.name
    );
    // With edges: a learner node, K edge processes, a pool of idle edges.
    let remote = if edges > 0 {
        let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[]))?);
        let link = EdgeLink::new(node, NodeId::new(skill.name)?, Duration::from_secs(60))?;
        let program = match edge_bin.clone() {
            Some(p) => EdgeProgram::skillmem_edge(p),
            None => EdgeProgram::this_executable()?,
        }
        .with_plant(skill.plant);
        let program = match derivative {
            Some(d) => {
                let name = d
                    .to_possible_value()
                    .map_or_else(|| "measurement".to_string(), |v| v.get_name().to_string());
                program.with_args(&["--derivative", &name])
            }
            None => program,
        };
        let procs = EdgeProcesses::spawn(&program, "edge-", edges, port + 1, port, "max")?;
        let live = link.wait_for_edges(edges, Duration::from_secs(60));
        anyhow::ensure!(
            live.len() >= edges,
            "only {} of {edges} edges came up",
            live.len()
        );
        Some((link, EdgePool::new(live), procs))
    } else {
        None
    };
    let dmp = (skill.spec)(0).dmp;
    let factory: Box<RunnerFactory<'_>> = match &remote {
        Some((link, pool, _)) => Box::new(move || {
            Box::new(PooledRunner {
                link: link.clone(),
                pool: pool.clone(),
                dmp: dmp.clone(),
            })
        }),
        None => bootstrap::in_process(figure, &settings),
    };
    // The oracle: cached in the output folder for these settings.
    // The key names every setting the oracle runs with: the skill's whole
    // oracle spec (law, gains, window, DMP, delay method, probe), the plant's
    // model and PID law, the edges and this build's version.
    let oracle_key = format!(
        "{} oracle v2, {} replays ({}): {:?}; Affetto model {:?}, derivative {:?}, {edges} edges{}",
        figure.name,
        bootstrap::ORACLE_REPLAYS,
        env!("CARGO_PKG_VERSION"),
        bootstrap::oracle_spec(figure, config.law, config.ilc_gain_scale),
        settings.affetto_model,
        settings.derivative,
        edge_bin
            .as_ref()
            .map_or(String::new(), |p| format!(" ({})", p.display())),
    );
    let oracle = bootstrap::oracle_cached(
        figure,
        &config,
        &(skill.test_set)(),
        factory.as_ref(),
        &out.join("oracle.json"),
        &oracle_key,
        &|m| eprintln!("{}: {m}", figure.name),
    )?;
    let bar = task_bar((reps * samples) as u64, "training tasks");
    let result = bootstrap::run_with(
        figure,
        &config,
        threads,
        factory.as_ref(),
        &|r| {
            let rollouts: usize = r.tasks.iter().map(|t| t.rollouts).sum();
            // `suspend` prints whether or not the bar is shown (a hidden
            // bar's `println` prints nothing).
            bar.suspend(|| {
                eprintln!(
                    "  rep {} done after {:.1} s: {} ILC rollouts, final test_mse {:.3e}",
                    r.rep,
                    start.elapsed().as_secs_f64(),
                    rollouts,
                    r.test_mse.last().copied().unwrap_or(f64::NAN)
                );
            });
        },
        &|| bar.inc(1),
        bootstrap::RunWith {
            recorder: recorder.as_ref(),
            oracle: Some(oracle),
        },
    )?;
    bar.finish_and_clear();
    if let Some(r) = recorder {
        r.finish_and_report()?;
    }
    let summary = bootstrap::write(&result, &out)?;
    println!("{summary}");
    eprintln!(
        "wrote {} in {:.1} s",
        out.join(format!("{}.csv", figure.name)).display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
