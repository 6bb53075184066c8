//! `[plant] seed` reaches the simulated arm: one seed replays the same
//! noise and delays on a fresh station, another seed draws others.

use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::config::AffettoConfig;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::Robot;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::task::Task;

/// The PIDF-only MSE of one 1.6 s rollout on a fresh arm seeded `seed`.
fn first_rollout(seed: Option<u64>) -> f64 {
    let robot = AffettoRobot::try_from(&AffettoConfig {
        seed,
        ..AffettoConfig::default()
    })
    .expect("valid config");
    let mut station = robot.station();
    let dmp = DmpConfig::default();
    let job = JobBuilder::new(robot.clone())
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

#[test]
fn a_seed_replays_its_draw_and_another_seed_draws_another() {
    let default = first_rollout(None);
    assert_eq!(default, first_rollout(Some(1)), "absent is seed 1");
    let other = first_rollout(Some(2));
    assert!(other.is_finite());
    assert_ne!(default, other, "seed 2 draws the same noise as seed 1");
}
