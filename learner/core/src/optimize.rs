//! The ILC loop on one task (paper Fig. 3, loop 2).
//!
//! ```text
//! θ₀ = PS(τ); run θ₀                                   rollout 1
//! repeat: θ_{j+1} = ILC(record_j, d)  (eq. 3 + re-encode); run θ_{j+1}
//! until the stop rule fires; return the best θ (lowest MSE) and its record.
//! ```
//!
//! * **Delay d** ([`crate::delay`]): the first update uses the skill's prior
//!   (median input → output delay of earlier tasks) or, for a skill's very
//!   first task, the paper's tracking-lag estimate on rollout 1. Between
//!   rollouts 1 and 2 the input → output delay of this task is measured and
//!   used for every later update of the task. With a fixed delay
//!   ([`IlcConfig::fixed_delay_s`]), or a probing skill's probe
//!   ([`DelayMethod::probes`], Affetto) as the prior, that delay is used for
//!   every update and nothing is measured. It is never re-estimated from
//!   the tracking error, which collapses as the tracking improves.
//! * **Divergence guard.** If a rollout's MSE exceeds twice the best, the
//!   gains are halved and the next update starts from the best record.
//! * Updates otherwise start from the latest record (plain ILC iteration).
//! * **Law** ([`IlcLaw`]): the paper's PD-type update of eq. 3
//!   ([`crate::ilc`]), or the lifted update ([`crate::lifted`]): from the
//!   second update on, a step through the plant's impulse response fitted on
//!   every pair of consecutive rollouts of the task so far (the first update
//!   is the PD law's, which needs no model).

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{DmpConfigError, MapCache, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;
use thiserror::Error;

use crate::delay::{estimate_delay, DelayEstimate, DelayMethod, DelaySource};
use crate::ilc::{IlcGains, IlcStep};
use crate::lifted::{self, ImpulseFit, LiftedGains};
use crate::runner::{RolloutRunner, RunnerError};
use crate::stop::{StopReason, StopRule, StopTracker};

/// ILC settings of a skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IlcConfig {
    /// Learning gains per DOF.
    pub gains: IlcGains,
    /// Gaussian error-filter window in control steps.
    pub window: usize,
    /// Largest delay the estimators consider, s.
    pub max_delay_s: f64,
    /// A fixed delay, s: no estimation at all when set.
    #[serde(default)]
    pub fixed_delay_s: Option<f64>,
    /// The input → output estimator used between a task's first two rollouts.
    #[serde(default)]
    pub delay_method: DelayMethod,
    /// Stop rule.
    pub stop: StopRule,
    /// The update law.
    #[serde(default)]
    pub law: IlcLaw,
}

/// Which update the ILC applies (module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum IlcLaw {
    /// The paper's PD-type law (eq. 3) with the skill's gains, delay and
    /// Gaussian window.
    #[default]
    PdType,
    /// The model-based θ-space step of [`crate::lifted`].
    Lifted(LiftedGains),
}

/// Why an ILC run failed.
#[derive(Debug, Error)]
pub enum IlcError {
    /// The robot side could not run a rollout.
    #[error(transparent)]
    Runner(#[from] RunnerError),
    /// The DMP configuration does not fit the rollout's period.
    #[error(transparent)]
    Dmp(#[from] DmpConfigError),
}

/// What one ILC run on one task produced.
#[derive(Clone, Debug)]
pub struct IlcOutcome {
    /// θ of the best rollout.
    pub best_theta: Theta,
    /// The best rollout.
    pub best_record: RolloutRecord,
    /// MSE of every rollout, in order (the first is θ₀ = PS(τ)).
    pub mse: Vec<f64>,
    /// Why it stopped.
    pub reason: StopReason,
    /// The delay used from the second update on (the task's own measurement
    /// when one could be made).
    pub delay: DelayEstimate,
    /// How often the divergence guard halved the gains.
    pub gain_halvings: u32,
}

impl IlcOutcome {
    /// Rollouts executed, the first included.
    #[must_use]
    pub fn rollouts(&self) -> usize {
        self.mse.len()
    }

    /// Best MSE.
    #[must_use]
    pub fn best_mse(&self) -> f64 {
        self.best_record.mse()
    }
}

/// Where an ILC run on a task starts ([`crate::skill::Skill::begin_task`]).
#[derive(Clone, Debug)]
pub struct TaskStart {
    /// θ₀ = PS(τ).
    pub theta0: Theta,
    /// The skill's delay prior.
    pub prior: Option<DelayEstimate>,
    /// The task's expected floor ([`crate::floor`]), when the stop rule uses one.
    pub floor: Option<f64>,
}

/// One rollout of an ILC run, as an observer of [`optimize_observed`] sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RolloutSeen {
    /// Its index in the task's run, from 1 (1: θ₀ = PS(τ)).
    pub rollout: usize,
    /// Its MSE.
    pub mse: f64,
    /// The task's delay estimate as of this rollout: on rollout 1 the one
    /// the first update uses (the prior, or the tracking lag); from rollout
    /// 2 on the one measured between rollouts 1 and 2, which every later
    /// update uses.
    pub delay: DelayEstimate,
}

/// Runs ILC on `task` from `theta0` until the stop rule fires.
///
/// `maps` holds the DMP maps used to re-encode updates; `prior` is the
/// skill's delay from earlier tasks, if any; `floor` the task's expected
/// floor for the stop rule's floor rule ([`crate::floor`]), if known.
pub fn optimize<R: RolloutRunner + ?Sized>(
    runner: &mut R,
    task: &Task,
    theta0: Theta,
    config: &IlcConfig,
    maps: &mut MapCache,
    prior: Option<DelayEstimate>,
    floor: Option<f64>,
) -> Result<IlcOutcome, IlcError> {
    let start = TaskStart {
        theta0,
        prior,
        floor,
    };
    optimize_observed(runner, task, start, config, maps, &mut |_| {})
}

/// [`optimize`], telling `observer` of every rollout as its MSE is known
/// (a live view of the run: the learner publishes it as its progress).
pub fn optimize_observed<R: RolloutRunner + ?Sized>(
    runner: &mut R,
    task: &Task,
    start: TaskStart,
    config: &IlcConfig,
    maps: &mut MapCache,
    observer: &mut dyn FnMut(&RolloutSeen),
) -> Result<IlcOutcome, IlcError> {
    let TaskStart {
        theta0,
        prior,
        floor,
    } = start;
    let first = runner.rollout(task, &theta0)?;
    let period = first.q.period_s();
    // The rollout's length and period select the DMP map (built on first use).
    let map = maps.get(first.q.len(), period)?;
    let max_shift = (config.max_delay_s / period.max(f64::MIN_POSITIVE)).round() as usize;
    let fixed = config
        .fixed_delay_s
        .map(|s| {
            DelayEstimate::new(
                (s / period.max(f64::MIN_POSITIVE)).round() as usize,
                period,
                DelaySource::Configured,
            )
        })
        .or(prior.filter(|_| config.delay_method.probes()));
    let mut delay = fixed.or(prior).unwrap_or_else(|| {
        DelayEstimate::new(
            estimate_delay(&first.q_ref, &first.q, max_shift),
            period,
            DelaySource::TrackingLag,
        )
    });
    let mut tracker = StopTracker::with_floor(config.stop, floor);
    let mut mse = vec![first.mse()];
    tracker.observe(mse[0]);
    observer(&RolloutSeen {
        rollout: 1,
        mse: mse[0],
        delay,
    });
    let mut step = IlcStep::new(config.window);
    let mut best = (theta0, first);
    // The record the next update starts from, when it is not the best one.
    let mut latest: Option<RolloutRecord> = None;
    let mut scale = 1.0;
    let mut gain_halvings = 0;
    // The lifted law's model: impulse responses of L = 2 d_max + 1 taps.
    let mut fit = matches!(config.law, IlcLaw::Lifted(_))
        .then(|| ImpulseFit::new(best.1.q.channels(), 2 * max_shift + 1));
    while tracker.verdict().is_none() {
        let from = latest.as_ref().unwrap_or(&best.1);
        let theta = match (config.law, &fit) {
            (IlcLaw::Lifted(gains), Some(fit)) if fit.pairs() > 0 => {
                let h = fit.impulse_responses();
                map.encode(&lifted::next_signal(from, &h, &gains, scale, map))
            }
            _ => step.update(from, delay.steps, &config.gains, scale, map),
        };
        let record = runner.rollout(task, &theta)?;
        if let Some(fit) = &mut fit {
            fit.add(from, &record);
        }
        if mse.len() == 1 && fixed.is_none() {
            if let Some(d) = crate::delay::io_delay(from, &record, max_shift) {
                delay = DelayEstimate::new(d, period, DelaySource::InputOutput);
            }
        }
        let m = record.mse();
        mse.push(m);
        observer(&RolloutSeen {
            rollout: mse.len(),
            mse: m,
            delay,
        });
        let best_before = tracker.best();
        if tracker.observe(m) {
            best = (theta, record);
            latest = None;
        } else if m > 2.0 * best_before {
            scale *= 0.5;
            gain_halvings += 1;
            latest = None;
        } else {
            latest = Some(record);
        }
    }
    let reason = tracker.verdict().unwrap_or(StopReason::Cap);
    Ok(IlcOutcome {
        best_theta: best.0,
        best_record: best.1,
        mse,
        reason,
        delay,
        gain_halvings,
    })
}
