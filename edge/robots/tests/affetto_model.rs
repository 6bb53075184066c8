//! The simulated Affetto arm under PIDF: stable at every duration, the
//! disturbed (feed-forward-worthy) tracking of the brief, and the loop's
//! response to a feed-forward pulse where the brief puts it — on the
//! `smooth` model, whose figures these are (the `flow` model, the default,
//! has its own in `affetto_flow.rs`).

use std::borrow::Cow;

use skillmem_robots::job::JobBuilder;
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::affetto::{AffettoRobot, StartIntegrator};
use skillmem_robots::robot::Robot;
use skillmem_robots::rollout::RolloutRun;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

fn zero(
    robot: &AffettoRobot,
    station: &mut <AffettoRobot as Robot>::Station,
    task: &Task,
) -> RolloutRecord {
    let dmp = DmpConfig::default();
    let mut b = JobBuilder::new(robot.clone());
    let p = b
        .build(task, &Theta::zeros(6, dmp.params_per_dof()), &dmp)
        .expect("valid task");
    play(station, &p.setup, p.run).expect("simulated plant")
}

#[test]
fn pidf_alone_is_stable_and_disturbed_more_when_faster() {
    let robot = AffettoRobot::of_model(AffettoModel::Smooth);
    let mut station = robot.station();
    let mse: Vec<f64> = [1.6, 10.0, 26.6]
        .iter()
        .map(|&t| zero(&robot, &mut station, &Task(vec![0.5, t])).mse())
        .collect();
    // Bounded (no limit cycle: that measured ~2000 %²), disturbed, and worse when faster.
    assert!(mse.iter().all(|m| m.is_finite() && *m < 60.0), "{mse:?}");
    assert!(mse[0] > 2.0 * mse[2], "{mse:?}");
    assert!(mse[0] > 3.0, "PIDF alone at T = 1.6 s: {} %²", mse[0]);
}

#[test]
fn homing_brings_the_arm_to_the_start_pose() {
    let robot = AffettoRobot::of_model(AffettoModel::Smooth);
    let mut station = robot.station();
    // From the rest pose to the start of the paths (the integrator starts
    // empty), then again from there: the second homing starts on the pose.
    let mut left = Vec::new();
    for s in [0.0, 1.0] {
        let r = zero(&robot, &mut station, &Task(vec![s, 5.0]));
        assert_eq!(r.stats.homing_ticks, 75);
        let delay = r.stats.plant_delay_s;
        assert!((0.040..=0.0735).contains(&delay), "{delay}");
        left.push(r.stats.homing_rms);
    }
    assert!(left[0] < 5.0 && left[1] < 1.0, "homing left {left:?} % RMS");
}

#[test]
fn the_response_to_a_feed_forward_pulse_peaks_after_250_to_340_ms() {
    // The integrator as homing left it: with the default running mean each
    // start depends on the rollouts before, and this compares the plant's
    // answer to one pulse against one base rollout.
    let mut robot = AffettoRobot::of_model(AffettoModel::Smooth);
    robot.homing.integrator = StartIntegrator::Carry;
    let mut station = robot.station();
    let task = Task(vec![0.0, 26.6]);
    let reference = robot.reference(&task).expect("reachable");
    let n = robot.control_samples(&task);
    let dt = robot.control_period_s();
    let run = |station: &mut <AffettoRobot as Robot>::Station, pulse: Option<usize>| {
        let mut u = skillmem_shared::signal::Signal::zeros(6, n, dt);
        if let Some(j) = pulse {
            for k in 12..15 {
                u.set(j, k, 60.0);
            }
        }
        let run =
            RolloutRun::for_layout(robot.layout(), Cow::Borrowed(&reference), Cow::Owned(u), 1)
                .expect("fits");
        play(station, &skillmem_robots::robot::affetto::AffettoSetup, run).expect("runs")
    };
    // A first rollout of the task so that every compared one starts alike.
    run(&mut station, None);
    let base = run(&mut station, None);
    let mut peaks = Vec::new();
    for j in 0..6 {
        let r = run(&mut station, Some(j));
        let d: Vec<f64> = (0..30)
            .map(|k| r.q.at(j, 12 + k) - base.q.at(j, 12 + k))
            .collect();
        let (k, v) = d.iter().enumerate().fold(
            (0, 0.0f64),
            |(bk, bv), (k, &v)| if v > bv { (k, v) } else { (bk, bv) },
        );
        assert!(v > 0.5, "joint {j}: pulse response only {v} %: {d:.2?}");
        peaks.push(k as f64 * dt);
    }
    // The brief's prototype: peaks after ≈ 250–320 ms (one 33 ms tick of slack).
    assert!(
        peaks.iter().all(|p| (0.233..=0.34).contains(p)),
        "peaks {peaks:?} s"
    );
}
