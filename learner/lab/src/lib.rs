//! skillmem's learner process: the learning core served over zenoh, the
//! paper's experiments, recordings and plots.
//!
//! The learning core (ILC, delay, stop rule, OS-ELM, skill memory, skill,
//! durable store, skill definitions) is the crate `skillmem-core`; its
//! modules are re-exported here under their own names ([`skill`],
//! [`optimize`], …) for the process's code and its tests.
//!
//! * [`record`] — MCAP recordings of every rollout and task (`--record`);
//! * [`plot`] — the experiments' SVG and PNG plots;
//! * [`experiment`] — the paper's experiments;
//! * [`service`] — the learner over zenoh: edges, the shared memory, sessions;
//! * [`hostile`] — the attacker a deployment is checked against (tests, `bench rt --flood`).

pub use skillmem_core::{
    delay, filter, floor, ilc, lifted, optimize, oselm, runner, seeds, skill, skill_memory, skills,
    stop, store,
};

pub mod channels;
pub mod config;
pub mod demo;
pub mod experiment;
pub mod hostile;
pub mod plot;
pub mod record;
pub mod service;
#[cfg(feature = "view")]
pub mod view;
