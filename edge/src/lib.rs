//! skillmem's edge process: everything that runs beside the robot, around
//! the robot models of [`skillmem_robots`].
//!
//! * [`rt`] and [`link`] — the control thread and its wait-free hand-off to
//!   the comms thread;
//! * [`node`] — the comms thread with the zenoh session, generic over
//!   [`skillmem_robots::robot::Robot`] and dispatching on the configured
//!   plant;
//! * [`follow`] — which model versions it takes (the learner session it follows);
//! * [`config`], [`cli`] — its configuration file and command line;
//! * [`affetto_sim`] — the simulated Affetto arm behind Affetto's UDP
//!   protocol (`skillmem-edge affetto-sim`), a stand-in robot;
//! * [`timing`] — loop statistics.

pub mod affetto_sim;
pub mod cli;
pub mod config;
pub mod core;
pub mod follow;
pub mod link;
pub mod node;
pub mod rt;
pub mod timing;
