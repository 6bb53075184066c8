//! skillmem's transport: the one crate that imports zenoh.
//!
//! The edge node and the learner service talk through this typed layer:
//! every key comes from [`skillmem_shared::keys`] (a [`Topic<M>`] carries only
//! `M`, a [`Query<Req, Rep>`] only `Req` → `Rep`), and every payload goes
//! through [`skillmem_shared::wire`]. The blocking `Wait` API is used
//! throughout: no async runtime is needed by the callers.
//!
//! QoS: commands, records and model versions are published with
//! `CongestionControl::Block` (nothing is dropped; never from a real-time
//! thread — a publisher blocked for 5 s closes the transport); telemetry with
//! `Drop`. Start-up races (a `put` before the subscriber is known is lost, a
//! `get` before the queryable is known returns nothing) are handled by
//! [`Publisher::wait_matching`] and [`Node::wait_queryable`], bounded in time and
//! driven by zenoh's matching listeners (no polling). JSON status documents
//! (queried, and pushed on change) are raw bytes here (`json.rs`).
//!
//! Default deployment: peer mode, explicit `tcp/127.0.0.1:PORT` endpoints,
//! multicast scouting off, no router ([`ZenohConfig::loopback`]). Since zenoh
//! 1.9 peers do not relay for each other: on one machine every process
//! connects to every other (or to one router).

mod config;
mod json;
mod matching;
mod node;
mod raw;

pub use config::{ZenohConfig, ZenohMode};
pub use json::JsonPublisher;
pub use node::{validate_config_file, Handle, Node, Publisher, Qos, Responder, TransportError};
pub use raw::RawPinger;
pub use skillmem_shared::keys::{Liveliness, Query, Topic};
