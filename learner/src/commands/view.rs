//! `skillmem-learner view`: a live Foxglove view of a running system
//! ([`skillmem_lab::view`], built with `--features view`).

use std::net::SocketAddr;

/// `view`: its zenoh endpoints and the WebSocket address.
#[derive(clap::Args, Clone)]
pub struct ViewArgs {
    /// zenoh endpoint of the running system to connect to (repeatable), e.g.
    /// the learner's tcp/127.0.0.1:7447.
    #[arg(long, required = true)]
    connect: Vec<String>,
    /// The skill whose keys to show.
    #[arg(long, default_value = "arm2")]
    skill: String,
    /// Where the Foxglove WebSocket server listens (open
    /// ws://ADDR in Foxglove or Lichtblick: "Open connection", "Foxglove
    /// WebSocket").
    #[arg(long, default_value = "127.0.0.1:8765")]
    ws: SocketAddr,
}

impl ViewArgs {
    /// Bridges until Ctrl-C.
    #[cfg(feature = "view")]
    pub fn run(self) -> anyhow::Result<()> {
        use anyhow::Context;
        use skillmem_shared::msg::NodeId;
        use skillmem_transport::{Node, ZenohConfig};
        use std::sync::atomic::AtomicBool;
        use std::sync::Arc;

        let skill = NodeId::new(&self.skill)?;
        let mut zenoh = ZenohConfig::loopback(0, &[]);
        zenoh.listen.clear();
        zenoh.connect = self.connect.clone();
        let node = Node::open(&zenoh).context("cannot open the zenoh session")?;
        let shutdown = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, shutdown.clone())
                .context("cannot install a signal handler")?;
        }
        let host = self.ws.ip().to_string();
        let counts = skillmem_lab::view::run(
            &node,
            &skill,
            (&host, self.ws.port()),
            &shutdown,
            |port| {
                eprintln!(
                "view: skill {skill} from {}, Foxglove WebSocket on ws://{host}:{port}; Ctrl-C stops",
                self.connect.join(", ")
            );
            },
        )?;
        eprintln!(
            "view: {} records, {} progress messages, {} model versions, {} status and timing messages bridged ({} undecodable)",
            counts.records, counts.progress, counts.models, counts.status, counts.undecodable
        );
        let _ = node.close();
        Ok(())
    }

    /// Without the feature: says how to get it.
    #[cfg(not(feature = "view"))]
    pub fn run(self) -> anyhow::Result<()> {
        let _ = (&self.connect, &self.skill, self.ws);
        anyhow::bail!(
            "this skillmem-learner was built without the live view; build it with \
             `cargo build --release -p skillmem-learner --features view` \
             (the Foxglove SDK stays out of the default build)"
        )
    }
}
