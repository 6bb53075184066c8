//! ILC alone on one Affetto task from zero feed-forward: the MSE of every
//! rollout, the delay used, and the ratio to the PIDF-only MSE.
//!
//! `cargo run --release -p skillmem-learner --example ilc_affetto -- [shape_index] [duration_s] [fixed_delay_ms] [kp]`

use skillmem_learner::experiment::local::LocalRunner;
use skillmem_learner::skill::Skill;
use skillmem_learner::skills::affetto::affetto_spec;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let index: usize = args.first().map_or(Ok(50), |a| a.parse())?;
    let duration: f64 = args.get(1).map_or(Ok(5.0), |a| a.parse())?;
    let mut spec = affetto_spec(0);
    if let Some(d) = args.get(2) {
        spec.ilc.fixed_delay_s = Some(d.parse::<f64>()? * 1e-3);
    }
    if let Some(k) = args.get(3) {
        spec.ilc.gains.kp = vec![k.parse()?; 6];
    }
    let mut runner = LocalRunner::new(AffettoRobot::default(), spec.dmp.clone());
    let mut skill = Skill::new(spec)?;
    let task = Task(vec![ShapeFamily::shape_of_index(index), duration]);
    let out = skill.optimize(&mut runner, &task)?;
    for (i, m) in out.mse.iter().enumerate() {
        println!(
            "rollout {:>2}: MSE {m:.4} %² ({:.4} × PIDF-only)",
            i + 1,
            m / out.mse[0]
        );
    }
    println!(
        "shape #{index}, T = {duration} s: best {:.4} %² = {:.4} × PIDF-only after {} rollouts ({:?}); delay {:.0} ms ({:?})",
        out.best_mse(),
        out.best_mse() / out.mse[0],
        out.rollouts(),
        out.reason,
        out.delay.seconds * 1e3,
        out.delay.source
    );
    Ok(())
}
