//! The arm2 skill on the robot side: task τ = (shape s, load m) → reference → rollout.
//!
//! * τ = `[shape, load_kg]`, shape s ∈ [0, 1] (shape #i is `(i − 1)/99`),
//!   load m ∈ [0, 2] kg at the tip.
//! * Timing (defaults): 0.5 s rest at the start point, 3.0 s along the closed
//!   curve of [`super::shapes`] with minimum-jerk timing, 0.5 s rest: 4 s, i.e.
//!   200 control samples of Δ = 20 ms, each 20 feedback ticks of 1 ms.
//! * q̃(t) from analytic IK on the positive-elbow branch, sampled at 1 kHz;
//!   velocities by central differences.
//! * A rollout starts in static equilibrium at q̃(0) with the PID preloaded
//!   with the holding torques (the arm held its start pose before), then
//!   runs the PID of [`crate::control::pid`] at 1 kHz plus the feed-forward
//!   held per control period ([`station::Arm2Station`]).

pub mod config;
mod station;

pub use station::{Arm2Setup, Arm2Station};

use std::borrow::Cow;

use serde::{Deserialize, Serialize};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;
use skillmem_shared::task::{Task, TaskSpace};

use super::shapes::{min_jerk, ShapeFamily};
use super::{Robot, RobotError};
use crate::control::pid::{Derivative, Pid, PidGains};
use crate::plant::arm2::{forward, inverse, Arm2Params, Elbow, IkError};
use crate::rollout::{Layout, RolloutRun};
use crate::station::play;
use crate::trajectory::JointTrajectory;

/// Rollout timing of the arm2 task.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm2Timing {
    /// Rest at the start point, s.
    pub rest_start_s: f64,
    /// Motion along the curve, s.
    pub move_s: f64,
    /// Rest at the end point, s.
    pub rest_end_s: f64,
    /// Feedback ticks (1 ms plant steps) per control period.
    pub substeps: usize,
}

impl Default for Arm2Timing {
    fn default() -> Self {
        Self {
            rest_start_s: 0.5,
            move_s: 3.0,
            rest_end_s: 0.5,
            substeps: 20,
        }
    }
}

/// The compliant 2-DOF arm with its controller and task family.
#[derive(Clone, Debug)]
pub struct Arm2Robot {
    /// Plant parameters (the load is set per task).
    pub params: Arm2Params,
    /// PID gains, shoulder and elbow.
    pub gains: [PidGains; 2],
    /// Task timing.
    pub timing: Arm2Timing,
    /// The curve family.
    pub shapes: ShapeFamily,
    /// IK branch.
    pub elbow: Elbow,
    /// What the PID's D term differentiates.
    pub derivative: Derivative,
}

impl Default for Arm2Robot {
    fn default() -> Self {
        Self {
            params: Arm2Params::default(),
            gains: PidGains::arm2_default(),
            timing: Arm2Timing::default(),
            shapes: ShapeFamily::default(),
            elbow: Elbow::Positive,
            derivative: Derivative::default(),
        }
    }
}

impl Arm2Robot {
    /// Number of controlled DOF (2).
    #[must_use]
    pub fn dof(&self) -> usize {
        2
    }

    /// τ = `[shape, load_kg]` with shape ∈ [0, 1] and load ∈ [0, 2] kg.
    #[must_use]
    pub fn task_space() -> TaskSpace {
        // Both axes have valid, finite bounds.
        TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("load_kg", 0.0, 2.0)])
            .unwrap_or_else(|_| unreachable!("constant task space is valid"))
    }

    /// Control period Δ in s.
    #[must_use]
    pub fn control_period_s(&self) -> f64 {
        self.params.step_s * self.timing.substeps as f64
    }

    /// Number of control samples of one rollout.
    #[must_use]
    pub fn control_samples(&self) -> usize {
        let total = self.timing.rest_start_s + self.timing.move_s + self.timing.rest_end_s;
        (total / self.control_period_s()).round() as usize
    }

    /// Desired tip position (m) at time `t` (s) on shape `s`.
    #[must_use]
    pub fn tip_reference(&self, shape: f64, t: f64) -> [f64; 2] {
        let sigma = min_jerk((t - self.timing.rest_start_s) / self.timing.move_s);
        self.shapes.point(shape, sigma)
    }

    /// The joint reference of shape `s` at the feedback rate.
    pub fn reference_of_shape(&self, shape: f64) -> Result<JointTrajectory, IkError> {
        let ticks = self.control_samples() * self.timing.substeps;
        let h = self.params.step_s;
        let l = self.link_lengths();
        let mut q = Signal::zeros(2, ticks, h);
        for i in 0..ticks {
            let joints = inverse(self.tip_reference(shape, i as f64 * h), l, self.elbow)?;
            q.set(0, i, joints[0]);
            q.set(1, i, joints[1]);
        }
        Ok(JointTrajectory::from_positions(q))
    }

    /// Link lengths in m.
    #[must_use]
    pub fn link_lengths(&self) -> [f64; 2] {
        [
            self.params.dof[0].link_length_m,
            self.params.dof[1].link_length_m,
        ]
    }

    /// Runs task τ with the feed-forward `u_ffwd` (N·m, control rate).
    pub fn execute(&self, task: &Task, u_ffwd: &Signal) -> Result<RolloutRecord, RobotError> {
        Self::task_space().validate(task)?;
        let reference = self.reference_of_shape(task.0[0]).map_err(ik)?;
        self.execute_reference(&reference, task.0[1], u_ffwd)
    }

    /// Runs a prepared reference at load `load_kg` with the feed-forward
    /// `u_ffwd` on a new station.
    pub fn execute_reference(
        &self,
        reference: &JointTrajectory,
        load_kg: f64,
        u_ffwd: &Signal,
    ) -> Result<RolloutRecord, RobotError> {
        let run = RolloutRun::for_layout(
            Robot::layout(self),
            Cow::Borrowed(reference),
            Cow::Borrowed(u_ffwd),
            self.timing.substeps,
        )?;
        Ok(play(&mut self.station(), &Arm2Setup { load_kg }, run)?)
    }

    /// A zero feed-forward signal of the right shape.
    #[must_use]
    pub fn zero_ffwd(&self) -> Signal {
        Signal::zeros(2, self.control_samples(), self.control_period_s())
    }

    /// RMS distance (m) between the desired and the actual tip over a record.
    #[must_use]
    pub fn tip_rms_error(&self, record: &RolloutRecord) -> f64 {
        let l = self.link_lengths();
        let n = record.q.len();
        let sum: f64 = (0..n)
            .map(|i| {
                let a = forward([record.q_ref.at(0, i), record.q_ref.at(1, i)], l);
                let b = forward([record.q.at(0, i), record.q.at(1, i)], l);
                (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
            })
            .sum();
        (sum / n.max(1) as f64).sqrt()
    }
}

fn ik(e: IkError) -> RobotError {
    RobotError::Reference(e.to_string())
}

impl Robot for Arm2Robot {
    type Setup = Arm2Setup;
    type Station = Arm2Station;

    fn describe(&self) -> String {
        "arm2 (simulated)".into()
    }

    fn task_space(&self) -> TaskSpace {
        Self::task_space()
    }

    fn layout(&self) -> Layout {
        Layout {
            dof: 2,
            actuators: 2,
            pressures: 0,
        }
    }

    fn control_period_s(&self) -> f64 {
        Arm2Robot::control_period_s(self)
    }

    fn substeps(&self) -> usize {
        self.timing.substeps
    }

    fn control_samples(&self, _task: &Task) -> usize {
        Arm2Robot::control_samples(self)
    }

    fn reference_key(&self, task: &Task) -> Vec<u64> {
        vec![task.0[0].to_bits()]
    }

    fn reference(&self, task: &Task) -> Result<JointTrajectory, RobotError> {
        self.reference_of_shape(task.0[0]).map_err(ik)
    }

    fn setup(&self, task: &Task) -> Arm2Setup {
        Arm2Setup { load_kg: task.0[1] }
    }

    fn station(&self) -> Arm2Station {
        Arm2Station::new(
            self.params,
            Pid::with_derivative(self.gains.to_vec(), self.params.step_s, self.derivative),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_alone_tracks_but_misses_the_path_more_with_load() {
        let robot = Arm2Robot::default();
        let zero = robot.zero_ffwd();
        let mut tips = Vec::new();
        for load in [0.0, 1.0, 2.0] {
            let r = robot
                .execute(&Task(vec![ShapeFamily::shape_of_index(50), load]), &zero)
                .expect("valid task");
            assert!(r.q.is_finite());
            tips.push(robot.tip_rms_error(&r));
        }
        // Stable (bounded) but disturbed, load-dependent tracking.
        assert!(tips.iter().all(|&t| t < 0.2), "{tips:?}");
        assert!(tips[2] > tips[0], "{tips:?}");
        assert!(tips[2] >= 0.02, "PID alone at 2 kg: {} m", tips[2]);
    }

    #[test]
    fn record_has_the_control_rate_layout() {
        let robot = Arm2Robot::default();
        let r = robot
            .execute(&Task(vec![0.0, 0.0]), &robot.zero_ffwd())
            .expect("valid task");
        assert_eq!(r.q.len(), 200);
        assert_eq!(r.stats.ticks, 4000);
        // Starts in equilibrium on the reference.
        assert!((r.q.at(0, 0) - r.q_ref.at(0, 0)).abs() < 1e-12);
    }
}
