//! The simulated Affetto arm under PIDF alone: tracking MSE per duration, and
//! the response to a feed-forward pulse (where the delay the ILC needs comes from).
//!
//! `cargo run --release -p skillmem-robots --example affetto_probe`

use std::borrow::Cow;

use skillmem_robots::job::JobBuilder;
use skillmem_robots::robot::affetto::{AffettoRobot, AffettoSetup};
use skillmem_robots::robot::Robot;
use skillmem_robots::rollout::RolloutRun;
use skillmem_robots::station::play;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::signal::Signal;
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
    // Pulse response: a slow task (shape 0, T = 26.6 s: the arm rests for the
    // first 0.5 s), a 60 kPa pulse for 3 ticks on one joint at t = 0.4 s,
    // against the same rollout without it (after a warm-up rollout, so that
    // both start alike).
    let task = Task(vec![0.0, 26.6]);
    let reference = robot.reference(&task)?;
    let (n, dt) = (robot.control_samples(&task), robot.control_period_s());
    let n0 = 12usize;
    let mut play_pulse = |pulse: Option<usize>| -> anyhow::Result<_> {
        let mut u = Signal::zeros(6, n, dt);
        if let Some(j) = pulse {
            for k in n0..n0 + 3 {
                u.set(j, k, 60.0);
            }
        }
        let run =
            RolloutRun::for_layout(robot.layout(), Cow::Borrowed(&reference), Cow::Owned(u), 1)?;
        Ok(play(&mut station, &AffettoSetup, run)?)
    };
    play_pulse(None)?;
    let base = play_pulse(None)?;
    for j in 0..6 {
        let r = play_pulse(Some(j))?;
        let d: Vec<f64> = (0..40)
            .map(|k| r.q.at(j, n0 + k) - base.q.at(j, n0 + k))
            .collect();
        let (kmax, peak) =
            d.iter().enumerate().fold(
                (0, 0.0f64),
                |(bk, bv), (k, &v)| {
                    if v > bv {
                        (k, v)
                    } else {
                        (bk, bv)
                    }
                },
            );
        let onset = d.iter().position(|v| *v > 0.1 * peak).unwrap_or(0);
        println!(
            "joint {j}: pulse response onset {:.0} ms, peak {:.0} ms ({peak:.2} %), transport delay {:.0} ms",
            onset as f64 * dt * 1e3,
            kmax as f64 * dt * 1e3,
            r.stats.plant_delay_s * 1e3
        );
    }
    Ok(())
}
