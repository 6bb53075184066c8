//! Fig. 6: how far an ILC-optimised feed-forward carries over the shape
//! family (paper §III-A).
//!
//! At a fixed load (`--load`, default 1 kg), ILC alone from zero feed-forward
//! optimises θ* for shapes #1, #50 and #100 (the arm2 skill's settings); each
//! θ* is then played, without ILC, on all 100 shapes at that load, beside
//! zero feed-forward. Outputs in `--out`:
//!
//! * `fig6.csv` — `optimized_for,shape,mse`: `optimized_for` the shape index
//!   θ* was optimised for (`none` for zero feed-forward), `shape` the index
//!   it was played on (1–100), `mse` the joint-space tracking MSE (rad²);
//! * `fig6.md` — per θ*: its MSE on its own shape, where it is best, and on
//!   how many shapes it is worse than zero feed-forward;
//! * `fig6.svg`, `fig6.png` — every curve's MSE against the shape played
//!   (log scale), a marker on each θ*'s own shape.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use skillmem_robots::kind::PlantConfig;
use skillmem_robots::robot::arm2::config::Arm2Config;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::task::Task;

use super::local::factory;
use crate::plot::transfer::{Curve, TransferChart};
use crate::skill::Skill;
use crate::skills::arm2::arm2_spec;

/// The shapes whose θ* the figure shows.
pub const OPTIMIZED_FOR: [usize; 3] = [1, 50, 100];

/// The figure's numbers.
#[derive(Clone, Debug)]
pub struct Fig6Result {
    /// Load, kg.
    pub load_kg: f64,
    /// MSE of zero feed-forward on shapes #1..#100.
    pub zero: Vec<f64>,
    /// Per optimised shape: (its index, its ILC rollouts, MSE on shapes #1..#100).
    pub optimized: Vec<(usize, usize, Vec<f64>)>,
}

/// Runs the figure at `load_kg` on the arm2 of `arm`.
pub fn run(load_kg: f64, arm: &Arm2Config) -> anyhow::Result<Fig6Result> {
    let spec = arm2_spec(0);
    let make = factory(&PlantConfig::Arm2(*arm), spec.dmp.clone())?;
    let mut runner = make();
    let task = |i: usize| Task(vec![ShapeFamily::shape_of_index(i), load_kg]);
    let jobs = |theta: &Theta| {
        (1..=100)
            .map(|i| (task(i), theta.clone()))
            .collect::<Vec<_>>()
    };
    let mse = |runner: &mut dyn crate::runner::RolloutRunner,
               theta: &Theta|
     -> anyhow::Result<Vec<f64>> {
        runner
            .rollout_many(&jobs(theta))
            .into_iter()
            .map(|r| Ok(r?.mse()))
            .collect()
    };
    let zero = mse(
        runner.as_mut(),
        &Theta::zeros(spec.dof, spec.dmp.params_per_dof()),
    )?;
    let mut optimized = Vec::new();
    for index in OPTIMIZED_FOR {
        let mut skill = Skill::new(spec.clone())?;
        let out = skill
            .optimize(runner.as_mut(), &task(index))
            .with_context(|| format!("ILC on shape #{index}"))?;
        optimized.push((
            index,
            out.rollouts(),
            mse(runner.as_mut(), &out.best_theta)?,
        ));
    }
    Ok(Fig6Result {
        load_kg,
        zero,
        optimized,
    })
}

/// The plot: zero feed-forward and each θ*, MSE per shape.
#[must_use]
pub fn chart(result: &Fig6Result) -> TransferChart {
    let points = |m: &[f64]| -> Vec<(f64, f64)> {
        m.iter()
            .enumerate()
            .map(|(i, v)| ((i + 1) as f64, *v))
            .collect()
    };
    let mut curves = vec![Curve {
        label: "zero feed-forward".into(),
        own: None,
        points: points(&result.zero),
    }];
    curves.extend(result.optimized.iter().map(|(index, _, m)| Curve {
        label: format!("θ* optimised for #{index}"),
        own: Some(*index),
        points: points(m),
    }));
    TransferChart {
        title: format!(
            "Fig. 6 — one optimised feed-forward on all 100 shapes, arm2 at {} kg",
            result.load_kg
        ),
        y_desc: "joint tracking MSE (rad²)".into(),
        curves,
    }
}

/// Writes `fig6.csv`, `fig6.md` and the plot into `dir`; returns the summary.
pub fn write(result: &Fig6Result, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("optimized_for,shape,mse\n");
    for (i, m) in result.zero.iter().enumerate() {
        writeln!(csv, "none,{},{m:e}", i + 1)?;
    }
    for (index, _, mses) in &result.optimized {
        for (i, m) in mses.iter().enumerate() {
            writeln!(csv, "{index},{},{m:e}", i + 1)?;
        }
    }
    std::fs::write(dir.join("fig6.csv"), csv).context("cannot write fig6.csv")?;
    let mut s = String::new();
    writeln!(
        s,
        "# Fig. 6 — one optimised feed-forward on all 100 shapes, arm2 at {} kg\n",
        result.load_kg
    )?;
    writeln!(
        s,
        "| optimised for | ILC rollouts | MSE on its shape / zero ffwd | best on shape | shapes worse than zero ffwd | mean MSE / zero ffwd over all |"
    )?;
    writeln!(s, "|---|---|---|---|---|---|")?;
    for (index, rollouts, mses) in &result.optimized {
        let own = mses[index - 1] / result.zero[index - 1];
        let best = mses
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i + 1);
        let worse = mses.iter().zip(&result.zero).filter(|(m, z)| m > z).count();
        let ratio: f64 = mses
            .iter()
            .zip(&result.zero)
            .map(|(m, z)| m / z)
            .sum::<f64>()
            / mses.len() as f64;
        writeln!(
            s,
            "| #{index} | {rollouts} | {own:.4} | #{best} | {worse} | {ratio:.3} |"
        )?;
    }
    std::fs::write(dir.join("fig6.md"), &s).context("cannot write fig6.md")?;
    crate::plot::save_or_warn(&chart(result), dir, "fig6")?;
    Ok(s)
}
