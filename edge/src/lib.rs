//! skillmem's edge: everything that runs beside the robot.
//!
//! * [`plant`] — what the controller drives ([`plant::arm2::Arm2`], the
//!   simulated compliant 2-DOF arm);
//! * [`control`] — feedback controllers (`u = u_fb + u_ffwd`, saturated);
//! * [`trajectory`] and [`rollout`] — a reference at the feedback rate and
//!   the executor that runs one rollout and records it at the control rate;
//! * [`robot`] — robot models: task τ → reference → rollout;
//! * [`simulate`] — the open-loop replay of `skillmem-edge simulate`;
//! * [`rt`] and [`link`] — the control thread and its wait-free hand-off to
//!   the comms thread;
//! * [`node`], [`config`], [`timing`] — the edge process: the comms thread
//!   with the zenoh session, its configuration file, loop statistics.

pub mod cli;
pub mod config;
pub mod control;
pub mod link;
pub mod node;
pub mod plant;
pub mod robot;
pub mod rollout;
pub mod rt;
pub mod simulate;
pub mod timing;
pub mod trajectory;
