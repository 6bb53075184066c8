//! The edge's `run` command line, shared by `skillmem-edge run` and the
//! learner's `skillmem-learner edge-worker` (which spawns simulated edges for
//! demos, experiments and tests with nothing but the learner built).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use clap::{Args, ValueEnum};
use skillmem_shared::msg::NodeId;
use skillmem_transport::ZenohConfig;

use crate::config::{EdgeConfig, PlantConfig, PlantKind, RealtimeConfig};
use crate::rt::pacing::Pacing;

/// Pacing on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum PacingArg {
    /// Wall clock, one tick per feedback period of the robot (robots).
    Realtime,
    /// As fast as the CPU allows (simulated plants).
    Max,
}

/// The arm2 PID's D term on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum DerivativeArg {
    /// The drive's measured velocity: `−k_D q̇_a`.
    Measurement,
    /// The error's rate: `k_D (q̃̇ − q̇_a)`.
    Error,
}

impl From<DerivativeArg> for skillmem_robots::control::pid::Derivative {
    fn from(d: DerivativeArg) -> Self {
        match d {
            DerivativeArg::Measurement => Self::Measurement,
            DerivativeArg::Error => Self::Error,
        }
    }
}

/// Arguments of `run`.
#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    /// Edge configuration file (TOML, see deploy/edge.toml); flags override it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Edge name (A–Z a–z 0–9 _ . -) [default: edge-1].
    #[arg(long)]
    pub id: Option<NodeId>,
    /// Plant: arm2, affetto (simulated) or affetto-udp (the robot's UDP protocol) [default: arm2, or the file's].
    #[arg(long)]
    pub plant: Option<PlantKind>,
    /// Skill name [default: the plant's].
    #[arg(long)]
    pub skill: Option<NodeId>,
    /// Pacing [default: the file's, else realtime for affetto-udp and max for simulated plants].
    #[arg(long, value_enum)]
    pub pacing: Option<PacingArg>,
    /// arm2: what the PID's D term differentiates, measurement (the drive's
    /// velocity) or error (q̃̇ − q̇_a) [default: measurement, or the file's].
    #[arg(long)]
    pub derivative: Option<DerivativeArg>,
    /// affetto: the simulated arm's pneumatics, flow or smooth; affetto-udp:
    /// whose PIDF gains the edge runs (a file's pidf table still sets them)
    /// [default: flow, or the file's].
    #[arg(long)]
    pub affetto_model: Option<skillmem_robots::plant::affetto::AffettoModel>,
    /// affetto-udp: the robot's address [default: 127.0.0.1:50010, or the file's].
    #[arg(long)]
    pub robot: Option<std::net::SocketAddr>,
    /// affetto-udp: this edge's address for sensor packets [default: 127.0.0.1:50000].
    #[arg(long)]
    pub robot_listen: Option<std::net::SocketAddr>,
    /// affetto-udp: sensor silence that sends the valves to the safe state, ms [default: 200].
    #[arg(long)]
    pub sensor_timeout_ms: Option<u32>,
    /// affetto-udp: the only address sensor packets are taken from; port 0:
    /// any port of that host [default: the robot's address].
    #[arg(long)]
    pub sensor_from: Option<std::net::SocketAddr>,
    /// zenoh endpoint to listen on (repeatable) [default: tcp/127.0.0.1:7451].
    #[arg(long)]
    pub listen: Vec<String>,
    /// zenoh endpoint to connect to (repeatable) [default: tcp/127.0.0.1:7447].
    #[arg(long)]
    pub connect: Vec<String>,
}

impl RunArgs {
    /// The configuration: the file (or the embedded default) with the flags applied.
    pub fn resolve(self) -> anyhow::Result<EdgeConfig> {
        let mut cfg = match &self.config {
            Some(path) => EdgeConfig::load(path)?,
            None => EdgeConfig {
                id: NodeId::new("edge-1")?,
                skill: NodeId::new("arm2")?,
                plant: PlantConfig::default(),
                pacing: Pacing::Max,
                realtime: RealtimeConfig::default(),
                zenoh: ZenohConfig::loopback(7451, &[7447]),
            },
        };
        if let Some(id) = self.id {
            cfg.id = id;
        }
        // --plant of another kind than the file's starts from that kind's
        // defaults; the plant's own flags then apply over them.
        if let Some(kind) = self.plant.filter(|k| *k != cfg.plant.kind()) {
            if self.skill.is_none() && cfg.skill.as_str() == cfg.plant.kind().default_skill() {
                cfg.skill = NodeId::new(kind.default_skill())?;
            }
            if self.config.is_some() {
                tracing::warn!(
                    "--plant {kind} replaces the file's [plant] (kind = \"{}\") with {kind}'s defaults",
                    cfg.plant.kind()
                );
            }
            cfg.plant = PlantConfig::of(kind);
        }
        if let Some(skill) = self.skill {
            cfg.skill = skill;
        }
        let kind = cfg.plant.kind();
        if let Some(d) = self.derivative {
            match &mut cfg.plant {
                PlantConfig::Arm2(c) => c.derivative = d.into(),
                _ => anyhow::bail!("--derivative sets arm2's PID; this edge's plant is {kind}"),
            }
        }
        if let Some(m) = self.affetto_model {
            match cfg.plant.affetto_arm_mut() {
                Some(arm) => arm.model = m,
                None => anyhow::bail!("--affetto-model is Affetto's; this edge's plant is {kind}"),
            }
        }
        let udp_flags = self.robot.is_some()
            || self.robot_listen.is_some()
            || self.sensor_timeout_ms.is_some()
            || self.sensor_from.is_some();
        match &mut cfg.plant {
            PlantConfig::AffettoUdp(c) => {
                let udp = &mut c.udp;
                if let Some(a) = self.robot {
                    udp.robot = a;
                }
                if let Some(a) = self.robot_listen {
                    udp.listen = a;
                }
                if let Some(ms) = self.sensor_timeout_ms {
                    udp.sensor_timeout_ms = ms;
                }
                if let Some(a) = self.sensor_from {
                    udp.sensor_from = Some(a);
                }
            }
            _ if udp_flags => anyhow::bail!(
                "--robot, --robot-listen, --sensor-timeout-ms and --sensor-from are affetto-udp's; this edge's plant is {kind}"
            ),
            _ => {}
        }
        cfg.plant
            .validate()
            .map_err(|e| anyhow::anyhow!("plant.{e}"))?;
        if let Some(p) = self.pacing {
            cfg.pacing = match p {
                PacingArg::Realtime => Pacing::Realtime,
                PacingArg::Max => Pacing::Max,
            };
        }
        match self.pacing {
            Some(_) => {}
            // A robot behind a network defaults to the wall clock.
            None if self.config.is_none() && kind.is_hardware() => cfg.pacing = Pacing::Realtime,
            None => {}
        }
        crate::config::check_pacing(kind, cfg.pacing).map_err(anyhow::Error::msg)?;
        if !self.listen.is_empty() {
            cfg.zenoh.listen = self.listen;
        }
        if !self.connect.is_empty() {
            cfg.zenoh.connect = self.connect;
        }
        Ok(cfg)
    }
}

/// Runs an edge from its arguments until SIGINT or SIGTERM.
pub fn run_edge(args: RunArgs) -> anyhow::Result<()> {
    let cfg = args.resolve()?;
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, shutdown.clone())
            .context("cannot install a signal handler")?;
    }
    tracing::info!(edge = %cfg.id, skill = %cfg.skill, plant = %cfg.plant.kind(), pacing = ?cfg.pacing, "edge starting");
    crate::node::run(cfg, shutdown)
}
