//! The in-process runner: rollouts of any [`Robot`] without processes.
//!
//! It builds each rollout with the same [`JobBuilder`] as the edge's comms
//! thread and plays it on one station that lives as long as the runner (so
//! a robot that starts where its last rollout ended does so here too), as
//! fast as the CPU allows. [`factory`] makes one runner per repetition for
//! the plant a skill names.

use skillmem_robots::job::JobBuilder;
use skillmem_robots::kind::{ConfigError, PlantConfig, RobotVisitor};
use skillmem_robots::robot::{Robot, RobotError};
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use crate::runner::{RolloutRunner, RunnerError};

/// Executes rollouts of one robot in this process.
pub struct LocalRunner<R: Robot> {
    builder: JobBuilder<R>,
    station: R::Station,
    dmp: DmpConfig,
}

impl<R: Robot> LocalRunner<R> {
    /// A runner for `robot` decoding θ with `dmp`.
    #[must_use]
    pub fn new(robot: R, dmp: DmpConfig) -> Self {
        Self {
            station: robot.station(),
            builder: JobBuilder::new(robot),
            dmp,
        }
    }

    /// The robot model.
    #[must_use]
    pub fn robot(&self) -> &R {
        self.builder.robot()
    }

    fn run(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RobotError> {
        let prepared = self.builder.build(task, theta, &self.dmp)?;
        Ok(play(&mut self.station, &prepared.setup, prepared.run)?)
    }
}

impl<R: Robot> RolloutRunner for LocalRunner<R> {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        self.run(task, theta).map_err(|e| RunnerError(Box::new(e)))
    }
}

/// Makes the runner of one repetition: in process, or over edges.
pub type RunnerFactory<'a> = dyn Fn() -> Box<dyn RolloutRunner + Send> + Sync + 'a;

/// In-process runners of the robot `plant` makes, decoding θ with `dmp`;
/// an error names the setting that is wrong.
pub fn factory(
    plant: &PlantConfig,
    dmp: DmpConfig,
) -> Result<Box<RunnerFactory<'static>>, ConfigError> {
    struct Make(DmpConfig);
    impl RobotVisitor for Make {
        type Output = Box<RunnerFactory<'static>>;
        fn visit<R: Robot>(self, robot: R) -> Self::Output {
            let dmp = self.0;
            Box::new(move || Box::new(LocalRunner::new(robot.clone(), dmp.clone())))
        }
    }
    plant.visit(Make(dmp))
}
