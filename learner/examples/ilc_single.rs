//! ILC alone on one arm2 task from zero feed-forward: the MSE of every rollout.
//!
//! `cargo run --release -p skillmem-learner --example ilc_single -- [shape#=50] [load_kg=1] [rollouts=30] [kp_scale=1] [kd_factor=0] [window]`
//!
//! Runs the arm2 skill's ILC with the stop rule's tolerance and patience off,
//! so that it shows the whole convergence up to the rollout cap.

use skillmem_learner::experiment::local::LocalRunner;
use skillmem_learner::optimize::optimize;
use skillmem_learner::skills::arm2::arm2_spec;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{MapCache, Theta};
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: f64| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let index = arg(0, 50.0) as usize;
    let load = arg(1, 1.0);
    let mut spec = arm2_spec(0);
    spec.ilc.stop.max_rollouts = arg(2, 30.0) as usize;
    spec.ilc.stop.tolerance_mse = 0.0;
    spec.ilc.stop.patience = usize::MAX;
    let scale = arg(3, 1.0);
    let kd_factor = arg(4, 0.0);
    spec.ilc.gains.kp.iter_mut().for_each(|k| *k *= scale);
    spec.ilc.gains.kd = spec.ilc.gains.kp.iter().map(|k| k * kd_factor).collect();
    spec.ilc.window = arg(5, spec.ilc.window as f64) as usize;

    let mut runner = LocalRunner::new(Arm2Robot::default(), spec.dmp.clone());
    let mut maps = MapCache::new(spec.dmp.clone());
    let task = Task(vec![ShapeFamily::shape_of_index(index), load]);
    let theta0 = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let out = optimize(&mut runner, &task, theta0, &spec.ilc, &mut maps, None, None)?;
    let zero = out.mse[0];
    println!(
        "shape #{index}, load {load} kg: delay {} steps ({:.0} ms, {:?}), zero-ffwd MSE {zero:.3e} rad², gain halvings {}",
        out.delay.steps,
        out.delay.seconds * 1e3,
        out.delay.source,
        out.gain_halvings
    );
    for (j, m) in out.mse.iter().enumerate() {
        println!("{:>3}  {m:.3e}  {:.5}", j + 1, m / zero);
    }
    println!(
        "best {:.3e} rad² = {:.5} × zero-ffwd after {} rollouts; tip RMS {:.1} mm",
        out.best_mse(),
        out.best_mse() / zero,
        out.rollouts(),
        runner.robot().tip_rms_error(&out.best_record) * 1e3
    );
    let e = out.best_record.error();
    let seg = e.len() / 10;
    let rms: Vec<String> = (0..10)
        .map(|k| {
            let sq: f64 = (0..e.channels())
                .flat_map(|j| {
                    e.channel(j)[k * seg..(k + 1) * seg]
                        .iter()
                        .map(|x| x * x)
                        .collect::<Vec<_>>()
                })
                .sum();
            format!("{:.2}", (sq / (seg * e.channels()) as f64).sqrt() * 1e3)
        })
        .collect();
    println!(
        "best record: error RMS (mrad) per tenth of the rollout: {}",
        rms.join(" ")
    );
    if let Ok(path) = std::env::var("ILC_DUMP") {
        let r = &out.best_record;
        let mut s = String::from("t,e1,e2,uff1,uff2,ufb1,ufb2\n");
        for n in 0..r.q.len() {
            s += &format!(
                "{:.2},{:.5},{:.5},{:.3},{:.3},{:.3},{:.3}\n",
                n as f64 * r.q.period_s(),
                r.q_ref.at(0, n) - r.q.at(0, n),
                r.q_ref.at(1, n) - r.q.at(1, n),
                r.u_ffwd.at(0, n),
                r.u_ffwd.at(1, n),
                r.u_fb.at(0, n),
                r.u_fb.at(1, n)
            );
        }
        std::fs::write(path, s)?;
    }
    Ok(())
}
