//! skillmem's learning core: what learns a skill, without a transport, a
//! thread of its own or a CLI (as `skillmem-robots` is for the plants).
//!
//! * [`filter`], [`delay`], [`ilc`], [`lifted`], [`stop`], [`floor`],
//!   [`optimize`] — ILC with delay estimation and DMP re-encoding on one
//!   task (paper eq. 3, and the lifted law);
//! * [`oselm`], [`skill_memory`] — the OS-ELM skill memory PS(τ) (paper eq. 4);
//! * [`store`] — the durable memory: journal, snapshots, recovery;
//! * [`skill`] — one skill's bootstrapping loop (paper Fig. 3);
//! * [`skills`] — the skills skillmem knows, by name;
//! * [`seeds`] — the one derivation of training tasks from a seed;
//! * [`runner`] — the one capability the core needs of a robot: run a
//!   rollout of θ on a task.
//!
//! The learner process (`skillmem-learner`: the zenoh service, sessions,
//! experiments, recordings, plots, CLI) builds on it; so can a program of
//! one's own that brings a [`runner::RolloutRunner`].

pub mod delay;
pub mod filter;
pub mod floor;
pub mod ilc;
pub mod lifted;
pub mod optimize;
pub mod oselm;
pub mod runner;
pub mod seeds;
pub mod skill;
pub mod skill_memory;
pub mod skills;
pub mod stop;
pub mod store;
