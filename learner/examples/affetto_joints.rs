//! Affetto's joints one at a time: what the ILC's one gain per joint meets.
//!
//! 1. Each joint's response to the skill's probe pulse (θ's middle basis
//!    weight raised on that joint alone, on the probe's task, shape #50 at
//!    1.6 s): 8 pulse / zero pairs in the probe's order, averaged; the peak
//!    of Δu_j (kPa) and of Δq_j (%), the lag between the two peaks, the
//!    deconvolved peak of [`pulse_delay`] for that joint, and Δq_j after the
//!    pulse has passed (a step that stays: stiction holding the new pose);
//!    then every joint's Δq_i for each joint's pulse (the coupling a
//!    diagonal ILC gain ignores).
//! 2. The skill's ILC (its law, gains and probe delay) on one task from zero
//!    feed-forward for a fixed number of rollouts, each rollout's MSE split
//!    by joint (%²).
//!
//! ```sh
//! cargo run --release -p skillmem-learner --example affetto_joints -- [flow|smooth] [SHAPE] [DURATION_S] [ROLLOUTS] [FRICTION_SCALE]
//! ```
//!
//! (defaults: flow, #75, 1.6 s, 20 rollouts, the sourced friction; a
//! `FRICTION_SCALE` F is the flow model's `[plant] friction_scale`, its
//! seals' Coulomb and static friction × F; `docs/ilc.md` has its output).

use skillmem_lab::delay::pulse_delay;
use skillmem_lab::experiment::local;
use skillmem_lab::runner::{RolloutRunner, RunnerError};
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_robots::kind::{PlantConfig, PlantKind};
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

/// The probe's pulse height and pair count (`Skill::probe_delay`'s).
const PULSE: f64 = skillmem_lab::skill::PROBE_HEIGHT;
const PAIRS: usize = skillmem_lab::skill::PROBE_REPEATS;

/// A runner that prints each rollout's MSE by joint while `log` is set.
struct PerJoint {
    inner: Box<dyn RolloutRunner + Send>,
    log: bool,
    count: usize,
}

fn joint_mse(r: &RolloutRecord, j: usize) -> f64 {
    let n = r.q.len().max(1);
    (0..r.q.len())
        .map(|t| (r.q_ref.at(j, t) - r.q.at(j, t)).powi(2))
        .sum::<f64>()
        / n as f64
}

impl RolloutRunner for PerJoint {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let r = self.inner.rollout(task, theta)?;
        if self.log {
            self.count += 1;
            let per: Vec<String> = (0..r.q.channels())
                .map(|j| format!("{:7.2}", joint_mse(&r, j)))
                .collect();
            println!("{:<8} {:7.2} {}", self.count, r.mse(), per.join(" "));
        }
        Ok(r)
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let model: AffettoModel = match args.first() {
        Some(m) => m.parse().map_err(|e| anyhow::anyhow!("model {m:?}: {e}"))?,
        None => AffettoModel::default(),
    };
    let number = |i: usize, default: f64| -> anyhow::Result<f64> {
        args.get(i).map_or(Ok(default), |s| {
            s.parse()
                .map_err(|e| anyhow::anyhow!("argument {} {s:?}: {e}", i + 1))
        })
    };
    let shape = number(1, 75.0)? as usize;
    let duration = number(2, 1.6)?;
    let rollouts = number(3, 20.0)? as usize;
    let friction_scale = args.get(4).map(|_| number(4, 1.0)).transpose()?;
    anyhow::ensure!((1..=100).contains(&shape), "SHAPE must be 1..100");

    let spec = affetto_spec(0);
    let mut config = PlantConfig::of(PlantKind::Affetto);
    if let Some(arm) = config.affetto_arm_mut() {
        arm.model = model;
        arm.friction_scale = friction_scale;
    }
    config
        .validate()
        .map_err(|e| anyhow::anyhow!("FRICTION_SCALE: {e}"))?;
    let make = local::factory(&config, spec.dmp.clone())?;
    let mut runner = PerJoint {
        inner: make(),
        log: false,
        count: 0,
    };

    // 1. One joint's pulse at a time.
    let probe = spec.probe_task.clone().expect("the Affetto skill probes");
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let period = runner.rollout(&probe, &zero)?.q.period_s();
    let max = (spec.ilc.max_delay_s / period).round() as usize;
    let scale = friction_scale.map_or(String::new(), |f| format!(", friction × {f}"));
    println!(
        "{model} model{scale}; pulse on one joint at a time, {PAIRS} pairs on shape #50 at 1.6 s"
    );
    println!("joint  Δu peak (kPa)  Δq peak (%)  lag of the peaks (ms)  deconvolved peak (ms)  Δq at the end (%)");
    let mut coupling = Vec::with_capacity(spec.dof);
    for j in 0..spec.dof {
        let mut pulse = zero.clone();
        pulse.of_dof_mut(j)[spec.dmp.basis / 2] = PULSE * spec.dmp.k_s;
        let mut a = runner.rollout(&probe, &zero)?;
        let mut b = runner.rollout(&probe, &pulse)?;
        for i in 1..PAIRS {
            for pulsed in [i % 2 == 1, i % 2 == 0] {
                let r = runner.rollout(&probe, if pulsed { &pulse } else { &zero })?;
                let sum = if pulsed { &mut b } else { &mut a };
                for (x, y) in sum.q.as_mut_slice().iter_mut().zip(r.q.as_slice()) {
                    *x += y;
                }
            }
        }
        let w = 1.0 / PAIRS as f64;
        let n = a.q.len();
        let du = |t: usize| b.u_ffwd.at(j, t) - a.u_ffwd.at(j, t);
        let dq = |t: usize| w * (b.q.at(j, t) - a.q.at(j, t));
        let peak = |f: &dyn Fn(usize) -> f64| {
            (0..n)
                .max_by(|&x, &y| f(x).abs().total_cmp(&f(y).abs()))
                .unwrap_or(0)
        };
        let (tu, tq) = (peak(&du), peak(&dq));
        // pulse_delay skips the joints whose feed-forward did not change.
        let mut a_sum = a.clone();
        let mut b_sum = b.clone();
        a_sum.q.as_mut_slice().iter_mut().for_each(|x| *x *= w);
        b_sum.q.as_mut_slice().iter_mut().for_each(|x| *x *= w);
        let deconvolved = pulse_delay(&a_sum, &b_sum, max).map_or("–".to_string(), |d| {
            format!("{:.0}", d as f64 * period * 1e3)
        });
        println!(
            "{j:<6} {:<14.1} {:<12.2} {:<22.0} {:<22} {:.2}",
            du(tu),
            dq(tq),
            (tq as f64 - tu as f64) * period * 1e3,
            deconvolved,
            dq(n - 1)
        );
        // Every joint's answer to joint j's pulse: the signed Δq_i of
        // largest magnitude, %.
        coupling.push(
            (0..spec.dof)
                .map(|i| {
                    let d = |t: usize| w * (b.q.at(i, t) - a.q.at(i, t));
                    d((0..n)
                        .max_by(|&x, &y| d(x).abs().total_cmp(&d(y).abs()))
                        .unwrap_or(0))
                })
                .collect::<Vec<f64>>(),
        );
    }
    println!("\nΔq_i peak (%, signed) for a pulse on joint j: row j, column i");
    for (j, row) in coupling.iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|x| format!("{x:7.2}")).collect();
        println!("{j:<6} {}", cells.join(" "));
    }

    // 2. The skill's ILC, each rollout's MSE by joint.
    let mut spec = affetto_spec(0);
    spec.ilc.stop.tolerance_mse = 0.0;
    spec.ilc.stop.patience = usize::MAX;
    spec.ilc.stop.floor_margin = None;
    spec.ilc.stop.max_rollouts = rollouts;
    let mut skill = Skill::new(spec)?;
    skill.probe_delay(&mut runner)?;
    let task = Task(vec![ShapeFamily::shape_of_index(shape), duration]);
    println!("\nILC on shape #{shape} at {duration} s from zero feed-forward: MSE by joint (%²)");
    println!("rollout  all     joint 0 … 5");
    runner.log = true;
    let outcome = skill.optimize(&mut runner, &task)?;
    println!(
        "delay {:.0} ms ({:?}); the divergence guard halved the gains {} times",
        outcome.delay.seconds * 1e3,
        outcome.delay.source,
        outcome.gain_halvings
    );
    Ok(())
}
