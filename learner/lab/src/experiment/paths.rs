//! End-effector paths before and after learning (Fig. 5c–k and 8c–k): the
//! protocol both figures share, for any robot.
//!
//! A skill memory learns random training tasks (the skill's sampler, order
//! seeded like fig7's) one by one with ILC; for each shown shape the target
//! and the zero-feed-forward path are recorded first, then θ = PS(τ) is played
//! (no ILC) after each of the given sample counts. A path is the robot's
//! forward kinematics applied to the recorded joint angles, one point per
//! control sample; a panel's RMS is the mean squared distance from the
//! target's point at the same sample, rooted.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::robot::Robot;
use skillmem_shared::dmp::Theta;
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

use super::local::LocalRunner;
use crate::plot::paths::{PathCell, PathsChart};
use crate::runner::RolloutRunner;
use crate::skill::{Skill, SkillSpec};

/// The shapes of the panel's columns.
pub const SHAPES: [usize; 3] = [1, 50, 100];

/// One panel: a shape, a row kind and its path.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Shape index.
    pub shape: usize,
    /// Samples consolidated (0 for target and zero).
    pub samples: usize,
    /// `target`, `zero` or `learned`.
    pub kind: &'static str,
    /// (t s, point m) per control sample.
    pub path: Vec<(f64, Vec<f64>)>,
    /// RMS distance from the target, m (0 for the target).
    pub rms_m: f64,
}

/// What a path figure is made of.
pub struct PathSpec<'a, R: Robot> {
    /// The robot model.
    pub robot: R,
    /// The skill's settings (its memory seeded already).
    pub spec: SkillSpec,
    /// Draws a training task.
    pub sample: fn(&mut ChaCha8Rng) -> Task,
    /// The task shown for shape #i.
    pub task: &'a dyn Fn(usize) -> Task,
    /// The end effector's position (m) for one sample of joint angles.
    pub point: &'a dyn Fn(&[f64]) -> Vec<f64>,
    /// After how many samples PS(τ) is shown.
    pub samples: &'a [usize],
    /// Seed of the task order.
    pub seed: u64,
}

fn path(point: &dyn Fn(&[f64]) -> Vec<f64>, s: &Signal) -> Vec<(f64, Vec<f64>)> {
    (0..s.len())
        .map(|n| {
            let q: Vec<f64> = (0..s.channels()).map(|j| s.at(j, n)).collect();
            (n as f64 * s.period_s(), point(&q))
        })
        .collect()
}

fn rms(a: &[(f64, Vec<f64>)], b: &[(f64, Vec<f64>)]) -> f64 {
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|((_, p), (_, q))| p.iter().zip(q).map(|(x, y)| (x - y).powi(2)).sum::<f64>())
        .sum();
    (sum / a.len().max(1) as f64).sqrt()
}

/// Runs the protocol; panels in the order target, zero (per shape), then
/// learned per sample count and shape.
pub fn run<R: Robot>(p: PathSpec<'_, R>) -> anyhow::Result<Vec<Panel>> {
    let spec = p.spec;
    let mut runner = LocalRunner::new(p.robot, spec.dmp.clone());
    let mut order = crate::seeds::task_order(crate::seeds::rep_seed(p.seed, 0));
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let mut skill = Skill::new(spec)?;
    let mut panels = Vec::new();
    let played = |runner: &mut LocalRunner<R>, shape, samples, kind, theta: &Theta| {
        let r = runner.rollout(&(p.task)(shape), theta)?;
        let target = path(p.point, &r.q_ref);
        let actual = path(p.point, &r.q);
        let rms_m = rms(&target, &actual);
        anyhow::Ok((
            target,
            Panel {
                shape,
                samples,
                kind,
                path: actual,
                rms_m,
            },
        ))
    };
    for shape in SHAPES {
        let (target, zero_panel) = played(&mut runner, shape, 0, "zero", &zero)?;
        panels.push(Panel {
            shape,
            samples: 0,
            kind: "target",
            path: target,
            rms_m: 0.0,
        });
        panels.push(zero_panel);
    }
    let last = p.samples.iter().copied().max().unwrap_or(0);
    for n in 1..=last {
        let t = (p.sample)(&mut order);
        skill
            .train(&mut runner, &t)
            .with_context(|| format!("training task {n}"))?;
        if p.samples.contains(&n) {
            for shape in SHAPES {
                let theta = skill.memory().predict(&(p.task)(shape))?;
                panels.push(played(&mut runner, shape, n, "learned", &theta)?.1);
            }
        }
    }
    Ok(panels)
}

/// The plot: a row for zero feed-forward and one per sample count, a column
/// per shape; the paths projected on the coordinates `plane` (indices into
/// a point, named by `axes`).
#[must_use]
pub fn chart(
    panels: &[Panel],
    axes: &[&str],
    plane: [usize; 2],
    title: &str,
    samples: &[usize],
) -> PathsChart {
    let project = |path: &[(f64, Vec<f64>)]| -> Vec<(f64, f64)> {
        path.iter()
            .map(|(_, p)| (p[plane[0]], p[plane[1]]))
            .collect()
    };
    let find = |shape: usize, n: usize, kind: &str| {
        panels
            .iter()
            .find(|p| p.shape == shape && p.samples == n && p.kind == kind)
    };
    let row_samples: Vec<usize> = std::iter::once(0).chain(samples.iter().copied()).collect();
    let cells = row_samples
        .iter()
        .map(|&n| {
            SHAPES
                .iter()
                .map(|&shape| {
                    let kind = if n == 0 { "zero" } else { "learned" };
                    let played = find(shape, n, kind);
                    PathCell {
                        target: find(shape, 0, "target")
                            .map_or_else(Vec::new, |p| project(&p.path)),
                        played: played.map_or_else(Vec::new, |p| project(&p.path)),
                        rms_mm: played.map_or(f64::NAN, |p| p.rms_m * 1e3),
                    }
                })
                .collect()
        })
        .collect();
    PathsChart {
        title: format!("{title}: target (dashed) and played"),
        axes: [
            format!("{} (m)", axes[plane[0]]),
            format!("{} (m)", axes[plane[1]]),
        ],
        rows: row_samples
            .iter()
            .map(|&n| {
                if n == 0 {
                    "zero ffwd".to_string()
                } else {
                    format!("PS(τ) after {n}")
                }
            })
            .collect(),
        cols: SHAPES.iter().map(|s| format!("#{s}")).collect(),
        cells,
    }
}

/// Writes `<name>.csv` (`shape,samples,kind,t,` then `axes`), `<name>.md`
/// (the RMS distance per panel, mm, under `title`) and the plot
/// (`<name>.svg`, `<name>.png`, see [`chart`]) into `dir`; returns the summary.
pub fn write(
    panels: &[Panel],
    name: &str,
    axes: &[&str],
    plane: [usize; 2],
    title: &str,
    samples: &[usize],
    dir: &Path,
) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = format!("shape,samples,kind,t,{}\n", axes.join(","));
    for p in panels {
        for (t, point) in &p.path {
            write!(csv, "{},{},{},{t:.4}", p.shape, p.samples, p.kind)?;
            for v in point {
                write!(csv, ",{v:.6}")?;
            }
            writeln!(csv)?;
        }
    }
    std::fs::write(dir.join(format!("{name}.csv")), csv)
        .with_context(|| format!("cannot write {name}.csv"))?;
    let mut s = format!("# {title}\n\nRMS distance from the target, mm.\n\n| row |");
    for shape in SHAPES {
        write!(s, " #{shape} |")?;
    }
    writeln!(s)?;
    writeln!(s, "|---|{}", "---|".repeat(SHAPES.len()))?;
    for n in std::iter::once(0).chain(samples.iter().copied()) {
        if n == 0 {
            write!(s, "| zero feed-forward |")?;
        } else {
            write!(s, "| PS(τ) after {n} samples |")?;
        }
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
    std::fs::write(dir.join(format!("{name}.md")), &s)
        .with_context(|| format!("cannot write {name}.md"))?;
    crate::plot::save_or_warn(&chart(panels, axes, plane, title, samples), dir, name)?;
    Ok(s)
}
