//! `skillmem-learner`: the learning side (ILC, skill memory, experiments).
//! The command tree and its dispatch; each command is a module of
//! [`commands`].
//!
//! * `demo` — a learner and two simulated edges over loopback zenoh;
//! * `serve` / `train` — the learner service, without or with a training
//!   session;
//! * `experiment …` — the paper's figures, the plant, memory and ILC studies;
//! * `memory inspect|export|import` — a durable memory directory;
//! * `bench hop|rt` — benchmarks that need processes;
//! * `view` — a live Foxglove view of a running system (feature `view`);
//! * `edge-worker`, `affetto-sim`, `bench-pong` (hidden) — the edge's `run`
//!   and simulator, so that this binary can spawn simulated edges.

mod commands;

use clap::{Parser, Subcommand};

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
    Demo(commands::demo::DemoArgs),
    /// The learner service without a session: the skill memory, model
    /// versions to edges, the predict and status queryables. With
    /// `--memory DIR`, the memory DIR holds, with the settings it was made
    /// with. Stops on Ctrl-C.
    Serve(commands::service::ServiceArgs),
    /// The learner service with a training session over the live edges:
    /// each idle edge learns its own random task; one shared memory.
    Train(commands::service::TrainArgs),
    /// Run one of the paper's experiments and write CSV and a markdown summary.
    #[command(subcommand)]
    Experiment(commands::experiment::Experiment),
    /// The durable skill memory of `--memory DIR`: inspect, export, import.
    #[command(subcommand)]
    Memory(commands::memory_dir::MemoryCommand),
    /// The edge's `run` (spawned by demo, experiments and tests).
    #[command(hide = true)]
    EdgeWorker(skillmem_edge::cli::RunArgs),
    /// The edge's `affetto-sim` (spawned by tests).
    #[command(hide = true)]
    AffettoSim(skillmem_edge::affetto_sim::SimArgs),
    /// Benchmarks that need processes.
    #[command(subcommand)]
    Bench(commands::bench::Bench),
    /// A live view of a running system for Foxglove or Lichtblick: its
    /// rollouts, the learner's progress, model versions and the edges'
    /// status and loop timing, on a Foxglove WebSocket server (the
    /// recordings' channels). Built with `--features view`.
    View(commands::view::ViewArgs),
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

fn init_log() {
    let _ = tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .try_init();
}

fn main() -> anyhow::Result<()> {
    init_log();
    Cli::parse().command.run()
}

impl Command {
    fn run(self) -> anyhow::Result<()> {
        match self {
            Command::Demo(args) => args.run(),
            Command::Serve(args) => args.run(),
            Command::Train(args) => args.run(),
            Command::Memory(command) => command.run(),
            Command::EdgeWorker(args) => skillmem_edge::cli::run_edge(args),
            Command::AffettoSim(args) => skillmem_edge::affetto_sim::run(&args),
            Command::Bench(bench) => bench.run(),
            Command::View(args) => args.run(),
            Command::BenchPong { listen, connect } => commands::bench::pong(listen, connect),
            Command::Experiment(e) => e.run(),
        }
    }
}
