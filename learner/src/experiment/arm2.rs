//! The arm2 skill for in-process experiments: its learner settings and a runner.
//!
//! Settings (DESIGN.md §3, tuned on this model — see `ARCHITECTURE.md`):
//! DMP K = 20, `k_s = 400` (√k_s·Δ = 0.4; halves the converged error of
//! `k_s = 100`, whose decode low-passes what 20 basis functions can carry);
//! ILC `k_P = [40, 20]` N·m/rad (0.5 × the feedback `k_P`) and `k_D = 0`: with
//! the input → output delay as the shift, the derivative term's extra lead
//! (≈ k_D/k_P steps) overshoots it and cost up to 20× on the heavy
//! figure-eight; Gaussian window 15 control steps (300 ms), delay search up
//! to 0.5 s; stop at an absolute MSE tolerance ([`ARM2_TOLERANCE_RAD2`]),
//! after 3 rollouts without 1 % progress, or at 50; skill memory H = 50,
//! λ = 1e-3, μ = 1.

use std::collections::HashMap;

use skillmem_edge::robot::arm2::{Arm2Error, Arm2Robot};
use skillmem_edge::trajectory::JointTrajectory;
use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use crate::ilc::IlcGains;
use crate::optimize::IlcConfig;
use crate::runner::{RolloutRunner, RunnerError};
use crate::skill::SkillSpec;
use crate::skill_memory::MemoryConfig;
use crate::stop::StopRule;

/// Absolute MSE tolerance of the arm2 skill, rad².
pub const ARM2_TOLERANCE_RAD2: f64 = 1e-5;

/// The arm2 skill's learner settings, with the memory seeded by `seed`.
#[must_use]
pub fn arm2_spec(seed: u64) -> SkillSpec {
    let kp = vec![40.0, 20.0];
    let kd = vec![0.0, 0.0];
    SkillSpec {
        name: "arm2".into(),
        dof: 2,
        space: Arm2Robot::task_space(),
        dmp: DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        },
        ilc: IlcConfig {
            gains: IlcGains { kp, kd },
            window: 15,
            max_delay_s: 0.5,
            stop: StopRule {
                tolerance_mse: ARM2_TOLERANCE_RAD2,
                min_gain: 0.01,
                patience: 3,
                max_rollouts: 50,
            },
        },
        memory: MemoryConfig {
            seed,
            ..MemoryConfig::default()
        },
    }
}

/// Executes arm2 rollouts in this process: decodes θ at the control rate and
/// runs the robot model. References are cached per shape.
pub struct Arm2Runner {
    robot: Arm2Robot,
    maps: MapCache,
    references: HashMap<u64, JointTrajectory>,
}

impl Arm2Runner {
    /// A runner for `robot` decoding θ with `dmp`.
    #[must_use]
    pub fn new(robot: Arm2Robot, dmp: DmpConfig) -> Self {
        Self {
            robot,
            maps: MapCache::new(dmp),
            references: HashMap::new(),
        }
    }

    /// The robot model.
    #[must_use]
    pub fn robot(&self) -> &Arm2Robot {
        &self.robot
    }

    fn run(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, Arm2Error> {
        Arm2Robot::task_space().validate(task)?;
        let (shape, load) = (task.0[0], task.0[1]);
        let reference = match self.references.entry(shape.to_bits()) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(v) => v.insert(self.robot.reference(shape)?),
        };
        let map = self
            .maps
            .get(self.robot.control_samples(), self.robot.control_period_s())?;
        let u_ffwd = map.decode(theta);
        self.robot.execute_reference(reference, load, &u_ffwd)
    }
}

impl RolloutRunner for Arm2Runner {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        self.run(task, theta).map_err(|e| RunnerError(Box::new(e)))
    }
}
