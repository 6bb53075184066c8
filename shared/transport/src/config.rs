//! How a process joins the zenoh network.
//!
//! Either a zenoh JSON5 configuration file (`deploy/zenoh/*.json5`), or the
//! embedded default: peer mode, listen on `tcp/127.0.0.1:PORT`, connect to the
//! other processes' endpoints, multicast scouting off.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// zenoh's role for this process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ZenohMode {
    /// Talks to peers directly (one host).
    Peer,
    /// Talks through a router (several hosts).
    Client,
    /// Is a router (an in-process router, as zenoh's own tests do).
    Router,
}

/// The zenoh side of an edge or learner configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZenohConfig {
    /// A zenoh JSON5 configuration file; when set, the fields below are
    /// applied on top of it only where they are non-empty.
    #[serde(default)]
    pub config_file: Option<PathBuf>,
    /// Role.
    #[serde(default = "default_mode")]
    pub mode: ZenohMode,
    /// Endpoints to listen on, e.g. `tcp/127.0.0.1:7447`.
    #[serde(default)]
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    #[serde(default)]
    pub connect: Vec<String>,
    /// Multicast scouting (off by default: explicit endpoints).
    #[serde(default)]
    pub multicast_scouting: bool,
}

fn default_mode() -> ZenohMode {
    ZenohMode::Peer
}

impl ZenohConfig {
    /// Peer mode on loopback: listen on `listen_port`, connect to `connect_ports`.
    #[must_use]
    pub fn loopback(listen_port: u16, connect_ports: &[u16]) -> Self {
        Self {
            config_file: None,
            mode: ZenohMode::Peer,
            listen: vec![format!("tcp/127.0.0.1:{listen_port}")],
            connect: connect_ports
                .iter()
                .map(|p| format!("tcp/127.0.0.1:{p}"))
                .collect(),
            multicast_scouting: false,
        }
    }
}
