//! The learner as a service over zenoh (ARCHITECTURE.md, "Crates and processes", "Processes and threads").
//!
//! * [`edges`] — the learner's view of the edges: who is alive (liveliness),
//!   rollout commands out, reports routed back to the waiting caller; a
//!   [`edges::RemoteRunner`] is the [`crate::runner::RolloutRunner`] of one
//!   edge, a [`edges::PooledRunner`] takes any idle edge per rollout;
//! * [`learner`] — one skill memory shared by every edge: model versions
//!   published after each consolidation (and to each edge that joins), the
//!   `model/latest`, `predict` and JSON `status` queryables;
//! * [`session`] — a training session: each live edge gets its own training
//!   task and iterates ILC with the learner; consolidations are serialised;
//! * [`work_queue`] — a session's tasks, taken, finished or given back;
//! * [`spawn`] — simulated edge processes for demos, experiments and tests.

pub mod edges;
pub mod learner;
pub mod session;
pub mod spawn;
pub mod work_queue;
