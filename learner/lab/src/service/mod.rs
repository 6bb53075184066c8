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
//! * [`retry`] — a rollout that faulted on the plant runs again once the
//!   edge's plant is ready, its task's ILC state kept;
//! * [`spawn`] — simulated edge processes for demos, experiments and tests.
//!
//! # Locks
//!
//! Every mutex is taken with [`skillmem_shared::sync::lock`], and held only
//! to read or change what it guards: no rollout, query, publication or
//! wait runs under one. Two nestings exist, always in this order; any
//! other lock is taken alone:
//!
//! ```text
//! LearnerService.latest → EdgeLink.live, EdgeLink.rejected   (the status queryable)
//! EdgeLink.live         → EdgeLink.joined                    (an edge's liveliness appears)
//! ```
//!
//! Alone: the skill (`LearnerService::skill`: θ₀, the delay prior and the
//! floor under it; a consolidation and its snapshot under it, released
//! before the version is published), `EdgeLink.waiting`, `.rollouts`,
//! `.publishers`, `EdgePool.idle`, a session's result and its work queue.

pub mod edges;
pub mod learner;
pub mod retry;
pub mod session;
pub mod spawn;
pub mod work_queue;
