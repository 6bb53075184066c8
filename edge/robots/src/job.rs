//! The job builder: (τ, θ, DMP) → a rollout ready to run.
//!
//! The one place where a task and a parameter vector become what a station
//! plays: τ is checked against the robot's task space, θ's shape against the
//! robot's DOF and the DMP, the joint reference comes from the robot model
//! (cached by [`Robot::reference_key`]: the components of τ it depends on),
//! and θ is decoded at the control rate by the DMP map of the rollout's
//! length and period ([`MapCache`], one per DMP configuration). The edge's
//! comms thread and the in-process runner both build through it, so a
//! rollout over zenoh and one in process play the same signals.

use std::borrow::Cow;
use std::collections::HashMap;

use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::task::Task;

use crate::robot::{Robot, RobotError};
use crate::rollout::RolloutRun;

/// At most this many references are cached; past it the cache is cleared.
const MAX_REFERENCES: usize = 256;

/// A built rollout: the station's set-up and the run.
pub struct Prepared<S> {
    /// Per-rollout set-up of the station.
    pub setup: S,
    /// The run with its reference, decoded feed-forward and record buffers.
    pub run: RolloutRun<'static>,
}

/// Builds rollouts of one robot, caching references and DMP maps.
pub struct JobBuilder<R: Robot> {
    robot: R,
    maps: Vec<MapCache>,
    references: HashMap<Vec<u64>, crate::trajectory::JointTrajectory>,
}

impl<R: Robot> JobBuilder<R> {
    /// A builder for `robot`.
    #[must_use]
    pub fn new(robot: R) -> Self {
        Self {
            robot,
            maps: Vec::new(),
            references: HashMap::new(),
        }
    }

    /// The robot model.
    #[must_use]
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// Builds the rollout of `task` with θ decoded by `dmp`.
    pub fn build(
        &mut self,
        task: &Task,
        theta: &Theta,
        dmp: &DmpConfig,
    ) -> Result<Prepared<R::Setup>, RobotError> {
        self.robot.task_space().validate(task)?;
        let dof = self.robot.dof();
        if theta.dof() != dof || theta.per_dof() != dmp.params_per_dof() {
            return Err(RobotError::Theta {
                dof: theta.dof(),
                per_dof: theta.per_dof(),
                want_dof: dof,
                want_per_dof: dmp.params_per_dof(),
            });
        }
        let key = self.robot.reference_key(task);
        let reference = match self.references.get(&key) {
            Some(r) => r.clone(),
            None => {
                let r = self.robot.reference(task)?;
                if self.references.len() >= MAX_REFERENCES {
                    self.references.clear();
                }
                self.references.insert(key, r.clone());
                r
            }
        };
        // One map cache per DMP configuration (a skill has one; few ever exist).
        let index = match self.maps.iter().position(|m| m.config() == dmp) {
            Some(i) => i,
            None => {
                self.maps.push(MapCache::new(dmp.clone()));
                self.maps.len() - 1
            }
        };
        let map = self.maps[index].get(
            self.robot.control_samples(task),
            self.robot.control_period_s(),
        )?;
        let u_ffwd = map.decode(theta);
        let run = RolloutRun::for_layout(
            self.robot.layout(),
            Cow::Owned(reference),
            Cow::Owned(u_ffwd),
            self.robot.substeps(),
        )?;
        Ok(Prepared {
            setup: self.robot.setup(task),
            run,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::arm2::Arm2Robot;

    #[test]
    fn refuses_what_does_not_fit_the_robot() {
        let mut b = JobBuilder::new(Arm2Robot::default());
        let dmp = DmpConfig::default();
        let theta = Theta::zeros(2, dmp.params_per_dof());
        assert!(b.build(&Task(vec![0.5, 1.0]), &theta, &dmp).is_ok());
        let e = b
            .build(&Task(vec![0.5, 3.0]), &theta, &dmp)
            .err()
            .expect("load out of range");
        assert!(e.to_string().contains("load_kg"), "{e}");
        let e = b
            .build(&Task(vec![0.5, 1.0]), &Theta::zeros(6, 22), &dmp)
            .err()
            .expect("wrong DOF");
        assert!(e.to_string().contains("6 × 22"), "{e}");
    }
}
