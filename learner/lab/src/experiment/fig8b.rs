//! Fig. 8b: grid search of the ILC's Gaussian window × gain factor on one
//! Affetto task (paper §III-B).
//!
//! For every cell (window w control steps, factor f): ILC alone from zero
//! feed-forward on τ = (shape #i, T), gains `k_P = f × 8 kPa/%` on every
//! joint (the paper's base gain; its factor 0.75 gives 6 kPa/%, the
//! skill's default on the flow model is 0.25, 2 kPa/%),
//! `k_D = 0`, the skill's stop rule, and one delay for the whole grid — the
//! skill's probe, measured once before the grid. Outputs in `--out`:
//!
//! * `fig8b.csv` — `window,gain_factor,final_mse,rollouts,diverged`:
//!   `final_mse` the best rollout's MSE (%², what ILC keeps), `rollouts` how
//!   many it ran, `diverged` whether the error ever grew past twice the best
//!   (the divergence guard halved the gains);
//! * `fig8b.md` — the grid as a table of `final_mse / PIDF-only` and the
//!   choice of defaults it supports;
//! * `fig8b.svg`, `fig8b.png` — the same grid as a heat map.
//!
//! Cells run in parallel threads, each with its own in-process runner.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_shared::task::Task;

use super::local::LocalRunner;
use crate::delay::DelayMethod;
use crate::plot::grid::{GridCell, GridChart};
use crate::skill::Skill;
use crate::skills::affetto::affetto_spec;

/// The paper's base ILC gain on Affetto, kPa per % of range.
pub const BASE_GAIN_KPA_PER_PCT: f64 = 8.0;

/// The grid.
#[derive(Clone, Debug)]
pub struct Fig8bConfig {
    /// The task: shape s and duration T, s.
    pub task: Task,
    /// Gaussian windows, control steps.
    pub windows: Vec<usize>,
    /// Gain factors (× [`BASE_GAIN_KPA_PER_PCT`]).
    pub factors: Vec<f64>,
    /// The simulated arm's pneumatics (with its PIDF gains).
    pub model: AffettoModel,
    /// The ILC's delay method instead of the skill's.
    pub delay_method: Option<DelayMethod>,
}

/// One cell's result.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Window, control steps.
    pub window: usize,
    /// Gain factor.
    pub factor: f64,
    /// Best MSE, %².
    pub final_mse: f64,
    /// PIDF-only MSE of the task (the first rollout), %².
    pub zero_mse: f64,
    /// Rollouts.
    pub rollouts: usize,
    /// The divergence guard fired.
    pub diverged: bool,
}

/// Runs the grid on `threads` threads; `progress` is called as cells end.
pub fn run(
    config: &Fig8bConfig,
    threads: usize,
    progress: &(dyn Fn(&Cell) + Sync),
) -> anyhow::Result<(f64, Vec<Cell>)> {
    // One delay for the whole grid: the skill's probe.
    let mut spec = affetto_spec(0);
    if let Some(m) = config.delay_method {
        anyhow::ensure!(
            m.probes(),
            "--delay-method {m}: fig8b runs its grid on one probed delay, so probe or probe-correlation"
        );
        super::set_delay_method(&mut spec, m)?;
    }
    let mut probe_runner = LocalRunner::new(AffettoRobot::of_model(config.model), spec.dmp.clone());
    let mut probe = Skill::new(spec.clone())?;
    let delay = probe
        .probe_delay(&mut probe_runner)?
        .context("the delay probe found no response")?;
    let grid: Vec<(usize, f64)> = config
        .windows
        .iter()
        .flat_map(|&w| config.factors.iter().map(move |&f| (w, f)))
        .collect();
    // In grid order (window-major), whatever the thread count.
    let cells = super::pool::run_all(
        grid.len(),
        threads,
        &|i| {
            let (window, factor) = grid[i];
            let mut spec = spec.clone();
            spec.ilc.window = window;
            spec.ilc.gains.kp = vec![factor * BASE_GAIN_KPA_PER_PCT; spec.dof];
            spec.ilc.fixed_delay_s = Some(delay.seconds);
            let mut runner =
                LocalRunner::new(AffettoRobot::of_model(config.model), spec.dmp.clone());
            let mut skill = Skill::new(spec)?;
            let out = skill.optimize(&mut runner, &config.task)?;
            Ok(Cell {
                window,
                factor,
                final_mse: out.best_mse(),
                zero_mse: out.mse[0],
                rollouts: out.rollouts(),
                diverged: out.gain_halvings > 0,
            })
        },
        progress,
    )?;
    Ok((delay.seconds, cells))
}

/// The heat map: rows the windows, columns the factors, cells best MSE /
/// PIDF-only (rollouts, `*` diverged).
#[must_use]
pub fn chart(config: &Fig8bConfig, delay_s: f64, cells: &[Cell]) -> GridChart {
    let row = |w: usize| config.windows.iter().position(|&x| x == w);
    let col = |f: f64| config.factors.iter().position(|&x| x == f);
    GridChart {
        title: "Fig. 8b — ILC's best MSE / PIDF-only (rollouts)".into(),
        subtitle: format!(
            "Affetto, shape s = {:.4}, T = {} s; delay {:.0} ms; * = divergence guard fired",
            config.task.0[0],
            config.task.0[1],
            delay_s * 1e3
        ),
        cols: (
            format!("gain factor (× {BASE_GAIN_KPA_PER_PCT} kPa/%)"),
            config.factors.iter().map(|f| f.to_string()).collect(),
        ),
        rows: (
            "Gaussian window (control steps)".into(),
            config.windows.iter().map(|w| w.to_string()).collect(),
        ),
        cells: cells
            .iter()
            .filter_map(|c| {
                Some(GridCell {
                    row: row(c.window)?,
                    col: col(c.factor)?,
                    ratio: c.final_mse / c.zero_mse,
                    count: c.rollouts,
                    flagged: c.diverged,
                })
            })
            .collect(),
    }
}

/// Writes `fig8b.csv`, `fig8b.md` and the plot into `dir`; returns the summary.
pub fn write(
    config: &Fig8bConfig,
    delay_s: f64,
    cells: &[Cell],
    dir: &Path,
) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("window,gain_factor,final_mse,rollouts,diverged\n");
    for c in cells {
        writeln!(
            csv,
            "{},{},{:e},{},{}",
            c.window, c.factor, c.final_mse, c.rollouts, c.diverged
        )?;
    }
    std::fs::write(dir.join("fig8b.csv"), csv).context("cannot write fig8b.csv")?;
    let mut s = String::new();
    writeln!(
        s,
        "# Fig. 8b — ILC window × gain factor, Affetto shape s = {:.4}, T = {} s\n",
        config.task.0[0], config.task.0[1]
    )?;
    writeln!(
        s,
        "ILC alone from zero feed-forward; k_P = factor × {BASE_GAIN_KPA_PER_PCT} kPa/% per joint, k_D = 0; delay {:.0} ms (the skill's probe) for every cell. Cells: best MSE / PIDF-only MSE (rollouts; * = the divergence guard fired).\n",
        delay_s * 1e3
    )?;
    write!(s, "| window \\ factor |")?;
    for f in &config.factors {
        write!(s, " {f} |")?;
    }
    writeln!(s)?;
    writeln!(s, "|---|{}", "---|".repeat(config.factors.len()))?;
    for &w in &config.windows {
        write!(s, "| {w} |")?;
        for &f in &config.factors {
            match cells.iter().find(|c| c.window == w && c.factor == f) {
                Some(c) => write!(
                    s,
                    " {:.4} ({}{}) |",
                    c.final_mse / c.zero_mse,
                    c.rollouts,
                    if c.diverged { "*" } else { "" }
                )?,
                None => write!(s, " – |")?,
            }
        }
        writeln!(s)?;
    }
    if let Some(best) = cells
        .iter()
        .filter(|c| !c.diverged)
        .min_by(|a, b| a.final_mse.total_cmp(&b.final_mse))
    {
        writeln!(
            s,
            "\nLowest error without divergence: window {}, factor {} ({:.4} × PIDF-only in {} rollouts).",
            best.window,
            best.factor,
            best.final_mse / best.zero_mse,
            best.rollouts
        )?;
    }
    std::fs::write(dir.join("fig8b.md"), &s).context("cannot write fig8b.md")?;
    crate::plot::save_or_warn(&chart(config, delay_s, cells), dir, "fig8b")?;
    Ok(s)
}
