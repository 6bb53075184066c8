//! Fig. 7: bootstrapping the arm2 skill memory (paper §III-A).
//!
//! Per repetition r (seed `s_r = splitmix64(seed + r)`, which seeds both the
//! hidden weights of the memory and the order of the training tasks):
//!
//! 1. the fixed **test set** — shapes #1, #25, #50, #75, #100 × loads 0, 1,
//!    2 kg (15 tasks) — is run with θ = PS(τ) and no ILC: `test_mse` is the
//!    mean over the set of the joint-space MSE (rad², mean over both joints
//!    and the 200 control samples); `zero_ffwd_mse` is the same with zero
//!    feed-forward;
//! 2. for n = 1..M a random **training task** (shape #i with i uniform in
//!    1..100, load uniform in [0, 2] kg) is learnt: θ₀ = PS(τ), ILC until the
//!    stop rule, consolidate (τ, θ*); `rollouts` is the number the ILC needed
//!    (the first with PS(τ) included), then the test set is run again.
//!
//! Outputs in the `--out` directory:
//! * `fig7.csv` — `rep,n,test_mse,zero_ffwd_mse,rollouts`, one row per
//!   repetition and n = 0..M (`rollouts` empty for n = 0);
//! * `fig7_tasks.csv` — per training task: shape, load, rollouts, first and
//!   best MSE, stop reason, delay used;
//! * `fig7.md` — the means per n and the figures of the acceptance checks.
//!
//! Repetitions run in parallel threads; the results do not depend on how many.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use skillmem_edge::robot::arm2::Arm2Robot;
use skillmem_edge::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::Theta;
use skillmem_shared::task::Task;

use super::arm2::{arm2_spec, Arm2Runner};
use crate::runner::RolloutRunner;
use crate::skill::{Skill, TaskReport};

/// Parameters of the experiment.
#[derive(Clone, Copy, Debug)]
pub struct Fig7Config {
    /// Repetitions.
    pub reps: usize,
    /// Training samples per repetition.
    pub samples: usize,
    /// Master seed.
    pub seed: u64,
    /// Overrides the skill's absolute MSE tolerance (rad²) when set.
    pub tolerance_mse: Option<f64>,
}

/// One repetition's results.
#[derive(Clone, Debug)]
pub struct RepResult {
    /// Repetition index.
    pub rep: usize,
    /// Its seed.
    pub seed: u64,
    /// `test_mse[n]` after n consolidated samples, n = 0..=M.
    pub test_mse: Vec<f64>,
    /// The training tasks, n = 1..=M.
    pub tasks: Vec<TaskReport>,
}

/// The whole experiment's results.
#[derive(Clone, Debug)]
pub struct Fig7Result {
    /// Mean test MSE with zero feed-forward.
    pub zero_ffwd_mse: f64,
    /// Per repetition.
    pub reps: Vec<RepResult>,
}

/// The fixed test set: shapes #1, #25, #50, #75, #100 × loads 0, 1, 2 kg.
#[must_use]
pub fn test_set() -> Vec<Task> {
    let mut tasks = Vec::new();
    for index in [1, 25, 50, 75, 100] {
        for load in [0.0, 1.0, 2.0] {
            tasks.push(Task(vec![ShapeFamily::shape_of_index(index), load]));
        }
    }
    tasks
}

/// SplitMix64: derives well-spread repetition seeds from one master seed.
#[must_use]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Makes the runner of one repetition: in process, or over edges.
pub type RunnerFactory<'a> = dyn Fn() -> Box<dyn RolloutRunner + Send> + Sync + 'a;

/// The in-process runner factory (`--edges 0`).
#[must_use]
pub fn in_process() -> Box<RunnerFactory<'static>> {
    Box::new(|| Box::new(Arm2Runner::new(Arm2Robot::default(), arm2_spec(0).dmp)))
}

/// Runs one repetition with a runner from `runners`.
pub fn run_rep(
    rep: usize,
    config: &Fig7Config,
    test: &[Task],
    runners: &RunnerFactory<'_>,
) -> anyhow::Result<RepResult> {
    let seed = splitmix64(config.seed.wrapping_add(rep as u64));
    let mut spec = arm2_spec(seed);
    if let Some(t) = config.tolerance_mse {
        spec.ilc.stop.tolerance_mse = t;
    }
    let mut runner = runners();
    let mut skill = Skill::new(spec)?;
    let mut order = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_7A5C);
    let mut test_mse = vec![mean(&skill.evaluate(runner.as_mut(), test)?)];
    let mut tasks = Vec::with_capacity(config.samples);
    for n in 1..=config.samples {
        let index = order.random_range(1..=100usize);
        let load = order.random_range(0.0..=2.0);
        let task = Task(vec![ShapeFamily::shape_of_index(index), load]);
        let report = skill
            .train(runner.as_mut(), &task)
            .with_context(|| format!("rep {rep}, training task {n}"))?;
        tasks.push(report);
        test_mse.push(mean(&skill.evaluate(runner.as_mut(), test)?));
    }
    Ok(RepResult {
        rep,
        seed,
        test_mse,
        tasks,
    })
}

/// Mean zero-feed-forward MSE over the test set.
pub fn zero_ffwd_mse(test: &[Task], runners: &RunnerFactory<'_>) -> anyhow::Result<f64> {
    let spec = arm2_spec(0);
    let mut runner = runners();
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let mse: Result<Vec<f64>, _> = test
        .iter()
        .map(|t| runner.rollout(t, &zero).map(|r| r.mse()))
        .collect();
    Ok(mean(&mse?))
}

/// Runs every repetition in process, `threads` at a time; `progress` is called as each ends.
pub fn run(
    config: &Fig7Config,
    threads: usize,
    progress: &(dyn Fn(&RepResult) + Sync),
) -> anyhow::Result<Fig7Result> {
    run_with(config, threads, in_process().as_ref(), progress)
}

/// Runs every repetition with runners from `runners`, `threads` at a time.
pub fn run_with(
    config: &Fig7Config,
    threads: usize,
    runners: &RunnerFactory<'_>,
    progress: &(dyn Fn(&RepResult) + Sync),
) -> anyhow::Result<Fig7Result> {
    let test = test_set();
    let zero = zero_ffwd_mse(&test, runners)?;
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let rep = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                if rep >= config.reps {
                    break;
                }
                let result = run_rep(rep, config, &test, runners);
                if let Ok(r) = &result {
                    progress(r);
                }
                results
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .push(result);
            });
        }
    });
    let mut reps = results
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .into_iter()
        .collect::<anyhow::Result<Vec<_>>>()?;
    reps.sort_by_key(|r| r.rep);
    Ok(Fig7Result {
        zero_ffwd_mse: zero,
        reps,
    })
}

/// Means over repetitions per n: (test_mse, rollouts).
#[must_use]
pub fn means(result: &Fig7Result) -> Vec<(f64, Option<f64>)> {
    let m = result.reps.first().map_or(0, |r| r.test_mse.len());
    (0..m)
        .map(|n| {
            let t = mean(
                &result
                    .reps
                    .iter()
                    .map(|r| r.test_mse[n])
                    .collect::<Vec<_>>(),
            );
            let rollouts = (n > 0).then(|| {
                mean(
                    &result
                        .reps
                        .iter()
                        .map(|r| r.tasks[n - 1].rollouts as f64)
                        .collect::<Vec<_>>(),
                )
            });
            (t, rollouts)
        })
        .collect()
}

/// Mean rollouts over training tasks `from..=to` (1-based) and repetitions.
#[must_use]
pub fn mean_rollouts(result: &Fig7Result, from: usize, to: usize) -> f64 {
    let v: Vec<f64> = result
        .reps
        .iter()
        .flat_map(|r| r.tasks.iter().skip(from - 1).take(to + 1 - from))
        .map(|t| t.rollouts as f64)
        .collect();
    mean(&v)
}

/// Writes `fig7.csv`, `fig7_tasks.csv` and `fig7.md` into `dir`.
pub fn write(result: &Fig7Result, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("rep,n,test_mse,zero_ffwd_mse,rollouts\n");
    let mut tasks =
        String::from("rep,n,shape,load_kg,rollouts,first_mse,best_mse,stop,delay_s,delay_source\n");
    for r in &result.reps {
        for (n, t) in r.test_mse.iter().enumerate() {
            let rollouts = if n == 0 {
                String::new()
            } else {
                r.tasks[n - 1].rollouts.to_string()
            };
            writeln!(
                csv,
                "{},{n},{t:e},{:e},{rollouts}",
                r.rep, result.zero_ffwd_mse
            )?;
        }
        for (i, t) in r.tasks.iter().enumerate() {
            writeln!(
                tasks,
                "{},{},{},{},{},{:e},{:e},{:?},{},{:?}",
                r.rep,
                i + 1,
                t.task.0[0],
                t.task.0[1],
                t.rollouts,
                t.first_mse,
                t.best_mse,
                t.reason,
                t.delay.seconds,
                t.delay.source
            )?;
        }
    }
    std::fs::write(dir.join("fig7.csv"), csv).context("cannot write fig7.csv")?;
    std::fs::write(dir.join("fig7_tasks.csv"), tasks).context("cannot write fig7_tasks.csv")?;
    let summary = summary(result);
    std::fs::write(dir.join("fig7.md"), &summary).context("cannot write fig7.md")?;
    Ok(summary)
}

/// The markdown summary: means per n and the acceptance figures.
#[must_use]
pub fn summary(result: &Fig7Result) -> String {
    let mut s = String::new();
    let z = result.zero_ffwd_mse;
    let _ = writeln!(
        s,
        "# Fig. 7 — arm2 bootstrapping ({} repetitions)\n",
        result.reps.len()
    );
    let _ = writeln!(s, "Zero feed-forward test MSE: {z:.4e} rad²\n");
    let _ = writeln!(
        s,
        "| n | mean test_mse (rad²) | / zero ffwd | mean rollouts |"
    );
    let _ = writeln!(s, "|---|---|---|---|");
    let m = means(result);
    for (n, (t, r)) in m.iter().enumerate() {
        let r = r.map_or(String::from("–"), |r| format!("{r:.1}"));
        let _ = writeln!(s, "| {n} | {t:.4e} | {:.4} | {r} |", t / z);
    }
    let samples = m.len().saturating_sub(1);
    if samples >= 15 {
        let early = mean_rollouts(result, 1, 3);
        let late = mean_rollouts(result, 11, 15);
        let _ = writeln!(s, "\nn = 0: test_mse / zero = {:.6}", m[0].0 / z);
        let _ = writeln!(s, "n = 10: test_mse / zero = {:.4}", m[10].0 / z);
        let _ = writeln!(
            s,
            "mean rollouts n = 1..3: {early:.2}; n = 11..15: {late:.2}; ratio {:.3}",
            late / early
        );
    }
    s
}
