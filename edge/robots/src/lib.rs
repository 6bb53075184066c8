//! skillmem's robots: what the edge drives and what the in-process
//! experiments simulate. No zenoh, no threads, no clocks.
//!
//! * [`plant`] — what the controller drives ([`plant::Plant`]; the simulated
//!   compliant 2-DOF arm [`plant::arm2::Arm2`]);
//! * [`control`] — feedback controllers ([`control::FeedbackController`];
//!   the arm2 PID [`control::pid::Pid`]);
//! * [`trajectory`] and [`rollout`] — a reference at the feedback rate and
//!   the executor that runs one rollout tick by tick and records it at the
//!   control rate;
//! * [`station`] — a plant with its controller as the control loop drives it
//!   (start a rollout, tick it, hold between rollouts, go safe on a fault);
//! * [`robot`] — the robot abstraction ([`robot::Robot`]: task space, DOF,
//!   timing, reference(τ), per-rollout set-up, station factory) and its
//!   implementations ([`robot::arm2::Arm2Robot`]);
//! * [`job`] — one job builder (τ, θ → reference + decoded feed-forward),
//!   shared by the edge process and the in-process runner;
//! * [`kind`] — the plants an edge can drive, by name;
//! * [`simulate`] — the open-loop replay of `skillmem-edge simulate`.

pub mod control;
pub mod job;
pub mod kind;
pub mod plant;
pub mod robot;
pub mod rollout;
pub mod simulate;
pub mod station;
pub mod trajectory;
