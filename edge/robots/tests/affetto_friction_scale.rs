//! `[plant] friction_scale` reaches the simulated flow arm's seals, is
//! absent as 1, and is refused where it would mean nothing (the smooth
//! model, the robot) or is not a factor, naming the field.

mod common;

use common::first_rollout;
use skillmem_robots::plant::affetto::friction::Stribeck;
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::affetto::config::{AffettoConfig, AffettoUdpConfig};
use skillmem_robots::robot::affetto::{AffettoHardware, AffettoRobot};

fn robot(friction_scale: Option<f64>) -> AffettoRobot {
    AffettoRobot::try_from(&AffettoConfig {
        friction_scale,
        ..AffettoConfig::default()
    })
    .expect("valid config")
}

#[test]
fn the_scale_reaches_the_seals_and_absent_is_one() {
    let sourced = Stribeck::default();
    assert_eq!(robot(None).params().friction, sourced);
    assert_eq!(robot(Some(0.1)).params().friction, sourced.scaled(0.1));
    // No Coulomb or static friction at all is a valid study.
    let none = robot(Some(0.0)).params().friction;
    assert_eq!(none, sourced.scaled(0.0));
    assert!(none.coulomb_nm.iter().all(|&c| c == 0.0));
    assert!(first_rollout(robot(Some(0.0))).is_finite());
    assert_eq!(
        first_rollout(robot(None)),
        first_rollout(robot(Some(1.0))),
        "× 1 is the sourced arm"
    );
    assert_ne!(
        first_rollout(robot(None)),
        first_rollout(robot(Some(0.1))),
        "the scaled friction does not act"
    );
}

#[test]
fn a_scale_is_refused_for_the_smooth_model_the_robot_and_non_factors() {
    let smooth = AffettoRobot::try_from(&AffettoConfig {
        model: AffettoModel::Smooth,
        friction_scale: Some(0.5),
        ..AffettoConfig::default()
    })
    .expect_err("the smooth model's friction is its own");
    assert!(smooth.to_string().contains("friction_scale"), "{smooth}");
    for bad in [-0.5, f64::NAN, f64::INFINITY] {
        let e = AffettoRobot::try_from(&AffettoConfig {
            friction_scale: Some(bad),
            ..AffettoConfig::default()
        })
        .expect_err("not a factor");
        assert!(e.to_string().contains("friction_scale"), "{bad}: {e}");
    }
    let udp = AffettoHardware::try_from(&AffettoUdpConfig {
        arm: AffettoConfig {
            friction_scale: Some(1.0),
            ..AffettoConfig::default()
        },
        ..AffettoUdpConfig::default()
    })
    .expect_err("the robot's friction is its own");
    assert!(udp.to_string().contains("arm.friction_scale"), "{udp}");
}
