//! The arm2 station: the simulated arm with its PID.
//!
//! `begin` re-creates the arm at rest in static equilibrium at the
//! reference's start pose with the task's load and preloads the PID with the
//! holding torques (a plain value: no allocation); between rollouts the PID
//! holds the pose where the last one ended.

use crate::control::pid::Pid;
use crate::control::FeedbackController;
use crate::plant::arm2::{Arm2, Arm2Params};
use crate::plant::{Plant, PlantFault, Sensed};
use crate::rollout::RolloutRun;
use crate::station::Station;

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
    u_fb: [f64; 2],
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
            u_fb: [0.0; 2],
        }
    }
}

impl Station for Arm2Station {
    type Setup = Arm2Setup;

    fn begin(&mut self, setup: &Arm2Setup, run: &RolloutRun<'_>) {
        let mut start = [0.0; 2];
        run.start_pose(&mut start);
        // A simulated arm is re-created in its rest pose with the task's load
        // (a plain value: no allocation).
        self.plant = Arm2::new(Arm2Params {
            load_kg: setup.load_kg,
            ..self.params
        });
        let hold = self.plant.rest_at(start);
        self.pid.reset(&hold);
        self.hold = start;
    }

    fn tick(&mut self, run: &mut RolloutRun<'_>) -> Result<bool, PlantFault> {
        let more = run.tick(&mut self.plant, &mut self.pid)?;
        if run.is_done() {
            // Hold where the rollout ended.
            self.plant.sense(&mut self.sensed);
            self.hold = [self.sensed.q[0], self.sensed.q[1]];
        }
        Ok(more)
    }

    fn hold(&mut self) -> Result<(), PlantFault> {
        self.plant.sense(&mut self.sensed);
        self.pid.command(
            &self.hold,
            &[0.0, 0.0],
            &self.sensed,
            &[0.0, 0.0],
            &mut self.u_fb,
            &mut self.command,
        );
        self.plant.step(&self.command)
    }

    fn safe(&mut self) {
        // Nothing to vent: hold the pose (a fault does not happen to a
        // simulated arm).
        self.plant.safe();
    }
}
