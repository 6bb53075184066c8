//! `[plant] start_integrator`: with `carry` a rollout starts with the
//! integral homing left; with `mean` with the running mean of what homing
//! has left (weight `MEAN_WEIGHT`), the first rollout alike. On the flow
//! model, where stiction makes what homing leaves scatter, the mean
//! scatters less.

use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::config::AffettoConfig;
use skillmem_robots::robot::affetto::start_integrator::MEAN_WEIGHT;
use skillmem_robots::robot::affetto::{AffettoRobot, StartIntegrator};
use skillmem_robots::robot::Robot;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::task::Task;

/// The integral sums homing left and the rollout started with.
type Start = ([f64; 6], [f64; 6]);

/// Each rollout's [`Start`] and MSE, for `n` PIDF-only rollouts of one
/// 1.6 s task.
fn starts(rule: StartIntegrator, n: usize) -> (Vec<Start>, Vec<f64>) {
    let robot = AffettoRobot::try_from(&AffettoConfig {
        start_integrator: rule,
        ..AffettoConfig::default()
    })
    .expect("valid config");
    let mut station = robot.station();
    let dmp = DmpConfig::default();
    let theta = Theta::zeros(6, dmp.params_per_dof());
    let mut builder = JobBuilder::new(robot.clone());
    let mut out = Vec::new();
    let mut mse = Vec::new();
    for _ in 0..n {
        let job = builder
            .build(&Task(vec![0.75, 1.6]), &theta, &dmp)
            .expect("valid task");
        mse.push(play(&mut station, &job.setup, job.run).expect("runs").mse());
        out.push(station.last_start_integral());
    }
    (out, mse)
}

fn sd(x: &[f64]) -> f64 {
    let m = x.iter().sum::<f64>() / x.len() as f64;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

#[test]
fn carry_starts_where_homing_left_and_mean_from_the_running_mean() {
    let n = 12;
    let (carry, carry_mse) = starts(StartIntegrator::Carry, n);
    let (mean, mean_mse) = starts(StartIntegrator::Mean, n);
    for (left, applied) in &carry {
        assert_eq!(left, applied);
    }
    // The first rollout is the same under both rules.
    assert_eq!(carry[0], mean[0]);
    assert_eq!(carry_mse[0], mean_mse[0]);
    for k in 1..n {
        let (left, applied) = mean[k];
        let before = mean[k - 1].1;
        for j in 0..6 {
            let want = before[j] + MEAN_WEIGHT * (left[j] - before[j]);
            assert!((applied[j] - want).abs() < 1e-9, "rollout {k} joint {j}");
        }
    }
    // The shoulder's start integral (joint 0, against gravity) scatters
    // less under the mean than what homing leaves it at.
    let left: Vec<f64> = mean[1..].iter().map(|(l, _)| l[0]).collect();
    let applied: Vec<f64> = mean[1..].iter().map(|(_, a)| a[0]).collect();
    eprintln!(
        "joint 0 start sum s.d.: left {:.1}, started with {:.1} (% · tick)",
        sd(&left),
        sd(&applied)
    );
    assert!(
        sd(&applied) < 0.6 * sd(&left),
        "joint 0: s.d. {} started with against {} left",
        sd(&applied),
        sd(&left)
    );
    // And the arm still tracks: no sag from a wrong integral.
    let mean_of = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    assert!(
        mean_of(&mean_mse) < 1.5 * mean_of(&carry_mse),
        "{mean_mse:?} vs {carry_mse:?}"
    );
}
