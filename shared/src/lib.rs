//! skillmem's shared vocabulary.
//!
//! Everything that both the `edge` (beside the robot) and the `learner` (on a
//! workstation) must agree on, and nothing that does I/O:
//!
//! * [`signal::Signal`] — a multi-channel signal sampled at a fixed period
//!   (joint trajectories, feed-forward and feedback commands);
//! * [`task`] — task parameters τ and the declared bounds of a skill's task space;
//! * [`dmp`] — the DMP that encodes a feed-forward signal into θ (paper eq. 1–2);
//! * [`rollout::RolloutRecord`] — what one execution of a task returns;
//! * [`model::ElmModel`] — a published version of a skill memory (PS(τ));
//! * [`sync`] — the one lock helper;
//! * [`msg`], [`keys`], [`wire`] — the protocol: messages per direction,
//!   every zenoh key with its payload type, and the one codec module.
//!
//! See `ARCHITECTURE.md` at the repository root for how the pieces fit.

pub mod config;
pub mod dmp;
pub mod keys;
pub mod model;
pub mod model_check;
pub mod msg;
pub mod rollout;
pub mod signal;
pub mod sync;
pub mod task;
pub mod wire;
