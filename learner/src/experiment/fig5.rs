//! Fig. 5c–k: the arm2 tip's path for three shapes with zero feed-forward,
//! and with θ = PS(τ) after 2 and after 10 training samples (paper §III-A).
//!
//! A skill memory learns random training tasks (the fig7 sampler, seeded by
//! `--seed`) one by one with ILC; after 2 and after 10 consolidated samples,
//! shapes #1, #50 and #100 at the load `--load` are played with θ = PS(τ)
//! and no ILC. Outputs in `--out`:
//!
//! * `fig5.csv` — `shape,samples,kind,t,x,y`, one row per control sample:
//!   `kind` ∈ `target` (the reference's tip), `zero` (zero feed-forward),
//!   `learned` (PS(τ) after `samples` samples; `samples` is 0 for the other
//!   two), `t` in s, `x`, `y` the tip in m (shoulder at the origin, y up);
//! * `fig5.md` — the tip's RMS distance from the target per panel, in mm.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::plant::arm2::forward;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use super::bootstrap::splitmix64;
use super::local::LocalRunner;
use crate::runner::RolloutRunner;
use crate::skill::Skill;
use crate::skills::arm2::{arm2_spec, sample};

/// The shapes of the panel's columns.
pub const SHAPES: [usize; 3] = [1, 50, 100];
/// The sample counts of the panel's learned rows.
pub const SAMPLES: [usize; 2] = [2, 10];

/// One panel: a shape, a row kind and its tip path.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Shape index.
    pub shape: usize,
    /// Samples consolidated (0 for target and zero).
    pub samples: usize,
    /// `target`, `zero` or `learned`.
    pub kind: &'static str,
    /// (t s, x m, y m) per control sample.
    pub path: Vec<(f64, f64, f64)>,
    /// RMS distance from the target, m (0 for the target).
    pub rms_m: f64,
}

fn tip(robot: &Arm2Robot, r: &RolloutRecord, reference: bool) -> Vec<(f64, f64, f64)> {
    let l = robot.link_lengths();
    let s = if reference { &r.q_ref } else { &r.q };
    (0..s.len())
        .map(|n| {
            let p = forward([s.at(0, n), s.at(1, n)], l);
            (n as f64 * s.period_s(), p[0], p[1])
        })
        .collect()
}

/// Runs the figure: the memory seeded by `seed`, the load `load_kg`, with `robot`.
pub fn run(robot: Arm2Robot, load_kg: f64, seed: u64) -> anyhow::Result<Vec<Panel>> {
    let seed = splitmix64(seed);
    let spec = arm2_spec(seed);
    let mut runner = LocalRunner::new(robot.clone(), spec.dmp.clone());
    let mut skill = Skill::new(spec.clone())?;
    let mut order = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_7A5C);
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let task = |i: usize| Task(vec![ShapeFamily::shape_of_index(i), load_kg]);
    let mut panels = Vec::new();
    for shape in SHAPES {
        let r = runner.rollout(&task(shape), &zero)?;
        let target = tip(&robot, &r, true);
        panels.push(Panel {
            shape,
            samples: 0,
            kind: "target",
            path: target,
            rms_m: 0.0,
        });
        panels.push(Panel {
            shape,
            samples: 0,
            kind: "zero",
            path: tip(&robot, &r, false),
            rms_m: robot.tip_rms_error(&r),
        });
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
                panels.push(Panel {
                    shape,
                    samples: n,
                    kind: "learned",
                    path: tip(&robot, &r, false),
                    rms_m: robot.tip_rms_error(&r),
                });
            }
        }
    }
    Ok(panels)
}

/// Writes `fig5.csv` and `fig5.md` into `dir`; returns the summary.
pub fn write(panels: &[Panel], load_kg: f64, seed: u64, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("shape,samples,kind,t,x,y\n");
    for p in panels {
        for (t, x, y) in &p.path {
            writeln!(
                csv,
                "{},{},{},{t:.3},{x:.6},{y:.6}",
                p.shape, p.samples, p.kind
            )?;
        }
    }
    std::fs::write(dir.join("fig5.csv"), csv).context("cannot write fig5.csv")?;
    let mut s = String::new();
    writeln!(
        s,
        "# Fig. 5c–k — arm2 tip paths at {load_kg} kg (memory seed {seed})\n"
    )?;
    writeln!(s, "Tip RMS distance from the target, mm.\n")?;
    write!(s, "| row |")?;
    for shape in SHAPES {
        write!(s, " #{shape} |")?;
    }
    writeln!(s)?;
    writeln!(s, "|---|{}", "---|".repeat(SHAPES.len()))?;
    let rows: Vec<(&str, usize)> = std::iter::once(("zero feed-forward", 0))
        .chain(SAMPLES.iter().map(|&n| ("PS(τ)", n)))
        .collect();
    for (label, n) in rows {
        if n == 0 {
            write!(s, "| {label} |")?;
        } else {
            write!(s, "| {label} after {n} samples |")?;
        }
        for shape in SHAPES {
            let p = panels
                .iter()
                .find(|p| p.shape == shape && p.samples == n && p.kind != "target");
            match p {
                Some(p) => write!(s, " {:.1} |", p.rms_m * 1e3)?,
                None => write!(s, " – |")?,
            }
        }
        writeln!(s)?;
    }
    std::fs::write(dir.join("fig5.md"), &s).context("cannot write fig5.md")?;
    Ok(s)
}
