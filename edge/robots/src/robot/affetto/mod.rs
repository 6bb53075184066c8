//! The Affetto skill on the robot side: task τ = (shape s, duration T) →
//! joint reference → rollout (paper §III-B; README.md, "The Affetto model").
//!
//! * τ = `[shape, duration_s]`, s ∈ [0, 1] (shape #i is `(i − 1)/99`),
//!   T ∈ [1.6, 26.6] s: the motion's duration.
//! * The hand's path: the circle → figure-eight family of [`path`] in a
//!   vertical plane in front of the robot; 0.5 s rest at the start point, T
//!   seconds along the closed curve with minimum-jerk timing, 0.5 s rest:
//!   `n = round((T + 1 s) / Δ)` control samples at Δ = 1/30 s.
//! * Joint angles by damped least-squares IK with a null-space pull to the
//!   rest pose ([`ik`]), each sample seeded with the previous one, so the
//!   joint path is continuous; q̃ in % of each joint's range; q̃̇ by central
//!   differences (%/s).
//! * The feedback controller is Affetto's PIDF ([`crate::control::pidf`]) at
//!   the control rate (one feedback tick per control period); the
//!   feed-forward u_ffwd is a desired pressure difference in kPa, one per
//!   joint, held per period.
//! * A rollout starts wherever the arm is: the station homes it under PIDF
//!   first ([`station::AffettoStation`]).
//! * The DMP's phase runs over the whole rollout (x = 1 − n/(len − 1)), so
//!   durations 16× apart share one θ layout of 6 × 22 values.

pub mod config;
mod hardware;
pub mod ik;
pub mod path;
pub mod start_integrator;
mod station;

pub use hardware::AffettoHardware;
pub use start_integrator::StartIntegrator;
pub use station::{AffettoSetup, AffettoStation, Homing, StationPlant};

use skillmem_shared::signal::Signal;
use skillmem_shared::task::{Task, TaskSpace};

use self::ik::{Ik, IkConfig};
use self::path::PathParams;
use super::{Robot, RobotError};
use crate::control::pidf::{PidfController, PidfGains};
use crate::plant::affetto::chain::{Chain, NJ};
use crate::plant::affetto::common::{JointLimits, N_CHAMBERS};
use crate::plant::affetto::{AffettoModel, AffettoParams, AffettoSim};
use crate::rollout::Layout;
use crate::trajectory::JointTrajectory;

/// Shortest motion duration, s.
pub const MIN_DURATION_S: f64 = 1.6;
/// Longest motion duration, s.
pub const MAX_DURATION_S: f64 = 26.6;

/// The simulated Affetto arm with its PIDF and task family.
#[derive(Clone, Debug)]
pub struct AffettoRobot {
    /// Plant parameters (chain, pneumatics, sensors, rates, seed), validated.
    plant: AffettoParams,
    /// PIDF gains, validated.
    gains: PidfGains,
    /// Where the hand's paths lie and the rests around them.
    pub path: PathParams,
    /// Homing before each rollout.
    pub homing: Homing,
    ik: Ik,
    limits: JointLimits,
}

impl AffettoRobot {
    /// The robot with these plant parameters and gains.
    pub fn new(plant: AffettoParams, gains: PidfGains) -> Result<Self, RobotError> {
        let bad = |e: &dyn std::fmt::Display| RobotError::Reference(e.to_string());
        let chain = Chain::new(plant.chain.clone()).map_err(|e| bad(&e))?;
        let limits = JointLimits::new(plant.chain.lower_limit_rad, plant.chain.upper_limit_rad)
            .map_err(|e| bad(&e))?;
        // What `station` builds must build: check it here, once.
        AffettoSim::new(plant.clone()).map_err(|e| bad(&e))?;
        PidfController::new(gains, plant.control_period_s).map_err(|e| bad(&e))?;
        Ok(Self {
            ik: Ik::new(chain, IkConfig::default()),
            limits,
            plant,
            gains,
            path: PathParams::default(),
            homing: Homing::default(),
        })
    }

    /// τ = `[shape, duration_s]`.
    #[must_use]
    pub fn task_space() -> TaskSpace {
        TaskSpace::from_bounds(&[
            ("shape", 0.0, 1.0),
            ("duration_s", MIN_DURATION_S, MAX_DURATION_S),
        ])
        .unwrap_or_else(|_| unreachable!("constant task space is valid"))
    }

    /// Control samples of a rollout of motion duration `t_s`.
    #[must_use]
    pub fn samples_for(&self, t_s: f64) -> usize {
        let total = t_s + 2.0 * self.path.rest_duration_s;
        (total / self.plant.control_period_s).round() as usize
    }

    /// The plant parameters.
    #[must_use]
    pub fn params(&self) -> &AffettoParams {
        &self.plant
    }

    /// The PIDF gains.
    #[must_use]
    pub fn gains(&self) -> &PidfGains {
        &self.gains
    }

    /// Joint limits and the % mapping.
    #[must_use]
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// The kinematic chain.
    #[must_use]
    pub fn chain(&self) -> &Chain {
        self.ik.chain()
    }

    /// Joint angles (rad) along shape `s` with motion duration `t_s`, one per control sample.
    pub fn joint_path(&self, s: f64, t_s: f64) -> Result<Vec<[f64; NJ]>, RobotError> {
        let n = self.samples_for(t_s);
        let dt = self.plant.control_period_s;
        let mut seed = self.chain().params().rest_pose_rad;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f64 * dt;
            let target = self.path.point(s, self.path.sigma_at(t, t_s));
            let q = self.ik.solve(&target, &seed).map_err(|e| {
                RobotError::Reference(format!("shape {s}, T = {t_s} s, sample {k}: {e}"))
            })?;
            out.push(q);
            seed = q;
        }
        Ok(out)
    }

    /// Hand position (m, base frame) for joint angles in % of range.
    #[must_use]
    pub fn hand_of_percent(&self, q_pct: &[f64]) -> [f64; 3] {
        let q: [f64; NJ] = std::array::from_fn(|j| self.limits.from_percent(j, q_pct[j]));
        let p = self.chain().forward(&q);
        [p[0], p[1], p[2]]
    }
}

impl AffettoRobot {
    /// The robot on `model`'s default parameters with its default gains
    /// (`flow`: [`PidfGains::default`]; `smooth`: [`PidfGains::smooth`]).
    #[must_use]
    pub fn of_model(model: AffettoModel) -> Self {
        Self::new(AffettoParams::of_model(model), PidfGains::of_model(model))
            .unwrap_or_else(|e| unreachable!("default Affetto parameters are valid: {e}"))
    }
}

impl Default for AffettoRobot {
    /// The default model with its gains.
    fn default() -> Self {
        Self::of_model(AffettoModel::default())
    }
}

impl Robot for AffettoRobot {
    type Setup = AffettoSetup;
    type Station = AffettoStation<AffettoSim>;

    fn describe(&self) -> String {
        "affetto (simulated 6-DOF pneumatic arm)".into()
    }

    fn task_space(&self) -> TaskSpace {
        Self::task_space()
    }

    fn layout(&self) -> Layout {
        Layout {
            dof: NJ,
            actuators: N_CHAMBERS,
            pressures: N_CHAMBERS,
        }
    }

    fn control_period_s(&self) -> f64 {
        self.plant.control_period_s
    }

    fn substeps(&self) -> usize {
        1
    }

    fn control_samples(&self, task: &Task) -> usize {
        self.samples_for(task.0[1])
    }

    fn reference_key(&self, task: &Task) -> Vec<u64> {
        vec![task.0[0].to_bits(), task.0[1].to_bits()]
    }

    fn reference(&self, task: &Task) -> Result<JointTrajectory, RobotError> {
        let path = self.joint_path(task.0[0], task.0[1])?;
        let mut q = Signal::zeros(NJ, path.len(), self.plant.control_period_s);
        for (k, joints) in path.iter().enumerate() {
            for (j, &angle) in joints.iter().enumerate() {
                q.set(j, k, self.limits.to_percent(j, angle));
            }
        }
        Ok(JointTrajectory::from_positions(q))
    }

    fn setup(&self, _task: &Task) -> AffettoSetup {
        AffettoSetup
    }

    fn station(&self) -> AffettoStation<AffettoSim> {
        let sim = AffettoSim::new(self.plant.clone())
            .unwrap_or_else(|e| unreachable!("validated in AffettoRobot::new: {e}"));
        let pidf = PidfController::new(self.gains, self.plant.control_period_s)
            .unwrap_or_else(|e| unreachable!("validated gains: {e}"));
        AffettoStation::new(sim, pidf, self.homing, self.plant.control_period_s)
    }
}
