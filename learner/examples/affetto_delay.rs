//! The delay estimators on the simulated Affetto arm: task by task, the
//! paper's tracking lag on a rollout without feed-forward and the input →
//! output cross-correlation between the first two rollouts of the task's
//! ILC (the arm2 skill's method), beside the plant's own transport delay in
//! each rollout; then the Affetto skill's delay probe, five times.
//!
//! `cargo run --release -p skillmem-learner --example affetto_delay`

use skillmem_lab::delay::{estimate_delay, io_delay};
use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::ilc::IlcStep;
use skillmem_lab::runner::RolloutRunner;
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{MapCache, Theta};
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let spec = affetto_spec(0);
    let mut runner = LocalRunner::new(AffettoRobot::default(), spec.dmp.clone());
    let mut maps = MapCache::new(spec.dmp.clone());
    let zero = Theta::zeros(6, spec.dmp.params_per_dof());
    println!("shape  T_s   tracking_lag_ms  xcorr_r1r2_ms  plant_delay_ms(r1, r2)");
    for index in [1, 50, 100] {
        for t in [1.6, 5.0, 10.0, 20.0] {
            let task = Task(vec![ShapeFamily::shape_of_index(index), t]);
            let first = runner.rollout(&task, &zero)?;
            let dt = first.q.period_s();
            let max = (spec.ilc.max_delay_s / dt).round() as usize;
            let lag = estimate_delay(&first.q_ref, &first.q, max);
            let map = maps.get(first.q.len(), dt)?;
            let mut step = IlcStep::new(spec.ilc.window);
            let theta = step.update(&first, lag, &spec.ilc.gains, 1.0, map);
            let second = runner.rollout(&task, &theta)?;
            let ms = |d: Option<usize>| {
                d.map_or("–".into(), |d| format!("{:.0}", d as f64 * dt * 1e3))
            };
            println!(
                "#{index:<5} {t:<5} {:<16.0} {:<14} {:.0}, {:.0}",
                lag as f64 * dt * 1e3,
                ms(io_delay(&first, &second, max)),
                first.stats.plant_delay_s * 1e3,
                second.stats.plant_delay_s * 1e3
            );
        }
    }
    // The skill's probe, five times over (each on the averages of its repeats).
    let mut probes = Vec::new();
    for _ in 0..5 {
        let mut skill = Skill::new(affetto_spec(0))?;
        let d = skill.probe_delay(&mut runner)?;
        probes.push(d.map_or(f64::NAN, |d| d.seconds * 1e3));
    }
    println!("probe delay (5 probes of 8 bumps each, the skill's reading): {probes:.0?} ms");
    Ok(())
}
