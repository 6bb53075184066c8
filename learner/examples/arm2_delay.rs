//! The delay estimators on arm2 under both PID laws: the paper's tracking lag
//! on a PID-only rollout, and the input → output cross-correlation between
//! the first two rollouts of the task's ILC (the arm2 skill's method).
//!
//! `cargo run --release -p skillmem-learner --example arm2_delay`

use skillmem_lab::delay::{estimate_delay, io_delay};
use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::ilc::IlcStep;
use skillmem_lab::runner::RolloutRunner;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::control::pid::Derivative;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{MapCache, Theta};
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let spec = arm2_spec(0);
    let zero = Theta::zeros(2, spec.dmp.params_per_dof());
    println!("law          shape  load_kg  tracking_lag_ms  io_delay_ms");
    for (name, derivative) in [
        ("measurement", Derivative::Measurement),
        ("error", Derivative::Error),
    ] {
        let robot = Arm2Robot {
            derivative,
            ..Arm2Robot::default()
        };
        let mut runner = LocalRunner::new(robot, spec.dmp.clone());
        let mut maps = MapCache::new(spec.dmp.clone());
        for index in [1, 50, 100] {
            for load in [0.0, 1.0, 2.0] {
                let task = Task(vec![ShapeFamily::shape_of_index(index), load]);
                let first = runner.rollout(&task, &zero)?;
                let dt = first.q.period_s();
                let max = (spec.ilc.max_delay_s / dt).round() as usize;
                let lag = estimate_delay(&first.q_ref, &first.q, max);
                let map = maps.get(first.q.len(), dt)?;
                let mut step = IlcStep::new(spec.ilc.window);
                // The first update with the skill's usual shift (6 steps).
                let theta = step.update(&first, 6, &spec.ilc.gains, 1.0, map);
                let second = runner.rollout(&task, &theta)?;
                let io = io_delay(&first, &second, max);
                println!(
                    "{name:<12} #{index:<5} {load:<8} {:<16.0} {}",
                    lag as f64 * dt * 1e3,
                    io.map_or("–".into(), |d| format!("{:.0}", d as f64 * dt * 1e3))
                );
            }
        }
    }
    Ok(())
}
