//! Fig. 8c–k: Affetto's hand path for three shapes with zero feed-forward,
//! and with θ = PS(τ) after 2 and after 20 training samples (paper §III-B).
//!
//! The Affetto counterpart of [`super::fig5`]: a skill memory learns random
//! training tasks (the fig9 sampler, seeded by `--seed`); after 2 and 20
//! consolidated samples, shapes #1, #50, #100 at the duration `--duration`
//! are played with θ = PS(τ) and no ILC. The hand's path comes from the
//! kinematic chain applied to the joint angles the PIDF saw (after the
//! sensor filter). Outputs in `--out`:
//!
//! * `fig8ck.csv` — `shape,samples,kind,t,x,y,z`, one row per control sample
//!   (`kind` ∈ `target`, `zero`, `learned`; `samples` 0 for target and zero;
//!   the hand in m, base frame: x forward, y left, z up; the paths lie in the
//!   plane x = 0.20 m);
//! * `fig8ck.md` — the hand's RMS distance from the target per panel, in mm.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

use super::bootstrap::splitmix64;
use super::local::LocalRunner;
use crate::runner::RolloutRunner;
use crate::skill::Skill;
use crate::skills::affetto::{affetto_spec, sample};

/// The shapes of the panel's columns.
pub const SHAPES: [usize; 3] = [1, 50, 100];
/// The sample counts of the panel's learned rows.
pub const SAMPLES: [usize; 2] = [2, 20];

/// One panel: a shape, a row kind and the hand's path.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Shape index.
    pub shape: usize,
    /// Samples consolidated (0 for target and zero).
    pub samples: usize,
    /// `target`, `zero` or `learned`.
    pub kind: &'static str,
    /// (t s, x, y, z m) per control sample.
    pub path: Vec<(f64, [f64; 3])>,
    /// RMS distance from the target, m (0 for the target).
    pub rms_m: f64,
}

fn hand(robot: &AffettoRobot, s: &Signal) -> Vec<(f64, [f64; 3])> {
    (0..s.len())
        .map(|n| {
            let q: Vec<f64> = (0..s.channels()).map(|j| s.at(j, n)).collect();
            (n as f64 * s.period_s(), robot.hand_of_percent(&q))
        })
        .collect()
}

fn rms(a: &[(f64, [f64; 3])], b: &[(f64, [f64; 3])]) -> f64 {
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|((_, p), (_, q))| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>())
        .sum();
    (sum / a.len().max(1) as f64).sqrt()
}

fn panels_of(
    robot: &AffettoRobot,
    r: &RolloutRecord,
    shape: usize,
    samples: usize,
    kind: &'static str,
) -> Panel {
    let target = hand(robot, &r.q_ref);
    let path = hand(robot, &r.q);
    Panel {
        shape,
        samples,
        kind,
        rms_m: rms(&target, &path),
        path,
    }
}

/// Runs the figure: the memory seeded by `seed`, tasks of `duration_s`.
pub fn run(duration_s: f64, seed: u64) -> anyhow::Result<Vec<Panel>> {
    let robot = AffettoRobot::default();
    let seed = splitmix64(seed);
    let spec = affetto_spec(seed);
    let mut runner = LocalRunner::new(robot.clone(), spec.dmp.clone());
    let mut skill = Skill::new(spec.clone())?;
    let mut order = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_7A5C);
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let task = |i: usize| Task(vec![ShapeFamily::shape_of_index(i), duration_s]);
    let mut panels = Vec::new();
    for shape in SHAPES {
        let r = runner.rollout(&task(shape), &zero)?;
        panels.push(Panel {
            shape,
            samples: 0,
            kind: "target",
            path: hand(&robot, &r.q_ref),
            rms_m: 0.0,
        });
        panels.push(panels_of(&robot, &r, shape, 0, "zero"));
    }
    let last = SAMPLES.iter().copied().max().unwrap_or(0);
    for n in 1..=last {
        let t = sample(&mut order);
        skill
            .train(&mut runner, &t)
            .with_context(|| format!("training task {n}"))?;
        if SAMPLES.contains(&n) {
            for shape in SHAPES {
                let theta = skill.memory().predict(&task(shape))?;
                let r = runner.rollout(&task(shape), &theta)?;
                panels.push(panels_of(&robot, &r, shape, n, "learned"));
            }
        }
    }
    Ok(panels)
}

/// Writes `fig8ck.csv` and `fig8ck.md` into `dir`; returns the summary.
pub fn write(panels: &[Panel], duration_s: f64, seed: u64, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("shape,samples,kind,t,x,y,z\n");
    for p in panels {
        for (t, [x, y, z]) in &p.path {
            writeln!(
                csv,
                "{},{},{},{t:.4},{x:.6},{y:.6},{z:.6}",
                p.shape, p.samples, p.kind
            )?;
        }
    }
    std::fs::write(dir.join("fig8ck.csv"), csv).context("cannot write fig8ck.csv")?;
    let mut s = String::new();
    writeln!(
        s,
        "# Fig. 8c–k — Affetto hand paths, T = {duration_s} s (memory seed {seed})\n"
    )?;
    writeln!(
        s,
        "Hand RMS distance from the target, mm (joint angles after the sensor filter).\n"
    )?;
    writeln!(s, "| row | #1 | #50 | #100 |")?;
    writeln!(s, "|---|---|---|---|")?;
    for (label, n) in [
        ("zero feed-forward", 0),
        ("PS(τ) after 2 samples", 2),
        ("PS(τ) after 20 samples", 20),
    ] {
        write!(s, "| {label} |")?;
        for shape in SHAPES {
            match panels
                .iter()
                .find(|p| p.shape == shape && p.samples == n && p.kind != "target")
            {
                Some(p) => write!(s, " {:.1} |", p.rms_m * 1e3)?,
                None => write!(s, " – |")?,
            }
        }
        writeln!(s)?;
    }
    std::fs::write(dir.join("fig8ck.md"), &s).context("cannot write fig8ck.md")?;
    Ok(s)
}
