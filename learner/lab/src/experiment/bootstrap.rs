//! The bootstrapping experiment of the paper's Fig. 7 and Fig. 9, for any
//! skill ([`Figure`]: a name, a title and a
//! [`SkillDef`]).
//!
//! Per repetition r (seed `s_r = splitmix64(seed + r)`, which seeds both the
//! hidden weights of the memory and the order of the training tasks):
//!
//! 1. the skill's fixed **test set** is run with θ = PS(τ) and no ILC:
//!    `test_mse` is the mean over the set of the joint-space MSE (mean over
//!    the joints and the control samples, in the skill's unit);
//!    `zero_ffwd_mse` is the same with zero feed-forward;
//! 2. for n = 1..M a random **training task** (the skill's sampler) is
//!    learnt: θ₀ = PS(τ), ILC until the stop rule, consolidate (τ, θ*);
//!    `rollouts` is the number the ILC needed (the first with PS(τ)
//!    included), then the test set is run again.
//!
//! 3. the **oracle**: on each test task, the skill's ILC alone from zero
//!    feed-forward with a fresh memory, run to convergence: all
//!    [`ORACLE_MAX_ROLLOUTS`] rollouts (no tolerance, no stall rule — on
//!    arm2's #25 at 2 kg the stall rule stopped it at rollout 8, 7.8× above
//!    what rollout 50 reaches): the best MSE ILC reaches on that very task,
//!    what a perfect memory could at most give as θ₀. Of
//!    [`BootstrapConfig::oracle_runs`] runs (default [`ORACLE_RUNS`], one
//!    after the other on one plant, the same for every repetition) the one
//!    whose best θ replays lowest in [`ORACLE_REPLAYS`] rollouts is the
//!    task's; its θ is played [`ORACLE_FRESH_REPLAYS`] times afresh (with
//!    one run, that many times and no choice), and `oracle_mse` is the mean
//!    of those replays over the test set, measured as `test_mse` is, one
//!    rollout of a θ. Fresh replays keep the choice's luck out, and ten of
//!    them average a θ's scatter as ten repetitions average `test_mse`.
//!    One run per task was too few where rollouts scatter: on the flow model
//!    one run of #50 at 1.6 s ended on a θ whose best rollout read 2.97 %²
//!    and whose replays 10.2, and the oracle's mean rose by 40 % with it
//!    (`docs/ilc.md`, "The oracle over three runs"). The least MSE of the
//!    runs is the luckiest of their `oracle_runs` × 50 rollouts (150 by
//!    default) where rollouts scatter (on the flow model up to 47 % of the
//!    PIDF-only MSE between two rollouts, `docs/plant.md`) and would set the
//!    reference below what any θ gives on average; the markdown shows it
//!    beside. The replay can also sit far above what ILC reached where the
//!    learned θ leaves the arm off its start pose (the flow model's 20 s
//!    tasks, 2.8–5.3 × their least; `docs/ilc.md`, "A learned θ can leave a
//!    joint stuck off its start pose"), so the markdown's table per n gives
//!    the test MSE against both. [`oracle_cached`] keeps it in the output
//!    folder (`oracle.json`) for the settings that made it.
//!
//! Outputs in the `--out` directory, for a figure named `F`:
//! * `F.csv` — `rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse`, one row
//!   per repetition and n = 0..M (`rollouts` empty for n = 0);
//! * `F_tasks.csv` — per training task: τ (one column per task axis),
//!   rollouts, first and best MSE, stop reason, delay used and its source;
//! * `F.md` — the means per n against zero and against the oracle (its
//!   replay and its least), the
//!   test MSE per test task after the last sample against its oracle, and
//!   the figures of the acceptance checks;
//! * `F.svg`, `F.png` — test MSE / zero feed-forward and rollouts against n,
//!   mean and 95 % band ([`crate::plot::bootstrap`]).
//!
//! Repetitions run in parallel threads; the results do not depend on how many.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use skillmem_shared::dmp::Theta;
use skillmem_shared::task::{AxisScale, Task};

pub use super::local::RunnerFactory;
use skillmem_robots::kind::{ConfigError, PlantConfig};

use crate::delay::DelayMethod;
use crate::optimize::IlcLaw;
use crate::plot::bootstrap::{BootstrapChart, Stat};
use crate::record::Recorder;
use crate::runner::RolloutRunner;
use crate::skill::{Skill, TaskReport};
use crate::skills::SkillDef;

/// A figure of this protocol: what it is called and which skill it learns.
#[derive(Clone, Copy, Debug)]
pub struct Figure {
    /// File stem of its outputs, e.g. `"fig7"`.
    pub name: &'static str,
    /// Title of its summary.
    pub title: &'static str,
    /// The skill.
    pub skill: &'static SkillDef,
    /// Training samples per repetition at the paper's protocol.
    pub samples: usize,
    /// Repetitions and samples of a `--quick` run.
    pub quick: (usize, usize),
}

/// Parameters of the experiment.
#[derive(Clone, Debug)]
pub struct BootstrapConfig {
    /// Repetitions.
    pub reps: usize,
    /// Training samples per repetition.
    pub samples: usize,
    /// Master seed.
    pub seed: u64,
    /// Overrides the skill's absolute MSE tolerance (in the skill's unit: rad²
    /// for arm2, %² for Affetto) when set.
    pub tolerance_mse: Option<f64>,
    /// Overrides the skill's ILC update law when set.
    pub law: Option<IlcLaw>,
    /// Overrides the stop rule's stall rule when set: (patience, min_gain).
    pub stall: Option<(usize, f64)>,
    /// The paper's memory: every task axis scaled linearly, H = 50, λ = 1e-3.
    pub linear_input: bool,
    /// Overrides the scale of the duration axis (Affetto) when set.
    pub duration_scale: Option<AxisScale>,
    /// Overrides the memory's hidden units H when set.
    pub hidden: Option<usize>,
    /// Overrides the memory's ridge λ when set.
    pub ridge: Option<f64>,
    /// Overrides the memory's lead, s, when set (0: none, θ as played).
    pub lead_s: Option<f64>,
    /// Scales the skill's ILC gains (training and oracle) when set.
    pub ilc_gain_scale: Option<f64>,
    /// Overrides the DMP's basis functions per DOF, K (training, oracle and
    /// the runners' decoding) when set.
    pub basis: Option<usize>,
    /// Sets the stop rule's floor margin (training tasks) when set.
    pub floor_margin: Option<f64>,
    /// Overrides the ILC's delay method (training and oracle) when set.
    pub delay_method: Option<DelayMethod>,
    /// The stop rule before issue 15 (training tasks): 3 rollouts without
    /// 1 % progress, no floor rule; before the other overrides.
    pub legacy_stop: bool,
    /// Keeps each repetition's memory durable in `<dir>/rep<r>` when set
    /// (the same consolidations, journalled).
    pub memory_dir: Option<std::path::PathBuf>,
    /// Independent ILC runs per test task in the oracle (≥ 1).
    pub oracle_runs: usize,
}

impl BootstrapConfig {
    /// `reps` × `samples` under master `seed`, every setting the skill's.
    #[must_use]
    pub fn new(reps: usize, samples: usize, seed: u64) -> Self {
        Self {
            reps,
            samples,
            seed,
            tolerance_mse: None,
            law: None,
            stall: None,
            linear_input: false,
            duration_scale: None,
            hidden: None,
            ridge: None,
            lead_s: None,
            ilc_gain_scale: None,
            basis: None,
            floor_margin: None,
            delay_method: None,
            legacy_stop: false,
            memory_dir: None,
            oracle_runs: ORACLE_RUNS,
        }
    }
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
    /// Each test task's MSE with θ = PS(τ) after the last sample.
    pub final_test: Vec<f64>,
}

/// The whole experiment's results.
#[derive(Clone, Debug)]
pub struct BootstrapResult {
    /// The figure.
    pub figure: Figure,
    /// Mean test MSE with zero feed-forward.
    pub zero_ffwd_mse: f64,
    /// Each test task's oracle (module doc).
    pub oracle: Vec<OracleTask>,
    /// Per repetition.
    pub reps: Vec<RepResult>,
}

pub use crate::seeds::{rep_seed, splitmix64, task_order};

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// The in-process runner factory (`--edges 0`) of the figure's skill, on
/// the robot `plant` makes (the skill's plant, with its settings), decoding
/// θ with [`SkillDef::dmp`](crate::skills::SkillDef::dmp).
pub fn in_process(
    figure: &Figure,
    plant: &PlantConfig,
    basis: Option<usize>,
) -> Result<Box<RunnerFactory<'static>>, ConfigError> {
    super::local::factory(plant, figure.skill.dmp(basis))
}

/// Runs one repetition with a runner from `runners`.
pub fn run_rep(
    figure: &Figure,
    rep: usize,
    config: &BootstrapConfig,
    test: &[Task],
    runners: &RunnerFactory<'_>,
    on_task: &(dyn Fn() + Sync),
    recorder: Option<&Recorder>,
) -> anyhow::Result<RepResult> {
    let seed = rep_seed(config.seed, rep);
    let mut spec = (figure.skill.spec)(seed);
    if let Some(t) = config.tolerance_mse {
        spec.ilc.stop.tolerance_mse = t;
    }
    if let Some(law) = config.law {
        spec.ilc.law = law;
    }
    if let Some(f) = config.ilc_gain_scale {
        spec.ilc.gains = spec.ilc.gains.scaled(f);
    }
    spec.dmp = figure.skill.dmp(config.basis);
    if let Some(m) = config.delay_method {
        super::set_delay_method(&mut spec, m)?;
    }
    if config.legacy_stop {
        spec.ilc.stop.patience = LEGACY_PATIENCE;
        spec.ilc.stop.min_gain = LEGACY_MIN_GAIN;
        spec.ilc.stop.floor_margin = None;
    }
    if let Some(m) = config.floor_margin {
        spec.ilc.stop.floor_margin = Some(m);
    }
    if let Some((patience, min_gain)) = config.stall {
        spec.ilc.stop.patience = patience;
        spec.ilc.stop.min_gain = min_gain;
    }
    if config.linear_input {
        spec.space = spec.space.linear();
        let paper = crate::skill_memory::MemoryConfig::default();
        spec.memory.hidden = paper.hidden;
        spec.memory.ridge = paper.ridge;
        spec.memory.lead = paper.lead;
    }
    if let Some(scale) = config.duration_scale {
        spec.space = spec
            .space
            .with_scale("duration_s", scale)
            .context("--duration-input: the skill's duration axis")?;
    }
    if let Some(h) = config.hidden {
        spec.memory.hidden = h;
    }
    if let Some(r) = config.ridge {
        spec.memory.ridge = r;
    }
    if let Some(s) = config.lead_s {
        spec.memory.lead = (s > 0.0).then(|| (figure.skill.lead)(s));
    }
    let mut runner = match recorder {
        Some(r) => r.runner(Some(rep), runners()),
        None => runners(),
    };
    let mut skill = match &config.memory_dir {
        Some(dir) => {
            let dir = dir.join(format!("rep{rep}"));
            anyhow::ensure!(
                std::fs::read_dir(&dir).map_or(true, |mut d| d.next().is_none()),
                "{}: not empty (--save-memory writes new memory directories)",
                dir.display()
            );
            Skill::open(spec, &dir)
                .with_context(|| format!("memory directory {}", dir.display()))?
                .0
        }
        None => Skill::new(spec)?,
    };
    let mut order = task_order(seed);
    let mut last = skill.evaluate(runner.as_mut(), test)?;
    let mut test_mse = vec![mean(&last)];
    let mut tasks = Vec::with_capacity(config.samples);
    for n in 1..=config.samples {
        let task = (figure.skill.sample)(&mut order);
        let report = skill
            .train(runner.as_mut(), &task)
            .with_context(|| format!("rep {rep}, training task {n}"))?;
        if let Some(r) = recorder {
            r.task(rep, n, &report);
        }
        tasks.push(report);
        last = skill.evaluate(runner.as_mut(), test)?;
        test_mse.push(mean(&last));
        on_task();
    }
    Ok(RepResult {
        rep,
        seed,
        test_mse,
        tasks,
        final_test: last,
    })
}

/// The stall rule before issue 15 (`--legacy-stop`): 3 rollouts without
/// 1 % progress of the best.
pub const LEGACY_PATIENCE: usize = 3;
/// The legacy stall rule's progress that counts.
pub const LEGACY_MIN_GAIN: f64 = 0.01;

/// The skill's settings for an oracle run: `law` (or the skill's), its
/// gains times `gain_scale`, `basis` DMP basis functions per DOF (or the
/// skill's), `delay_method` (or the skill's; one it cannot use is left
/// out here and refused by [`run_with`] before anything runs), no tolerance, no floor rule, exactly
/// [`ORACLE_MAX_ROLLOUTS`] rollouts (no stall rule).
#[must_use]
pub fn oracle_spec(
    figure: &Figure,
    law: Option<IlcLaw>,
    gain_scale: Option<f64>,
    basis: Option<usize>,
    delay_method: Option<DelayMethod>,
) -> crate::skill::SkillSpec {
    let mut spec = (figure.skill.spec)(0);
    spec.dmp = figure.skill.dmp(basis);
    if let Some(m) = delay_method {
        let _ = spec.set_delay_method(m);
    }
    if let Some(law) = law {
        spec.ilc.law = law;
    }
    if let Some(f) = gain_scale {
        spec.ilc.gains = spec.ilc.gains.scaled(f);
    }
    spec.ilc.stop.tolerance_mse = 0.0;
    spec.ilc.stop.patience = usize::MAX;
    spec.ilc.stop.floor_margin = None;
    spec.ilc.stop.max_rollouts = ORACLE_MAX_ROLLOUTS;
    spec
}

/// One test task's oracle: what ILC alone from zero feed-forward reaches on
/// it, in the skill's MSE unit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OracleTask {
    /// The least MSE of the [`ORACLE_MAX_ROLLOUTS`] rollouts of any of its runs.
    pub best: f64,
    /// The mean MSE of [`ORACLE_FRESH_REPLAYS`] rollouts of the chosen run's
    /// best θ: the MSE ILC's converged θ gives, measured as `test_mse` is
    /// (module doc). With more than one run they are played after the
    /// choice, so that the choice's luck does not enter.
    pub replayed: f64,
    /// The delay the chosen run's ILC used, s (on Affetto the skill's probe).
    pub delay_s: f64,
    /// Each run's best θ replayed [`ORACLE_REPLAYS`] times (mean), in run
    /// order; the chosen run is the least. With one run, `[replayed]`, the
    /// mean of [`ORACLE_FRESH_REPLAYS`].
    #[serde(default)]
    pub runs: Vec<f64>,
    /// The chosen run's index in `runs`.
    #[serde(default)]
    pub chosen: usize,
}

/// An oracle cached on disk: the settings that made it, the test set and
/// the oracle per test task.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct OracleCache {
    key: String,
    test: Vec<Task>,
    oracle: Vec<OracleTask>,
}

/// [`oracle`], read from `path` when it was made with the same `key` (the
/// settings of the plant and the ILC, in words) and test set, else run and
/// written there. A file that does not parse or was made otherwise is
/// replaced; `notice` hears which.
pub fn oracle_cached(
    figure: &Figure,
    config: &BootstrapConfig,
    test: &[Task],
    runners: &RunnerFactory<'_>,
    path: &Path,
    key: &str,
    notice: &dyn Fn(&str),
) -> anyhow::Result<Vec<OracleTask>> {
    if let Ok(text) = std::fs::read_to_string(path) {
        match serde_json::from_str::<OracleCache>(&text) {
            Ok(c) if c.key == key && c.test == test => {
                notice(&format!("oracle read from {}", path.display()));
                return Ok(c.oracle);
            }
            _ => notice(&format!(
                "{} was made with other settings: running the oracle",
                path.display()
            )),
        }
    }
    let oracle = oracle(figure, config, test, runners)?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let cache = OracleCache {
        key: key.to_string(),
        test: test.to_vec(),
        oracle: oracle.clone(),
    };
    std::fs::write(path, serde_json::to_string_pretty(&cache)?)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(oracle)
}

/// Most rollouts of an oracle run.
pub const ORACLE_MAX_ROLLOUTS: usize = 50;

/// Rollouts of each run's best θ after the run, for the choice among
/// several runs (module doc).
pub const ORACLE_REPLAYS: usize = 3;

/// Rollouts of the chosen θ after the choice (of the one run's θ when there
/// is one): `oracle_mse`'s, as many as the paper's repetitions that average
/// a `test_mse` (module doc).
pub const ORACLE_FRESH_REPLAYS: usize = 10;

/// Independent ILC runs per test task in an oracle (module doc): the
/// default of [`BootstrapConfig::oracle_runs`].
pub const ORACLE_RUNS: usize = 3;

/// The oracle of every test task (module doc), with the figure's skill and
/// `config`'s law: [`BootstrapConfig::oracle_runs`] runs per task on one
/// runner, one after the other (the plant goes on from run to run).
pub fn oracle(
    figure: &Figure,
    config: &BootstrapConfig,
    test: &[Task],
    runners: &RunnerFactory<'_>,
) -> anyhow::Result<Vec<OracleTask>> {
    anyhow::ensure!(
        config.oracle_runs >= 1,
        "oracle_runs is 0: the oracle needs at least one run per task"
    );
    let spec = oracle_spec(
        figure,
        config.law,
        config.ilc_gain_scale,
        config.basis,
        config.delay_method,
    );
    let mut runner = runners();
    let replay = |runner: &mut (dyn RolloutRunner + Send), task: &Task, theta: &Theta, n| {
        let mut sum = 0.0;
        for _ in 0..n {
            sum += runner
                .rollout(task, theta)
                .with_context(|| format!("oracle replay of {:?}", task.0))?
                .mse();
        }
        anyhow::Ok(sum / n as f64)
    };
    // One run needs no choice: its θ is replayed for the oracle only.
    let choice_replays = if config.oracle_runs > 1 {
        ORACLE_REPLAYS
    } else {
        ORACLE_FRESH_REPLAYS
    };
    test.iter()
        .map(|task| {
            let mut best = f64::INFINITY;
            let mut runs = Vec::with_capacity(config.oracle_runs);
            let mut chosen: Option<(usize, f64, Theta, f64)> = None;
            for run in 0..config.oracle_runs {
                let mut skill = Skill::new(spec.clone())?;
                let out = skill
                    .optimize(runner.as_mut(), task)
                    .with_context(|| format!("oracle of {:?}, run {}", task.0, run + 1))?;
                best = best.min(out.best_mse());
                let replayed = replay(runner.as_mut(), task, &out.best_theta, choice_replays)?;
                runs.push(replayed);
                // A NaN replay (a rollout that diverged) is never the least.
                if chosen
                    .as_ref()
                    .is_none_or(|c| c.1.is_nan() || replayed < c.1)
                {
                    chosen = Some((run, replayed, out.best_theta, out.delay.seconds));
                }
            }
            let (chosen, least, theta, delay_s) = chosen.expect("at least one run");
            let replayed = if runs.len() > 1 {
                replay(runner.as_mut(), task, &theta, ORACLE_FRESH_REPLAYS)?
            } else {
                least
            };
            Ok(OracleTask {
                best,
                replayed,
                delay_s,
                runs,
                chosen,
            })
        })
        .collect()
}

/// Zero-feed-forward MSE of every test task.
pub fn zero_ffwd_tasks(
    figure: &Figure,
    test: &[Task],
    runners: &RunnerFactory<'_>,
) -> anyhow::Result<Vec<f64>> {
    zero_ffwd(figure, test, runners, None, None)
}

fn zero_ffwd(
    figure: &Figure,
    test: &[Task],
    runners: &RunnerFactory<'_>,
    recorder: Option<&Recorder>,
    basis: Option<usize>,
) -> anyhow::Result<Vec<f64>> {
    let spec = (figure.skill.spec)(0);
    let mut runner = match recorder {
        Some(r) => r.runner(None, runners()),
        None => runners(),
    };
    let zero = Theta::zeros(spec.dof, figure.skill.dmp(basis).params_per_dof());
    Ok(test
        .iter()
        .map(|t| runner.rollout(t, &zero).map(|r| r.mse()))
        .collect::<Result<Vec<_>, _>>()?)
}

/// Mean zero-feed-forward MSE over the test set, θ = 0 sized for
/// `basis` DMP basis functions per DOF (or the skill's).
pub fn zero_ffwd_mse(
    figure: &Figure,
    test: &[Task],
    runners: &RunnerFactory<'_>,
    recorder: Option<&Recorder>,
    basis: Option<usize>,
) -> anyhow::Result<f64> {
    Ok(mean(&zero_ffwd(figure, test, runners, recorder, basis)?))
}

/// Runs every repetition in process, `threads` at a time; `progress` is called as each ends.
pub fn run(
    figure: &Figure,
    config: &BootstrapConfig,
    threads: usize,
    progress: &(dyn Fn(&RepResult) + Sync),
) -> anyhow::Result<BootstrapResult> {
    run_with(
        figure,
        config,
        threads,
        in_process(figure, &PlantConfig::of(figure.skill.plant), config.basis)?.as_ref(),
        progress,
        &|| {},
        RunWith::default(),
    )
}

/// What [`run_with`] can be given beside the runners.
#[derive(Default)]
pub struct RunWith<'a> {
    /// Every rollout and every task's outcome go into its MCAP file.
    pub recorder: Option<&'a Recorder>,
    /// An oracle computed before ([`oracle_cached`]); else it is run.
    pub oracle: Option<Vec<OracleTask>>,
}

/// Runs every repetition with runners from `runners`, `threads` at a time;
/// `progress` is called as each repetition ends, `on_task` as each training
/// task is consolidated (for a progress bar); `with` the recorder and the
/// oracle, if any.
pub fn run_with(
    figure: &Figure,
    config: &BootstrapConfig,
    threads: usize,
    runners: &RunnerFactory<'_>,
    progress: &(dyn Fn(&RepResult) + Sync),
    on_task: &(dyn Fn() + Sync),
    with: RunWith<'_>,
) -> anyhow::Result<BootstrapResult> {
    let RunWith { recorder, oracle } = with;
    // A delay method the skill cannot use is refused before anything runs
    // (`oracle_spec` leaves it out; `run_rep` would refuse it per repetition).
    if let Some(m) = config.delay_method {
        super::set_delay_method(&mut (figure.skill.spec)(0), m)?;
    }
    let test = (figure.skill.test_set)();
    let zero = zero_ffwd_mse(figure, &test, runners, recorder, config.basis)?;
    let oracle = match oracle {
        Some(o) => o,
        None => self::oracle(figure, config, &test, runners)?,
    };
    let reps = super::pool::run_all(
        config.reps,
        threads,
        &|rep| run_rep(figure, rep, config, &test, runners, on_task, recorder),
        progress,
    )?;
    Ok(BootstrapResult {
        figure: *figure,
        zero_ffwd_mse: zero,
        oracle,
        reps,
    })
}

impl BootstrapResult {
    /// The oracle's mean over the test set: its chosen θ replayed
    /// [`ORACLE_FRESH_REPLAYS`] times.
    #[must_use]
    pub fn oracle_mse(&self) -> f64 {
        mean(&self.oracle.iter().map(|o| o.replayed).collect::<Vec<_>>())
    }

    /// The mean over the test set of the oracle's least MSE of its runs.
    #[must_use]
    pub fn oracle_best_mse(&self) -> f64 {
        mean(&self.oracle.iter().map(|o| o.best).collect::<Vec<_>>())
    }
}

/// Means over repetitions per n: (test_mse, rollouts).
#[must_use]
pub fn means(result: &BootstrapResult) -> Vec<(f64, Option<f64>)> {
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
pub fn mean_rollouts(result: &BootstrapResult, from: usize, to: usize) -> f64 {
    let v: Vec<f64> = result
        .reps
        .iter()
        .flat_map(|r| {
            r.tasks
                .iter()
                .skip(from.saturating_sub(1))
                .take((to + 1).saturating_sub(from.max(1)))
        })
        .map(|t| t.rollouts as f64)
        .collect();
    mean(&v)
}

/// The plot of a result: means and 95 % bands per n.
#[must_use]
pub fn chart(result: &BootstrapResult) -> BootstrapChart {
    let z = result.zero_ffwd_mse;
    let m = result.reps.first().map_or(0, |r| r.test_mse.len());
    let stat = |n: usize, v: &[f64]| Stat {
        n: n as f64,
        mean: mean(v),
        half: confidence_95(v),
    };
    let test = (0..m)
        .map(|n| {
            let v: Vec<f64> = result.reps.iter().map(|r| r.test_mse[n] / z).collect();
            stat(n, &v)
        })
        .collect();
    let rollouts = (1..m)
        .map(|n| {
            let v: Vec<f64> = result
                .reps
                .iter()
                .map(|r| r.tasks[n - 1].rollouts as f64)
                .collect();
            stat(n, &v)
        })
        .collect();
    let reps = result.reps.len();
    BootstrapChart {
        title: format!("{} — {reps} repetitions", result.figure.title),
        test,
        rollouts,
        mean_label: format!(
            "mean of {reps} repetition{}",
            if reps == 1 { "" } else { "s" }
        ),
        oracle: Some(result.oracle_mse() / z).filter(|o| o.is_finite() && *o > 0.0),
    }
}

/// Writes `F.csv`, `F_tasks.csv`, `F.md`, `F.svg` and `F.png` into `dir` (F: the figure's name).
pub fn write(result: &BootstrapResult, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let name = result.figure.name;
    let mut csv = String::from("rep,n,test_mse,zero_ffwd_mse,rollouts,oracle_mse\n");
    let oracle = result.oracle_mse();
    let axes = (result.figure.skill.spec)(0)
        .space
        .axes()
        .iter()
        .map(|a| a.name.clone())
        .collect::<Vec<_>>()
        .join(",");
    let mut tasks = format!("rep,n,{axes},rollouts,first_mse,best_mse,stop,delay_s,delay_source\n");
    for r in &result.reps {
        for (n, t) in r.test_mse.iter().enumerate() {
            let rollouts = if n == 0 {
                String::new()
            } else {
                r.tasks[n - 1].rollouts.to_string()
            };
            writeln!(
                csv,
                "{},{n},{t:e},{:e},{rollouts},{oracle:e}",
                r.rep, result.zero_ffwd_mse
            )?;
        }
        for (i, t) in r.tasks.iter().enumerate() {
            let tau = t
                .task
                .0
                .iter()
                .map(f64::to_string)
                .collect::<Vec<_>>()
                .join(",");
            writeln!(
                tasks,
                "{},{},{tau},{},{:e},{:e},{:?},{},{:?}",
                r.rep,
                i + 1,
                t.rollouts,
                t.first_mse,
                t.best_mse,
                t.reason,
                t.delay.seconds,
                t.delay.source
            )?;
        }
    }
    let file = |suffix: &str| dir.join(format!("{name}{suffix}"));
    std::fs::write(file(".csv"), csv).with_context(|| format!("cannot write {name}.csv"))?;
    std::fs::write(file("_tasks.csv"), tasks)
        .with_context(|| format!("cannot write {name}_tasks.csv"))?;
    let summary = summary(result);
    std::fs::write(file(".md"), &summary).with_context(|| format!("cannot write {name}.md"))?;
    crate::plot::save_or_warn(&chart(result), dir, name)?;
    Ok(summary)
}

/// Half-width of the 95 % confidence interval of the mean of `v` (Student's
/// t with n − 1 degrees of freedom); `None` for fewer than two values.
#[must_use]
pub fn confidence_95(v: &[f64]) -> Option<f64> {
    // t_{0.975, k} for k = 1..30; beyond, the normal's 1.96 (4 % narrow at
    // k = 31, 2 % at k = 60).
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    let n = v.len();
    if n < 2 {
        return None;
    }
    let mu = mean(v);
    let var = v.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T.get(n - 2).copied().unwrap_or(1.96);
    Some(t * (var / n as f64).sqrt())
}

/// The markdown summary: means per n and the acceptance figures.
#[must_use]
pub fn summary(result: &BootstrapResult) -> String {
    let mut s = String::new();
    let z = result.zero_ffwd_mse;
    let skill = result.figure.skill;
    let unit = skill.mse_unit;
    let _ = writeln!(
        s,
        "# {} ({} repetitions)\n",
        result.figure.title,
        result.reps.len()
    );
    let _ = writeln!(s, "Test set: {}.\n", skill.test_set_text);
    let _ = writeln!(s, "Zero feed-forward test MSE: {z:.4e} {unit}\n");
    let o = result.oracle_mse();
    let runs = result.oracle.first().map_or(0, |t| t.runs.len());
    let how = if runs > 1 {
        format!(
            "{runs} runs of {ORACLE_MAX_ROLLOUTS} rollouts, each run's best θ replayed {ORACLE_REPLAYS} times, the lowest one's played {ORACLE_FRESH_REPLAYS} times afresh"
        )
    } else {
        format!(
            "1 run of {ORACLE_MAX_ROLLOUTS} rollouts, its best θ played {ORACLE_FRESH_REPLAYS} times"
        )
    };
    let _ = writeln!(
        s,
        "Oracle (ILC alone from zero feed-forward on each test task, {how}; mean): {o:.4e} {unit} = {:.4} × zero (the least MSE of the runs: {:.4e} {unit} = {:.4} × zero)\n",
        o / z,
        result.oracle_best_mse(),
        result.oracle_best_mse() / z
    );
    let _ = writeln!(
        s,
        "Bands: 95 % confidence intervals of the mean over repetitions (Student's t).\n"
    );
    let _ = writeln!(
        s,
        "| n | mean test_mse ({unit}) | / zero ffwd | 95 % band / zero ffwd | / oracle | / oracle's least | mean rollouts | 95 % band |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let least = result.oracle_best_mse();
    let m = means(result);
    for (n, (t, r)) in m.iter().enumerate() {
        let tests: Vec<f64> = result.reps.iter().map(|rep| rep.test_mse[n] / z).collect();
        let band = |v: &[f64]| {
            confidence_95(v).map_or(String::from("–"), |h| {
                let mu = mean(v);
                format!("{:.4}–{:.4}", mu - h, mu + h)
            })
        };
        let (r, rb) = match r {
            Some(r) => {
                let v: Vec<f64> = result
                    .reps
                    .iter()
                    .map(|rep| rep.tasks[n - 1].rollouts as f64)
                    .collect();
                (format!("{r:.1}"), band(&v))
            }
            None => ("–".into(), "–".into()),
        };
        let _ = writeln!(
            s,
            "| {n} | {t:.4e} | {:.4} | {} | {:.2} | {:.2} | {r} | {rb} |",
            t / z,
            band(&tests),
            t / o,
            t / least
        );
    }
    let test = (skill.test_set)();
    if result.reps.iter().all(|r| r.final_test.len() == test.len()) && !result.reps.is_empty() {
        let _ = writeln!(
            s,
            "\nAfter the last sample, per test task (mean over repetitions, {unit}):\n"
        );
        let _ = writeln!(
            s,
            "| τ | test_mse | oracle (θ* replayed) | / oracle | its runs' replays | oracle's least rollout | oracle's delay (ms) |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        for (i, task) in test.iter().enumerate() {
            let v: Vec<f64> = result.reps.iter().map(|r| r.final_test[i]).collect();
            let t = mean(&v);
            let (oi, ob, od) = result
                .oracle
                .get(i)
                .map_or((f64::NAN, f64::NAN, f64::NAN), |o| {
                    (o.replayed, o.best, o.delay_s)
                });
            let runs = result.oracle.get(i).map_or(String::new(), |o| {
                o.runs
                    .iter()
                    .enumerate()
                    .map(|(k, r)| {
                        let mark = if k == o.chosen && o.runs.len() > 1 {
                            " (chosen)"
                        } else {
                            ""
                        };
                        format!("{r:.3e}{mark}")
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            });
            let _ = writeln!(
                s,
                "| {} | {t:.4e} | {oi:.4e} | {:.2} | {runs} | {ob:.4e} | {:.0} |",
                super::task_text(task),
                t / oi,
                od * 1e3
            );
        }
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

#[cfg(test)]
mod band_tests {
    use super::confidence_95;

    #[test]
    fn the_band_of_a_textbook_sample() {
        // n = 5, mean 3, sd √2.5 → t₄ · sd / √5 = 2.776 · 0.7071.
        let h = confidence_95(&[1.0, 2.0, 3.0, 4.0, 5.0]).expect("n ≥ 2");
        assert!((h - 2.776 * (2.5f64 / 5.0).sqrt()).abs() < 1e-12, "{h}");
        assert!(confidence_95(&[1.0]).is_none());
    }
}

#[cfg(test)]
mod oracle_tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;
    use crate::experiment::fig7::FIG7;

    /// The cache answers for the key and test set that made it, and only
    /// for them; the oracle runs every one of its rollouts.
    #[test]
    fn the_oracle_is_run_once_per_settings_and_read_back() {
        let dir = std::env::temp_dir().join(format!("skillmem-oracle-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("oracle.json");
        let test = vec![Task(vec![0.5, 1.0])];
        let made = AtomicUsize::new(0);
        let inner = in_process(&FIG7, &PlantConfig::of(FIG7.skill.plant), None).expect("arm2");
        let runners = || {
            made.fetch_add(1, Ordering::Relaxed);
            inner()
        };
        let config = BootstrapConfig::new(1, 1, 11);
        let first =
            oracle_cached(&FIG7, &config, &test, &runners, &path, "a", &|_| {}).expect("runs");
        assert_eq!(made.load(Ordering::Relaxed), 1, "one runner for all runs");
        assert_eq!(first[0].runs.len(), ORACLE_RUNS);
        let again =
            oracle_cached(&FIG7, &config, &test, &runners, &path, "a", &|_| {}).expect("reads");
        assert_eq!((again, made.load(Ordering::Relaxed)), (first.clone(), 1));
        oracle_cached(&FIG7, &config, &test, &runners, &path, "b", &|_| {}).expect("runs");
        assert_eq!(made.load(Ordering::Relaxed), 2, "another key runs it again");
        // 50 rollouts from zero reach below where the stall rule stops
        // (#50 at 1 kg: rollout 11, 1.63e-5 against 1.53e-5 at 50).
        let mut spec = oracle_spec(&FIG7, None, None, None, None);
        spec.ilc.stop.patience = LEGACY_PATIENCE;
        let mut skill = Skill::new(spec).expect("valid");
        let stalled = skill.optimize(inner().as_mut(), &test[0]).expect("runs");
        assert!(
            first[0].best <= stalled.best_mse(),
            "{} vs {}",
            first[0].best,
            stalled.best_mse()
        );
        // The best θ played again: the oracle's MSE as `test_mse` measures
        // one, no lower than the least of the run by more than the scatter.
        assert!(
            first[0].replayed.is_finite() && first[0].replayed >= 0.9 * first[0].best,
            "{:?}",
            first[0]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A runner that plays arm2 (whose rollouts repeat exactly) and scales
    /// the error of the rollouts whose 1-based index is in `louder` by 2
    /// (their MSE × 4).
    struct Louder {
        inner: Box<dyn RolloutRunner + Send>,
        calls: usize,
        louder: std::ops::RangeInclusive<usize>,
        /// Every runner's rollouts.
        total: std::sync::Arc<AtomicUsize>,
    }

    impl RolloutRunner for Louder {
        fn rollout(
            &mut self,
            task: &Task,
            theta: &Theta,
        ) -> Result<skillmem_shared::rollout::RolloutRecord, crate::runner::RunnerError> {
            self.calls += 1;
            self.total.fetch_add(1, Ordering::Relaxed);
            let mut r = self.inner.rollout(task, theta)?;
            if self.louder.contains(&self.calls) {
                let q_ref = r.q_ref.as_slice().to_vec();
                for (q, q_ref) in r.q.as_mut_slice().iter_mut().zip(q_ref) {
                    *q = q_ref + 2.0 * (*q - q_ref);
                }
            }
            Ok(r)
        }
    }

    /// Of several runs the oracle takes the one whose θ replays lowest and
    /// plays that θ afresh: a run whose replays were unlucky (here made 4 ×
    /// louder) is passed over, whichever it is, and its luck does not enter
    /// the task's oracle. One run: its θ replayed ORACLE_FRESH_REPLAYS times, no
    /// choice; none is refused.
    #[test]
    fn the_oracle_takes_the_run_that_replays_lowest_and_replays_it_afresh() {
        let test = vec![Task(vec![0.5, 1.0])];
        let inner = in_process(&FIG7, &PlantConfig::of(FIG7.skill.plant), None).expect("arm2");
        let run = ORACLE_MAX_ROLLOUTS + ORACLE_REPLAYS;
        let fresh = ORACLE_FRESH_REPLAYS;
        let total = std::sync::Arc::new(AtomicUsize::new(0));
        let oracle_with = |runs: usize, louder: std::ops::RangeInclusive<usize>| {
            total.store(0, Ordering::Relaxed);
            let mut config = BootstrapConfig::new(1, 1, 11);
            config.oracle_runs = runs;
            let runners = || -> Box<dyn RolloutRunner + Send> {
                Box::new(Louder {
                    inner: inner(),
                    calls: 0,
                    louder: louder.clone(),
                    total: total.clone(),
                })
            };
            oracle(&FIG7, &config, &test, &runners)
        };
        // The first run's replays are louder: the second run is chosen.
        let first_unlucky = oracle_with(2, ORACLE_MAX_ROLLOUTS + 1..=run).expect("runs");
        let o = &first_unlucky[0];
        assert_eq!((o.runs.len(), o.chosen), (2, 1));
        // Each run its ILC's rollouts and its replays, then the fresh replays.
        assert_eq!(total.load(Ordering::Relaxed), 2 * run + fresh);
        approx::assert_relative_eq!(o.runs[0], 4.0 * o.runs[1], max_relative = 1e-9);
        approx::assert_relative_eq!(o.replayed, o.runs[1], max_relative = 1e-9);
        // The second run's replays louder: the first is chosen.
        let second_unlucky = oracle_with(2, run + ORACLE_MAX_ROLLOUTS + 1..=2 * run).expect("runs");
        let o2 = &second_unlucky[0];
        assert_eq!(o2.chosen, 0);
        approx::assert_relative_eq!(o2.runs[1], 4.0 * o2.runs[0], max_relative = 1e-9);
        approx::assert_relative_eq!(o2.replayed, o2.runs[0], max_relative = 1e-9);
        // The fresh replays are louder: the oracle reads them, not the choice's.
        let fresh_unlucky = oracle_with(2, 2 * run + 1..=2 * run + fresh).expect("runs");
        assert_eq!(fresh_unlucky[0].chosen, 0, "equal replays: the first run");
        approx::assert_relative_eq!(
            fresh_unlucky[0].replayed,
            4.0 * fresh_unlucky[0].runs[0],
            max_relative = 1e-9
        );
        // One run: no choice, its θ's replays are the oracle's, louder or not.
        let one =
            oracle_with(1, ORACLE_MAX_ROLLOUTS + 1..=ORACLE_MAX_ROLLOUTS + fresh).expect("runs");
        assert_eq!((one[0].runs.len(), one[0].chosen), (1, 0));
        assert_eq!(
            total.load(Ordering::Relaxed),
            ORACLE_MAX_ROLLOUTS + fresh,
            "one run: no replays for a choice"
        );
        approx::assert_relative_eq!(one[0].replayed, one[0].runs[0], max_relative = 1e-12);
        approx::assert_relative_eq!(one[0].replayed, 4.0 * o.runs[1], max_relative = 1e-9);
        let none = oracle_with(0, 0..=0).expect_err("no run");
        assert!(none.to_string().contains("at least one run"), "{none}");
    }

    /// `basis` reaches every θ of a run: the skill encodes with K functions
    /// per DOF, the runners decode with as many, the oracle and θ = 0 too; a
    /// runner left at the skill's K refuses the skill's θ.
    #[test]
    fn a_basis_override_sizes_every_theta_of_the_run() {
        let mut config = BootstrapConfig::new(1, 1, 11);
        config.basis = Some(8);
        assert_eq!(FIG7.skill.dmp(config.basis).params_per_dof(), 10);
        assert_eq!(
            oracle_spec(&FIG7, None, None, config.basis, None).dmp.basis,
            8
        );
        let test = vec![Task(vec![0.5, 1.0])];
        let plant = PlantConfig::of(FIG7.skill.plant);
        let matched = in_process(&FIG7, &plant, config.basis).expect("arm2");
        let rep = run_rep(&FIG7, 0, &config, &test, matched.as_ref(), &|| {}, None)
            .expect("the run decodes its own θ");
        assert!(rep.tasks[0].rollouts >= 2, "{:?}", rep.tasks[0]);
        assert!(zero_ffwd_mse(&FIG7, &test, matched.as_ref(), None, config.basis).is_ok());
        let oracle = oracle(&FIG7, &config, &test, matched.as_ref()).expect("the oracle runs");
        assert!(oracle[0].best.is_finite() && oracle[0].best > 0.0);
        let skills_k = in_process(&FIG7, &plant, None).expect("arm2");
        let err = run_rep(&FIG7, 0, &config, &test, skills_k.as_ref(), &|| {}, None)
            .expect_err("a runner decoding K = 20 must refuse θ of K = 8");
        assert!(
            format!("{err:#}").contains("θ is 2 × 10, this robot needs 2 × 22"),
            "{err:#}"
        );
    }
}
