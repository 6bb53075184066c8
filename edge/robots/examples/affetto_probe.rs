//! The simulated Affetto arm under PIDF alone: tracking MSE per duration, and
//! the response to a feed-forward pulse (where the delay the ILC needs comes from).
//!
//! `cargo run --release -p skillmem-robots --example affetto_probe`

use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::Robot;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::task::Task;

fn main() -> anyhow::Result<()> {
    let robot = AffettoRobot::default();
    let dmp = DmpConfig {
        k_s: 400.0,
        ..DmpConfig::default()
    };
    let zero = Theta::zeros(6, dmp.params_per_dof());
    let mut builder = JobBuilder::new(robot.clone());
    let mut station = robot.station();
    println!("shape  T_s   mse_pct2  per_joint_mse  homing_rms  saturated");
    for t in [1.6, 5.0, 10.0, 26.6] {
        for s in [0.0, 0.5, 1.0] {
            let p = builder.build(&Task(vec![s, t]), &zero, &dmp)?;
            let r = play(&mut station, &p.setup, p.run)?;
            let per: Vec<String> = (0..6)
                .map(|j| {
                    let e: f64 = (0..r.q.len())
                        .map(|n| (r.q_ref.at(j, n) - r.q.at(j, n)).powi(2))
                        .sum::<f64>()
                        / r.q.len() as f64;
                    format!("{e:.1}")
                })
                .collect();
            println!(
                "{s:<6} {t:<5} {:<9.3} [{}]  {:.2}  {}",
                r.mse(),
                per.join(" "),
                r.stats.homing_rms,
                r.stats.saturated_ticks
            );
        }
    }
    // Pulse response: a rest task (long T, shape 0), +/- pulse of 60 kPa for
    // 3 ticks on each joint at t = 0.4 s, against the same rollout without it.
    let task = Task(vec![0.0, 26.6]);
    let base = {
        let p = builder.build(&task, &zero, &dmp)?;
        play(&mut station, &p.setup, p.run)?
    };
    let n0 = 12usize;
    for j in 0..6 {
        let p = builder.build(&task, &zero, &dmp)?;
        let mut run = p.run;
        // Write the pulse straight into the decoded feed-forward of the run.
        let mut u = run.record().u_ffwd.clone();
        for n in n0..n0 + 3 {
            u.set(j, n, 60.0);
        }
        let reference = p.setup;
        let prepared = skillmem_robots::rollout::RolloutRun::for_layout(
            robot.layout(),
            std::borrow::Cow::Owned(builder_reference(&robot, &task)?),
            std::borrow::Cow::Owned(u),
            1,
        )?;
        run = prepared;
        let r = play(&mut station, &reference, run)?;
        let d: Vec<f64> = (0..40)
            .map(|k| r.q.at(j, n0 + k) - base.q.at(j, n0 + k))
            .collect();
        let (kmax, peak) = d.iter().enumerate().fold((0, 0.0f64), |(bk, bv), (k, &v)| {
            if v.abs() > bv.abs() {
                (k, v)
            } else {
                (bk, bv)
            }
        });
        let onset = d
            .iter()
            .position(|v| v.abs() > 0.1 * peak.abs())
            .unwrap_or(0);
        let dt = robot.control_period_s() * 1e3;
        println!(
            "joint {j}: pulse response onset {:.0} ms, peak {:.0} ms ({peak:.2} %), delay {:.0} ms",
            onset as f64 * dt,
            kmax as f64 * dt,
            r.stats.plant_delay_s * 1e3
        );
    }
    Ok(())
}

fn builder_reference(
    robot: &AffettoRobot,
    task: &Task,
) -> anyhow::Result<skillmem_robots::trajectory::JointTrajectory> {
    Ok(robot.reference(task)?)
}
