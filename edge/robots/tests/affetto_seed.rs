//! `[plant] seed` reaches the simulated arm: one seed replays the same
//! noise and delays on a fresh station, another seed draws others.

mod common;

use skillmem_robots::robot::affetto::config::AffettoConfig;
use skillmem_robots::robot::affetto::AffettoRobot;

/// The PIDF-only MSE of one 1.6 s rollout on a fresh arm seeded `seed`.
fn first_rollout(seed: Option<u64>) -> f64 {
    common::first_rollout(
        AffettoRobot::try_from(&AffettoConfig {
            seed,
            ..AffettoConfig::default()
        })
        .expect("valid config"),
    )
}

#[test]
fn a_seed_replays_its_draw_and_another_seed_draws_another() {
    let default = first_rollout(None);
    assert_eq!(default, first_rollout(Some(1)), "absent is seed 1");
    let other = first_rollout(Some(2));
    assert!(other.is_finite());
    assert_ne!(default, other, "seed 2 draws the same noise as seed 1");
}
