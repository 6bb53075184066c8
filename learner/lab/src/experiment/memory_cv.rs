//! `experiment memory`: the skill memory's representation chosen by
//! cross-validation on converged samples.
//!
//! **Data.** For each tuning seed and repetition, the training tasks a
//! bootstrap figure would draw ([`bootstrap::rep_seed`], [`bootstrap::task_order`]),
//! each with its θ* (ILC from zero feed-forward with the oracle's settings,
//! [`bootstrap::oracle_spec`] with `--delay-method`'s method where one is
//! given, but ended by the stall rule of 3 rollouts without 1 %, as when
//! `docs/memory.md` was measured; one run per task); and the test set's
//! θ* and MSE. The
//! data are cached in `DIR/dataset.json` for the settings that made them,
//! so a new grid reuses them.
//!
//! **Candidates.** A memory of the paper's form, `θ = θ̄ + βᵀ σ(a·(W τ̂ + b))`
//! with `W`, `b` uniform in [−1, 1]: the duration's input feature (linear,
//! log or reciprocal, each mapped onto [−1, 1] by the bounds; the shape stays
//! linear), H, the ridge λ, the weight scale `a` and whether θ is centred
//! (θ̄ the training mean; else θ̄ = 0, the paper's). β is the batch ridge
//! solution `(HᵀH + λI)⁻¹ Hᵀ(Θ − θ̄)`, which the OS-ELM reaches exactly
//! (`oselm.rs`'s test), so the grid needs no online update.
//!
//! **Score.** Each candidate is fitted on each (seed, repetition)'s first
//! `samples` tasks and plays its prediction once on every test task; the
//! score is the mean test MSE over the oracle's mean (the quantity of
//! fig9's `/ oracle` column with perfectly converged samples). A row
//! `pooled` fits every set's samples at once: how far more data would go.
//! The nearest training sample's θ (in the log-duration input) is the
//! non-parametric baseline.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{Lead, Theta};
use skillmem_shared::task::{AxisScale, Task, TaskAxis, TaskSpace};

use super::bootstrap::{self, Figure, RunnerFactory};
use crate::delay::DelayMethod;
use crate::optimize::IlcLaw;
use crate::skill::Skill;

/// One converged sample: τ, θ* and its MSE.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Converged {
    /// τ.
    pub task: Task,
    /// The oracle's best θ.
    pub theta: Theta,
    /// Its MSE, in the skill's unit.
    pub mse: f64,
}

/// What the data were made with (the cache's key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataKey {
    /// The skill.
    pub skill: String,
    /// The plant model, in words.
    pub plant: String,
    /// Master seeds.
    pub seeds: Vec<u64>,
    /// Repetitions per seed.
    pub reps: usize,
    /// Samples per repetition.
    pub samples: usize,
    /// The ILC law, in words.
    pub law: String,
    /// The factor on the skill's ILC gains (1: the skill's).
    pub gain_scale: f64,
    /// The gains the samples were converged with, in words (the skill's
    /// times `gain_scale`): a cache made before the skill's gains changed
    /// is not taken for one made after.
    #[serde(default)]
    pub gains: String,
    /// The ILC's delay method, as its flag spells it (the skill's or
    /// `--delay-method`; a cache made before it was a setting reads empty and
    /// is made again).
    #[serde(default)]
    pub delay_method: String,
}

/// The cross-validation data.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Dataset {
    /// What made them.
    pub key: DataKey,
    /// Per (seed, repetition): its label `seed/rep` and its samples.
    pub sets: Vec<(String, u64, Vec<Converged>)>,
    /// The test set, converged.
    pub test: Vec<Converged>,
    /// Zero-feed-forward MSE of every test task.
    pub zero: Vec<f64>,
}

impl Dataset {
    /// The oracle's mean over the test set.
    #[must_use]
    pub fn oracle_mse(&self) -> f64 {
        mean(self.test.iter().map(|c| c.mse))
    }

    /// The zero-feed-forward mean over the test set.
    #[must_use]
    pub fn zero_mse(&self) -> f64 {
        mean(self.zero.iter().copied())
    }
}

fn mean(x: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n.max(1) as f64
}

/// The ILC settings the samples converge with, beside the key's gain scale
/// (each `None`: the skill's).
#[derive(Clone, Copy, Debug, Default)]
pub struct ConvergeWith {
    /// The update law.
    pub law: Option<IlcLaw>,
    /// The delay method.
    pub delay_method: Option<DelayMethod>,
}

fn converge(
    figure: &Figure,
    with: ConvergeWith,
    gain_scale: f64,
    runner: &mut dyn crate::runner::RolloutRunner,
    task: &Task,
) -> anyhow::Result<Converged> {
    // The oracle's settings with the stall rule before issue 15 (3 × 1 %):
    // the samples of docs/memory.md; 50 rollouts each would triple the data's cost.
    let mut spec = bootstrap::oracle_spec(figure, with.law, Some(gain_scale), None, None);
    if let Some(m) = with.delay_method {
        super::set_delay_method(&mut spec, m)?;
    }
    spec.ilc.stop.patience = bootstrap::LEGACY_PATIENCE;
    spec.ilc.stop.min_gain = bootstrap::LEGACY_MIN_GAIN;
    let mut skill = Skill::new(spec)?;
    let out = skill
        .optimize(runner, task)
        .with_context(|| format!("oracle of {:?}", task.0))?;
    Ok(Converged {
        task: task.clone(),
        mse: out.best_mse(),
        theta: out.best_theta,
    })
}

/// Makes the data, every sample converged `with` those ILC settings (or
/// reads them from `cache` when its key matches).
pub fn dataset(
    figure: &Figure,
    key: DataKey,
    with: ConvergeWith,
    runners: &RunnerFactory<'_>,
    threads: usize,
    cache: &Path,
    progress: &(dyn Fn(&str) + Sync),
) -> anyhow::Result<Dataset> {
    if let Ok(text) = std::fs::read_to_string(cache) {
        match serde_json::from_str::<Dataset>(&text) {
            Ok(d) if d.key == key => return Ok(d),
            _ => progress(&format!(
                "{} was made with other settings: remaking it",
                cache.display()
            )),
        }
    }
    let test = (figure.skill.test_set)();
    let mut jobs: Vec<(String, u64, Task)> = Vec::new();
    for &seed in &key.seeds {
        for rep in 0..key.reps {
            let rs = bootstrap::rep_seed(seed, rep);
            let mut order = bootstrap::task_order(rs);
            for _ in 0..key.samples {
                jobs.push((
                    format!("{seed}/{rep}"),
                    rs,
                    (figure.skill.sample)(&mut order),
                ));
            }
        }
    }
    let all: Vec<Task> = test
        .iter()
        .cloned()
        .chain(jobs.iter().map(|j| j.2.clone()))
        .collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let converged = super::pool::run_all(
        all.len(),
        threads,
        &|i| {
            let mut runner = runners();
            converge(figure, with, key.gain_scale, runner.as_mut(), &all[i])
        },
        &|_| {
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if n.is_multiple_of(25) || n == all.len() {
                progress(&format!("{n}/{} tasks converged", all.len()));
            }
        },
    )?;
    let zero = bootstrap::zero_ffwd_tasks(figure, &test, runners)?;
    let (test_c, train_c) = converged.split_at(test.len());
    let mut sets: Vec<(String, u64, Vec<Converged>)> = Vec::new();
    for (job, c) in jobs.iter().zip(train_c) {
        match sets.last_mut() {
            Some(last) if last.0 == job.0 => last.2.push(c.clone()),
            _ => sets.push((job.0.clone(), job.1, vec![c.clone()])),
        }
    }
    let data = Dataset {
        key,
        sets,
        test: test_c.to_vec(),
        zero,
    };
    if let Some(dir) = cache.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(cache, serde_json::to_string(&data)?)
        .with_context(|| format!("writing {}", cache.display()))?;
    Ok(data)
}

/// How the duration enters the memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DurationFeature {
    /// Linear between the bounds (the paper's).
    Linear,
    /// Linear in ln T.
    Log,
    /// Linear in 1 / T.
    Reciprocal,
    /// Two inputs: ln T and 1 / T.
    LogReciprocal,
    /// Three inputs: T, ln T and 1 / T.
    All,
}

impl std::str::FromStr for DurationFeature {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "linear" => Ok(DurationFeature::Linear),
            "log" => Ok(DurationFeature::Log),
            "reciprocal" => Ok(DurationFeature::Reciprocal),
            "log-reciprocal" => Ok(DurationFeature::LogReciprocal),
            "all" => Ok(DurationFeature::All),
            _ => Err(format!(
                "`{s}`: the duration feature is linear, log, reciprocal, log-reciprocal or all"
            )),
        }
    }
}

impl std::fmt::Display for DurationFeature {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            DurationFeature::Linear => "linear",
            DurationFeature::Log => "log",
            DurationFeature::Reciprocal => "reciprocal",
            DurationFeature::LogReciprocal => "log-reciprocal",
            DurationFeature::All => "all",
        })
    }
}

/// One memory representation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The duration's input feature.
    pub input: DurationFeature,
    /// Hidden units H.
    pub hidden: usize,
    /// Ridge λ.
    pub ridge: f64,
    /// Scale `a` of the input weights and biases.
    pub weight_scale: f64,
    /// θ centred on the training mean.
    pub centre: bool,
    /// θ fitted in the reference's time ([`Lead`]): each sample's θ* delayed
    /// by the lead before the fit, each prediction advanced.
    pub align: bool,
    /// An axis taken as a factor ([`AxisScale::Factor`]): the H hidden
    /// units see the other axes only, and the features are `[h, ℓ·h]` with
    /// ℓ the axis's place in its bounds (2H of them), so θ is affine in it
    /// (arm2's load: the arm's inverse dynamics are linear in its tip mass).
    /// No effect when the skill has no such axis.
    pub factor: Option<&'static str>,
}

impl Candidate {
    fn features(&self, space: &TaskSpace, seed: u64) -> impl Fn(&Task) -> Vec<f64> {
        let all: Vec<TaskAxis> = space.axes().to_vec();
        let factor_at = all
            .iter()
            .position(|a| Some(a.name.as_str()) == self.factor);
        let factor_axis = factor_at.map(|i| (i, all[i].clone()));
        let keep: Vec<usize> = (0..all.len()).filter(|&i| Some(i) != factor_at).collect();
        let axes: Vec<TaskAxis> = keep.iter().map(|&i| all[i].clone()).collect();
        let is_duration: Vec<bool> = axes.iter().map(|a| a.name == "duration_s").collect();
        let extra = match self.input {
            DurationFeature::LogReciprocal => 1,
            DurationFeature::All => 2,
            _ => 0,
        } * is_duration.iter().filter(|d| **d).count();
        let m = axes.len() + extra;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let w: Vec<f64> = (0..self.hidden * m)
            .map(|_| self.weight_scale * rng.random_range(-1.0..=1.0))
            .collect();
        let b: Vec<f64> = (0..self.hidden)
            .map(|_| self.weight_scale * rng.random_range(-1.0..=1.0))
            .collect();
        let input = self.input;
        move |task: &Task| {
            let mut x = Vec::with_capacity(m);
            let values = keep.iter().map(|&i| task.0[i]);
            for ((a, v), &duration) in axes.iter().zip(values).zip(&is_duration) {
                if !duration {
                    x.push(a.linear_input(v));
                    continue;
                }
                match input {
                    DurationFeature::Linear => x.push(a.linear_input(v)),
                    DurationFeature::Log => x.push(a.log_input(v)),
                    DurationFeature::Reciprocal => x.push(a.reciprocal_input(v)),
                    DurationFeature::LogReciprocal => {
                        x.push(a.log_input(v));
                        x.push(a.reciprocal_input(v));
                    }
                    DurationFeature::All => {
                        x.push(a.linear_input(v));
                        x.push(a.log_input(v));
                        x.push(a.reciprocal_input(v));
                    }
                }
            }
            let h: Vec<f64> = (0..b.len())
                .map(|j| {
                    let a: f64 = w[j * m..(j + 1) * m]
                        .iter()
                        .zip(&x)
                        .map(|(w, x)| w * x)
                        .sum::<f64>()
                        + b[j];
                    1.0 / (1.0 + (-a).exp())
                })
                .collect();
            match &factor_axis {
                Some((i, a)) => {
                    let l = a.place(task.0[*i]);
                    h.iter().copied().chain(h.iter().map(|v| l * v)).collect()
                }
                None => h,
            }
        }
    }

    /// Fits on `train` and predicts θ for `test` (hidden weights from `seed`).
    pub fn fit_predict(
        &self,
        space: &TaskSpace,
        seed: u64,
        train: &[&Converged],
        test: &[Task],
    ) -> anyhow::Result<Vec<Theta>> {
        let first = train.first().context("no training samples")?;
        let (dof, per) = (first.theta.dof(), first.theta.per_dof());
        let out = dof * per;
        let phi = self.features(space, seed);
        // H features, or 2H with a factor axis the skill has.
        let h = phi(&first.task).len();
        let hm = DMatrix::from_fn(train.len(), h, |_, _| 0.0);
        let mut hm = hm;
        for (i, c) in train.iter().enumerate() {
            for (j, v) in phi(&c.task).into_iter().enumerate() {
                hm[(i, j)] = v;
            }
        }
        let mut y = DMatrix::from_fn(train.len(), out, |i, k| train[i].theta.values()[k]);
        let centre = if self.centre {
            DVector::from_fn(out, |k, _| y.column(k).mean())
        } else {
            DVector::zeros(out)
        };
        for k in 0..out {
            for i in 0..train.len() {
                y[(i, k)] -= centre[k];
            }
        }
        let a = hm.transpose() * &hm + DMatrix::identity(h, h) * self.ridge;
        let beta = a
            .cholesky()
            .context("HᵀH + λI is not positive definite")?
            .solve(&(hm.transpose() * y));
        test.iter()
            .map(|t| {
                let hv = DVector::from_vec(phi(t));
                let pred = beta.transpose() * hv + &centre;
                Ok(Theta::from_values(
                    dof,
                    per,
                    pred.iter().copied().collect(),
                )?)
            })
            .collect()
    }
}

/// One score: a candidate (or the baseline) on one set.
#[derive(Clone, Debug)]
pub struct Score {
    /// The candidate; `None` for the nearest-sample baseline.
    pub candidate: Option<Candidate>,
    /// `seed/rep` or `pooled`.
    pub set: String,
    /// Mean test MSE of its prediction.
    pub test_mse: f64,
    /// Its MSE on each test task.
    pub per_task: Vec<f64>,
}

/// The nearest training sample's θ for each test task (log duration input).
fn nearest(space: &TaskSpace, train: &[&Converged], test: &[Task]) -> Vec<Theta> {
    let log = space
        .with_scale("duration_s", AxisScale::Log)
        .unwrap_or_else(|_| space.clone());
    test.iter()
        .map(|t| {
            let x = log.scale(t).unwrap_or_default();
            train
                .iter()
                .min_by(|a, b| {
                    let d = |c: &Converged| {
                        let y = log.scale(&c.task).unwrap_or_default();
                        x.iter().zip(&y).map(|(p, q)| (p - q).powi(2)).sum::<f64>()
                    };
                    d(a).total_cmp(&d(b))
                })
                .map_or_else(|| t_zero(train), |c| c.theta.clone())
        })
        .collect()
}

fn t_zero(train: &[&Converged]) -> Theta {
    train.first().map_or_else(
        || Theta::zeros(1, 1),
        |c| Theta::zeros(c.theta.dof(), c.theta.per_dof()),
    )
}

/// Scores every candidate on every set (and pooled), `threads` sets at a time.
pub fn score(
    figure: &Figure,
    data: &Dataset,
    candidates: &[Candidate],
    runners: &RunnerFactory<'_>,
    lead: Option<&Lead>,
    threads: usize,
    progress: &(dyn Fn(&str) + Sync),
) -> anyhow::Result<Vec<Score>> {
    let spec = (figure.skill.spec)(0);
    let (space, dmp) = (spec.space, spec.dmp);
    let test: Vec<Task> = data.test.iter().map(|c| c.task.clone()).collect();
    let pooled: Vec<&Converged> = data.sets.iter().flat_map(|s| s.2.iter()).collect();
    let n_sets = data.sets.len() + 1;
    let per_set = super::pool::run_all(
        n_sets,
        threads,
        &|i| {
            let (label, seed, train): (String, u64, Vec<&Converged>) = match data.sets.get(i) {
                Some(s) => (s.0.clone(), s.1, s.2.iter().collect()),
                None => ("pooled".into(), data.sets[0].1, pooled.clone()),
            };
            let mut runner = runners();
            let mut play =
                |candidate: Option<Candidate>, thetas: Vec<Theta>| -> anyhow::Result<Score> {
                    let jobs: Vec<(Task, Theta)> = test.iter().cloned().zip(thetas).collect();
                    let per_task = runner
                        .rollout_many(&jobs)
                        .into_iter()
                        .map(|r| r.map(|r| r.mse()))
                        .collect::<Result<Vec<f64>, _>>()?;
                    Ok(Score {
                        candidate,
                        set: label.clone(),
                        test_mse: mean(per_task.iter().copied()),
                        per_task,
                    })
                };
            let mut scores = vec![play(None, nearest(&space, &train, &test))?];
            let aligned: Option<Vec<Converged>> = lead.map(|a| {
                train
                    .iter()
                    .map(|c| Converged {
                        theta: a.to_reference(&dmp, &c.task, &c.theta),
                        ..(*c).clone()
                    })
                    .collect()
            });
            for c in candidates {
                let thetas = match (c.align, lead, &aligned) {
                    (true, Some(a), Some(samples)) => {
                        let refs: Vec<&Converged> = samples.iter().collect();
                        c.fit_predict(&space, seed, &refs, &test)?
                            .iter()
                            .zip(&test)
                            .map(|(theta, t)| a.to_played(&dmp, t, theta))
                            .collect()
                    }
                    _ => c.fit_predict(&space, seed, &train, &test)?,
                };
                scores.push(play(Some(*c), thetas)?);
            }
            Ok((label, scores))
        },
        &|(label, _)| progress(&format!("scored set {label}")),
    )?;
    Ok(per_set.into_iter().flat_map(|(_, s)| s).collect())
}

fn candidate_cols(c: Option<&Candidate>) -> String {
    match c {
        Some(c) => format!(
            "{},{},{:e},{},{},{},{}",
            c.input,
            c.hidden,
            c.ridge,
            c.weight_scale,
            c.centre,
            c.align,
            c.factor.unwrap_or("none")
        ),
        None => "nearest,,,,,,".into(),
    }
}

/// The oracle's own θ* played `times` more times on each test task: the
/// mean MSE of one rollout of them. On a plant whose rollouts scatter, the
/// oracle's MSE (the best of its rollouts) lies below what its θ* gives
/// when played again, and a prediction played once is measured against
/// that lucky minimum.
pub fn replay_oracle(
    data: &Dataset,
    runners: &RunnerFactory<'_>,
    times: usize,
) -> anyhow::Result<f64> {
    let mut runner = runners();
    let mut all = Vec::new();
    for _ in 0..times {
        for c in &data.test {
            all.push(runner.rollout(&c.task, &c.theta)?.mse());
        }
    }
    Ok(mean(all.into_iter()))
}

/// Writes `DIR/memory.csv` and `DIR/memory.md`; returns the summary.
/// `replayed` is [`replay_oracle`]'s mean.
pub fn write(
    data: &Dataset,
    scores: &[Score],
    replayed: f64,
    dir: &Path,
) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let oracle = data.oracle_mse();
    let zero = data.zero_mse();
    let mut csv = String::from(
        "input,hidden,ridge,weight_scale,centre,align,factor,set,test_mse,oracle_mse,zero_ffwd_mse\n",
    );
    for s in scores {
        writeln!(
            csv,
            "{},{},{:e},{:e},{:e}",
            candidate_cols(s.candidate.as_ref()),
            s.set,
            s.test_mse,
            oracle,
            zero
        )?;
    }
    std::fs::write(dir.join("memory.csv"), csv)?;
    // Mean over the sets (pooled apart) per candidate.
    let mut rows: Vec<(String, f64, f64)> = Vec::new();
    let keys: Vec<String> = {
        let mut k: Vec<String> = scores
            .iter()
            .map(|s| candidate_cols(s.candidate.as_ref()))
            .collect();
        let mut seen = std::collections::BTreeSet::new();
        k.retain(|x| seen.insert(x.clone()));
        k
    };
    for key in keys {
        let sets = mean(
            scores
                .iter()
                .filter(|s| candidate_cols(s.candidate.as_ref()) == key && s.set != "pooled")
                .map(|s| s.test_mse),
        );
        let pooled = mean(
            scores
                .iter()
                .filter(|s| candidate_cols(s.candidate.as_ref()) == key && s.set == "pooled")
                .map(|s| s.test_mse),
        );
        rows.push((key, sets, pooled));
    }
    rows.sort_by(|a, b| a.1.total_cmp(&b.1));
    let k = &data.key;
    let mut md = format!(
        "# The memory's representation by cross-validation\n\n\
         {} skill, {}; seeds {:?} × {} repetitions × {} samples, each sample and test task \
         converged by the oracle ({} law, the skill's ILC gains × {}, delay method {}). Test set: oracle {:.4e}, zero feed-forward {:.4e} \
         ({:.4} × zero).\n\n\
         The oracle's θ* played again (3 rollouts per test task): {:.4e} = {:.2} × the oracle \
         (the oracle's MSE is the best of its rollouts).\n\n\
         Score: the mean over the sets of the test MSE of a memory fitted on the set's samples, \
         over the oracle; `pooled`: fitted on all {} samples at once.\n\n\
         | input | H | λ | a | centred | aligned | factor | / oracle | / zero | pooled / oracle |\n|---|---|---|---|---|---|---|---|---|---|\n",
        k.skill,
        k.plant,
        k.seeds,
        k.reps,
        k.samples,
        k.law,
        k.gain_scale,
        k.delay_method,
        oracle,
        zero,
        oracle / zero,
        replayed,
        replayed / oracle,
        data.sets.iter().map(|s| s.2.len()).sum::<usize>(),
    );
    for (key, sets, pooled) in &rows {
        let cols: Vec<&str> = key.split(',').collect();
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.4} | {:.2} |",
            cols[0],
            cols.get(1).unwrap_or(&""),
            cols.get(2).unwrap_or(&""),
            cols.get(3).unwrap_or(&""),
            cols.get(4).unwrap_or(&""),
            cols.get(5).unwrap_or(&""),
            cols.get(6).unwrap_or(&""),
            sets / oracle,
            sets / zero,
            pooled / oracle
        )?;
    }
    // Per test task: the best candidate, the paper's and the baseline.
    let paper = "linear,50,1e-3,1,false,false".to_string();
    let mut shown: Vec<&str> = rows.first().map(|r| r.0.as_str()).into_iter().collect();
    for k in [paper.as_str(), "nearest,,,,,"] {
        if rows.iter().any(|r| r.0 == k) && !shown.contains(&k) {
            shown.push(k);
        }
    }
    md.push_str("\nPer test task (mean over the sets; the oracle's MSE first):\n\n| τ | oracle |");
    for k in &shown {
        write!(md, " {k} |")?;
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(shown.len()));
    md.push('\n');
    for (i, c) in data.test.iter().enumerate() {
        write!(md, "| {} | {:.4} |", super::task_text(&c.task), c.mse)?;
        for k in &shown {
            let v = mean(
                scores
                    .iter()
                    .filter(|s| candidate_cols(s.candidate.as_ref()) == *k && s.set != "pooled")
                    .map(|s| s.per_task[i]),
            );
            write!(md, " {v:.4} |")?;
        }
        md.push('\n');
    }
    std::fs::write(dir.join("memory.md"), &md)?;
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skill_memory::{MemoryConfig, SkillMemory};
    use crate::skills::affetto::affetto_spec;

    /// `memory` trained on `n` random tasks of `skill` with random θ; the
    /// samples it learnt.
    fn train_randomly(
        memory: &mut SkillMemory,
        skill: &crate::skills::SkillDef,
        n: usize,
        seed: u64,
    ) -> Vec<Converged> {
        let (dof, per) = (memory.dof(), memory.per_dof());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let task = (skill.sample)(&mut rng);
                let values = (0..dof * per)
                    .map(|_| rng.random_range(-50.0..50.0))
                    .collect();
                let theta = Theta::from_values(dof, per, values).expect("shape");
                memory.consolidate(&task, &theta).expect("in space");
                Converged {
                    task,
                    theta,
                    mse: 0.0,
                }
            })
            .collect()
    }

    /// `candidate` fitted on `samples` predicts what `memory` learnt from
    /// them on the skill's test set; returns the predictions.
    fn assert_candidate_is_memory(
        candidate: &Candidate,
        memory: &SkillMemory,
        skill: &crate::skills::SkillDef,
        samples: &[Converged],
        seed: u64,
    ) -> Vec<Theta> {
        let test = (skill.test_set)();
        let train: Vec<&Converged> = samples.iter().collect();
        let got = candidate
            .fit_predict(memory.space(), seed, &train, &test)
            .expect("fits");
        for (task, theta) in test.iter().zip(&got) {
            let want = memory.predict(task).expect("in space");
            let scale = want.values().iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            for (g, w) in theta.values().iter().zip(want.values()) {
                assert!((g - w).abs() <= 1e-6 * scale, "{g} vs {w} at {:?}", task.0);
            }
        }
        got
    }

    /// The grid's uncentred candidate of the skill's own settings is the
    /// skill memory itself: batch ridge on the same hidden layer predicts
    /// what the OS-ELM learnt online.
    #[test]
    fn the_skills_own_candidate_predicts_what_its_memory_learnt() {
        let spec = affetto_spec(42);
        // Unaligned, as the candidate below.
        let config = MemoryConfig {
            seed: 42,
            lead: None,
            ..spec.memory
        };
        let mut memory =
            SkillMemory::new(config, "affetto", spec.space.clone(), spec.dof, &spec.dmp)
                .expect("valid");
        let skill = &crate::skills::affetto::AFFETTO;
        let samples = train_randomly(&mut memory, skill, 12, 7);
        let candidate = Candidate {
            input: DurationFeature::LogReciprocal,
            hidden: config.hidden,
            ridge: config.ridge,
            weight_scale: 1.0,
            centre: false,
            align: false,
            factor: None,
        };
        let got = assert_candidate_is_memory(&candidate, &memory, skill, &samples, 42);
        // Another input feature is another model.
        let log = Candidate {
            input: DurationFeature::Log,
            ..candidate
        };
        let train: Vec<&Converged> = samples.iter().collect();
        let other = log
            .fit_predict(&spec.space, 42, &train, &(skill.test_set)())
            .expect("fits");
        assert!(other[0] != got[0]);
    }

    /// The same for arm2's memory, affine in the load: the candidate with
    /// the load a factor is the skill memory (and the plain one is not).
    #[test]
    fn the_load_factor_candidate_is_arm2s_memory() {
        let spec = crate::skills::arm2::arm2_spec(5);
        let mut memory =
            SkillMemory::new(spec.memory, "arm2", spec.space.clone(), spec.dof, &spec.dmp)
                .expect("valid");
        let skill = &crate::skills::arm2::ARM2;
        let samples = train_randomly(&mut memory, skill, 9, 3);
        let candidate = Candidate {
            input: DurationFeature::Linear,
            hidden: spec.memory.hidden,
            ridge: spec.memory.ridge,
            weight_scale: 1.0,
            centre: false,
            align: false,
            factor: Some("load_kg"),
        };
        let got = assert_candidate_is_memory(&candidate, &memory, skill, &samples, 5);
        let plain = Candidate {
            factor: None,
            ..candidate
        };
        let train: Vec<&Converged> = samples.iter().collect();
        let other = plain
            .fit_predict(&spec.space, 5, &train, &(skill.test_set)())
            .expect("fits");
        assert!(other[0] != got[0]);
    }
}
