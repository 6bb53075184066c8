//! What the control loop drives: a plant with its feedback controller.
//!
//! A [`Station`] starts a rollout (`begin`: for a simulated plant, reset to
//! the start pose with the task's load; for a robot, nothing to reset), runs
//! its ticks, and holds the pose between rollouts in realtime pacing. All three
//! run on the control thread and must not allocate.

use crate::control::pid::Pid;
use crate::control::FeedbackController;
use crate::plant::arm2::{Arm2, Arm2Params};
use crate::plant::{Plant, Sensed};
use crate::rollout::RolloutRun;

/// A plant and its controller, driven by the control loop.
pub trait Station: Send + 'static {
    /// Per-rollout set-up sent with each job.
    type Setup: Send + 'static;
    /// Prepares a rollout that starts at `start` (reference's first sample).
    fn begin(&mut self, setup: &Self::Setup, start: &[f64]);
    /// One feedback tick of `run`; false once the run is done.
    fn tick(&mut self, run: &mut RolloutRun<'static>) -> bool;
    /// One tick between rollouts: hold the last pose.
    fn hold(&mut self);
}

/// Set-up of one arm2 rollout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arm2Setup {
    /// Tip load, kg.
    pub load_kg: f64,
}

/// The simulated arm2 with its PID.
pub struct Arm2Station {
    params: Arm2Params,
    plant: Arm2,
    pid: Pid,
    hold: [f64; 2],
    sensed: Sensed,
    command: [f64; 2],
}

impl Arm2Station {
    /// A station for `params` with `pid`.
    #[must_use]
    pub fn new(params: Arm2Params, pid: Pid) -> Self {
        Self {
            plant: Arm2::new(params),
            params,
            pid,
            hold: [0.0; 2],
            sensed: Sensed::new(2),
            command: [0.0; 2],
        }
    }
}

impl Station for Arm2Station {
    type Setup = Arm2Setup;

    fn begin(&mut self, setup: &Arm2Setup, start: &[f64]) {
        // A simulated arm is re-created in its rest pose with the task's load
        // (a plain value: no allocation).
        self.plant = Arm2::new(Arm2Params {
            load_kg: setup.load_kg,
            ..self.params
        });
        let hold = self.plant.rest_at([start[0], start[1]]);
        self.pid.reset(&hold);
        self.hold = [start[0], start[1]];
    }

    fn tick(&mut self, run: &mut RolloutRun<'static>) -> bool {
        let more = run.tick(&mut self.plant, &mut self.pid);
        if run.is_done() {
            // Hold where the rollout ended.
            self.plant.sense(&mut self.sensed);
            self.hold = [self.sensed.q[0], self.sensed.q[1]];
        }
        more
    }

    fn hold(&mut self) {
        self.plant.sense(&mut self.sensed);
        self.pid.command(
            &self.hold,
            &[0.0, 0.0],
            &self.sensed,
            &[0.0, 0.0],
            &mut self.command,
        );
        self.plant.step(&self.command);
    }
}
