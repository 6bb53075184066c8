//! Robot models: task → joint reference, plant, controller, rollout.
//!
//! A robot model owns what only the robot side knows: its kinematics, how a
//! task τ becomes a joint reference q̃(t), its feedback controller and its
//! plant. The learner sees only τ, θ and rollout records. [`arm2::Arm2Robot`]
//! is the compliant 2-DOF arm of the paper's §III-A.

pub mod arm2;
pub mod shapes;
