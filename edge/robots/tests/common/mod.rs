//! What the simulated-Affetto tests share.

use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::Robot;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::task::Task;

/// The PIDF-only MSE (zero feed-forward) of one rollout of shape s = 0.5
/// at 1.6 s on a fresh station of `robot`.
pub fn first_rollout(robot: AffettoRobot) -> f64 {
    let mut station = robot.station();
    let dmp = DmpConfig::default();
    let job = JobBuilder::new(robot)
        .build(
            &Task(vec![0.5, 1.6]),
            &Theta::zeros(6, dmp.params_per_dof()),
            &dmp,
        )
        .expect("valid task");
    play(&mut station, &job.setup, job.run)
        .expect("simulated plant")
        .mse()
}
