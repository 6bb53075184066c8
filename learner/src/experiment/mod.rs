//! The paper's experiments, run in one process (DESIGN.md §6).
//!
//! This is the one place where the learner links the edge library: the
//! in-process runner executes the robot model directly, so experiments need
//! no processes. The learner service itself stays robot-agnostic.

pub mod arm2;
pub mod fig7;
