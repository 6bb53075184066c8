//! `experiment ilc`: ILC alone on one task from zero feed-forward.
//!
//! The skill's ILC (its law, gains, window, delay method and, unless
//! `rollouts` is given, its stop rule) on one task from θ₀ = 0, with a
//! fresh, untrained memory; for a skill that probes its delay, the probe
//! runs first (not counted). With `rollouts = N` the stop rule is off:
//! exactly N rollouts run (the tolerance at 0, no stall rule, the cap at N),
//! which shows the whole convergence.
//!
//! Outputs in `--out`: `ilc.csv` (`rollout,mse,ratio_to_first`, rollout
//! from 1, the first with zero feed-forward) and `ilc.md` (best MSE, stop
//! reason, delay and its source). With `--replay N`, ILC's best θ is then
//! played N more times: `replay.csv` (`replay,mse`) and, in `ilc.md`, that
//! distribution and the share of "the best of rollouts 1–10" that is luck
//! ([`super::replay`]).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use skillmem_shared::task::Task;

use crate::delay::DelayMethod;
use crate::optimize::{IlcLaw, IlcOutcome};
use crate::runner::RolloutRunner;
use crate::skill::Skill;
use crate::skills::SkillDef;

use super::replay;

/// What an ILC-alone run changes in the skill's ILC settings.
#[derive(Clone, Copy, Debug, Default)]
pub struct IlcOptions {
    /// Exactly this many rollouts, the stop rule off.
    pub rollouts: Option<usize>,
    /// The update law instead of the skill's.
    pub law: Option<IlcLaw>,
    /// A factor on the skill's gains k_P, k_D.
    pub gain_scale: Option<f64>,
    /// k_D = this × k_P (after `gain_scale`).
    pub kd_factor: Option<f64>,
    /// The Gaussian window, control steps.
    pub window: Option<usize>,
    /// A fixed delay, s, instead of the skill's estimate.
    pub fixed_delay_s: Option<f64>,
    /// The delay method instead of the skill's.
    pub delay_method: Option<DelayMethod>,
    /// The DMP's basis functions per DOF instead of the skill's (the
    /// runner must decode θ with the same).
    pub basis: Option<usize>,
}

/// Runs ILC alone on `task` with the skill's settings changed by `options`.
pub fn run(
    skill: &SkillDef,
    runner: &mut dyn RolloutRunner,
    task: &Task,
    options: &IlcOptions,
) -> anyhow::Result<IlcOutcome> {
    let mut spec = (skill.spec)(0);
    if let Some(law) = options.law {
        spec.ilc.law = law;
    }
    if let Some(f) = options.gain_scale {
        anyhow::ensure!(
            f > 0.0 && f.is_finite(),
            "--ilc-gain-scale must be positive, not {f}"
        );
        spec.ilc.gains = spec.ilc.gains.scaled(f);
    }
    if let Some(f) = options.kd_factor {
        anyhow::ensure!(
            f >= 0.0 && f.is_finite(),
            "--kd-factor must be ≥ 0, not {f}"
        );
        spec.ilc.gains.kd = spec.ilc.gains.kp.iter().map(|k| k * f).collect();
    }
    if let Some(w) = options.window {
        anyhow::ensure!(w >= 1, "--window must be at least 1 control step");
        spec.ilc.window = w;
    }
    if let Some(d) = options.fixed_delay_s {
        anyhow::ensure!(
            (0.0..=spec.ilc.max_delay_s).contains(&d),
            "--delay-ms must lie in 0..={} ms, not {}",
            spec.ilc.max_delay_s * 1e3,
            d * 1e3
        );
        spec.ilc.fixed_delay_s = Some(d);
    }
    if let Some(m) = options.delay_method {
        anyhow::ensure!(
            options.fixed_delay_s.is_none(),
            "--delay-method and --delay-ms: a fixed delay measures nothing, give one of them"
        );
        super::set_delay_method(&mut spec, m)?;
    }
    spec.dmp = skill.dmp(options.basis);
    if let Some(n) = options.rollouts {
        anyhow::ensure!(n >= 1, "--rollouts must be at least 1");
        spec.ilc.stop.tolerance_mse = 0.0;
        spec.ilc.stop.patience = usize::MAX;
        spec.ilc.stop.floor_margin = None;
        spec.ilc.stop.max_rollouts = n;
    }
    spec.space.validate(task).with_context(|| {
        format!(
            "task {:?} is not in the {} skill's space",
            task.0, skill.name
        )
    })?;
    let mut s = Skill::new(spec)?;
    Ok(s.optimize(runner, task)?)
}

/// The MSE of `n` more rollouts of the outcome's best θ, in order.
pub fn replay_best(
    runner: &mut dyn RolloutRunner,
    task: &Task,
    outcome: &IlcOutcome,
    n: usize,
) -> anyhow::Result<Vec<f64>> {
    (0..n)
        .map(|i| {
            runner
                .rollout(task, &outcome.best_theta)
                .map(|r| r.mse())
                .with_context(|| format!("replay {} of the best θ failed", i + 1))
        })
        .collect()
}

/// The best MSE among rollouts `1..=k` (1-based; all of them when `k` is
/// larger than the count).
#[must_use]
pub fn best_of_first(outcome: &IlcOutcome, k: usize) -> f64 {
    outcome
        .mse
        .iter()
        .take(k)
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// Writes `ilc.csv` and `ilc.md` (and `replay.csv` when `replays` is not
/// empty) into `dir`; returns the markdown.
pub fn write(
    skill: &SkillDef,
    what: &str,
    task: &Task,
    outcome: &IlcOutcome,
    replays: &[f64],
    dir: &Path,
) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let first = outcome.mse.first().copied().unwrap_or(f64::NAN);
    let mut csv = String::from("rollout,mse,ratio_to_first\n");
    for (i, m) in outcome.mse.iter().enumerate() {
        writeln!(csv, "{},{:e},{:e}", i + 1, m, m / first)?;
    }
    let path = dir.join("ilc.csv");
    std::fs::write(&path, csv).with_context(|| format!("cannot write {}", path.display()))?;
    let unit = skill.mse_unit;
    let n = outcome.rollouts();
    let best = outcome.best_mse();
    let mut s = String::new();
    writeln!(s, "# ILC alone — {what}, τ = {:?}\n", task.0)?;
    writeln!(
        s,
        "From zero feed-forward, the {} skill's ILC; MSE in {unit}. {n} rollouts, stopped by {:?}; delay {:.0} ms ({:?}); the divergence guard halved the gains {} times.\n",
        skill.name,
        outcome.reason,
        outcome.delay.seconds * 1e3,
        outcome.delay.source,
        outcome.gain_halvings
    )?;
    writeln!(
        s,
        "* first (zero feed-forward): {first:.4e}\n* best: {best:.4e} = {:.4} × first\n* best of rollouts 1–10: {:.4e} ({:.2} × the best of all)",
        best / first,
        best_of_first(outcome, 10),
        best_of_first(outcome, 10) / best
    )?;
    if !replays.is_empty() {
        let mut csv = String::from("replay,mse\n");
        for (i, m) in replays.iter().enumerate() {
            writeln!(csv, "{},{:e}", i + 1, m)?;
        }
        let path = dir.join("replay.csv");
        std::fs::write(&path, csv).with_context(|| format!("cannot write {}", path.display()))?;
        let [mean, median, least, most] = replay::summary(replays);
        // "The best of all": as many draws as the run had rollouts, at least 10.
        let all = n.max(10);
        let (b10, b_all) = (
            replay::expected_best_of(replays, 10),
            replay::expected_best_of(replays, all),
        );
        writeln!(
            s,
            "\n## The best θ played {} more times\n\n* MSE: mean {mean:.4e} ({:.2} × the best), median {median:.4e}, least {least:.4e}, largest {most:.4e}\n* the least of 10 draws from these, on average: {b10:.4e}; of {all}: {b_all:.4e}; ratio {:.2}\n* P(least of 10 ≤ 1.25 × least of {all}) = {:.2}\n\nAn ILC converged on its first rollout would show \"the best of rollouts 1–10 / the best of all\" distributed so: luck of the plant's scatter, not the law.",
            replays.len(),
            mean / best,
            b10 / b_all,
            replay::prob_best_within(replays, 10, all, 1.25)
        )?;
    }
    let path = dir.join("ilc.md");
    std::fs::write(&path, &s).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(s)
}
