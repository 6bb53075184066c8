//! skillmem's learner: ILC, delay estimation, the skill memory, bootstrapping.
//!
//! * [`filter`], [`delay`], [`ilc`], [`stop`], [`optimize`] — PD-type ILC with
//!   delay estimation and DMP re-encoding on one task (paper eq. 3);
//! * [`oselm`], [`skill_memory`] — the OS-ELM skill memory PS(τ) (paper eq. 4);
//! * [`store`] — the durable memory: journal, snapshots, recovery (`--memory`);
//! * [`skill`] — one skill's bootstrapping loop (paper Fig. 3);
//! * [`skills`] — the skills this learner knows, by name;
//! * [`runner`] — the one capability the learner needs of a robot;
//! * [`record`] — MCAP recordings of every rollout and task (`--record`);
//! * [`plot`] — the experiments' SVG and PNG plots;
//! * [`experiment`] — the paper's experiments;
//! * [`service`] — the learner over zenoh: edges, the shared memory, sessions;
//! * [`hostile`] — the attacker a deployment is checked against (tests, `bench rt --flood`).

pub mod config;
pub mod delay;
pub mod demo;
pub mod experiment;
pub mod filter;
pub mod floor;
pub mod hostile;
pub mod ilc;
pub mod lifted;
pub mod optimize;
pub mod oselm;
pub mod plot;
pub mod record;
pub mod runner;
pub mod seeds;
pub mod service;
pub mod skill;
pub mod skill_memory;
pub mod skills;
pub mod stop;
pub mod store;
