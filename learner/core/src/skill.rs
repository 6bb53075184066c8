//! A skill on the learner side: its settings, its memory, its delay.
//!
//! A skill is one family of tasks on one kind of robot (e.g. arm2 tracking
//! shape s with load m). The learner keeps, per skill, the skill memory
//! PS(τ), the input → output delays measured on its tasks, and the
//! DMP maps to encode ILC updates. [`Skill::train`] is one pass of the
//! bootstrapping loop (paper Fig. 3): θ₀ = PS(τ) → ILC until the stop rule →
//! consolidate (τ, θ*). [`Skill::evaluate`] runs tasks with θ = PS(τ) and no ILC.

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::{Task, TaskSpace};
use thiserror::Error;

use crate::delay::{io_delay, pulse_delay, DelayEstimate, DelayHistory, DelayMethod, DelaySource};
use crate::optimize::{optimize, IlcConfig, IlcError, IlcOutcome};
use crate::runner::{RolloutRunner, RunnerError};
use crate::skill_memory::{MemoryConfig, MemoryError, SkillMemory};
use crate::stop::StopReason;
use crate::store::{
    self, CommitError, Entry, MemoryStore, Recovery, Sample, SessionTag, State, StoreError,
};

/// Everything the learner needs to know of a skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillSpec {
    /// Skill name, e.g. `"arm2"`.
    pub name: String,
    /// Controlled DOF.
    pub dof: usize,
    /// Task space τ.
    pub space: TaskSpace,
    /// DMP of the feed-forward signal.
    pub dmp: DmpConfig,
    /// ILC settings.
    pub ilc: IlcConfig,
    /// Skill memory settings.
    pub memory: MemoryConfig,
    /// The task a delay probe runs on ([`DelayMethod::probes`]): short, so
    /// that a bump of one basis function is narrow.
    #[serde(default)]
    pub probe_task: Option<Task>,
}

impl SkillSpec {
    /// Sets the ILC's delay method; a probing one needs a probe task.
    pub fn set_delay_method(&mut self, method: DelayMethod) -> Result<(), String> {
        if method.probes() && self.probe_task.is_none() {
            return Err(format!(
                "the {} skill has no probe task, so no probing delay method",
                self.name
            ));
        }
        self.ilc.delay_method = method;
        Ok(())
    }
}

pub use crate::optimize::TaskStart;

/// Feed-forward bumps of a delay probe.
pub const PROBE_REPEATS: usize = 8;
/// Probes run before a skill gives up on one (each after the last gave no
/// reading its delay method takes: [`pulse_delay`] refuses a peak at its
/// first tap, the correlation lag a lag of 0).
const PROBE_ATTEMPTS: usize = 3;
/// Height of a probe bump's basis weight in the feed-forward's units
/// (Affetto: kPa) over `k_s`; the decoded bump peaks at about a third of it
/// (≈ 140 kPa on the Affetto probe task). On the smooth model the reading
/// does not depend on it (300 ms at 200, 400 and 600). On the flow model a
/// bump of 200 (69 kPa) sits at the seals' breakaway on four of six joints:
/// it frees them late or not at all, and its pulse peak read 300–467 ms
/// from plant seed to plant seed; at 400 every joint moves, the pulse peak
/// reads 267 ms and the correlation lag 333–367 ms on all 16 plant seeds
/// tried (`docs/ilc.md`, "The probe's bump and the seals' breakaway", "The
/// probe's two readings").
pub const PROBE_HEIGHT: f64 = 400.0;

/// The two readings of one delay probe ([`Skill::probe_readings`]), each
/// `None` when its estimator found nothing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProbeReading {
    /// [`pulse_delay`]: where the deconvolved pulse response peaks, the
    /// loop's delay (what `experiment plant` reports as the plant's).
    pub pulse: Option<DelayEstimate>,
    /// [`io_delay`]: the lag at which the bump and its response correlate
    /// best (Affetto's ILC delay, [`DelayMethod::ProbeCorrelation`]).
    pub correlation: Option<DelayEstimate>,
}

impl ProbeReading {
    /// The reading a delay method uses: the pulse delay for
    /// [`DelayMethod::Probe`], the correlation lag for
    /// [`DelayMethod::ProbeCorrelation`], none for a method without a probe.
    #[must_use]
    pub fn for_method(&self, method: DelayMethod) -> Option<DelayEstimate> {
        match method {
            DelayMethod::Probe => self.pulse,
            DelayMethod::ProbeCorrelation => self.correlation,
            DelayMethod::CrossCorrelation => None,
        }
    }
}

/// Why a skill operation failed.
#[derive(Debug, Error)]
pub enum SkillError {
    /// The robot side could not run a rollout.
    #[error(transparent)]
    Runner(#[from] RunnerError),
    /// The memory refused τ or θ.
    #[error(transparent)]
    Memory(#[from] MemoryError),
    /// ILC failed.
    #[error(transparent)]
    Ilc(#[from] IlcError),
    /// The durable memory failed (`--memory`).
    #[error(transparent)]
    Store(#[from] StoreError),
}

impl From<CommitError> for SkillError {
    fn from(e: CommitError) -> Self {
        match e {
            CommitError::Refused(m) => Self::Memory(m),
            CommitError::Store(s) => Self::Store(s),
        }
    }
}

/// The result of training one task.
#[derive(Clone, Debug)]
pub struct TaskReport {
    /// The task.
    pub task: Task,
    /// Rollouts the ILC needed, the first (θ₀ = PS(τ)) included.
    pub rollouts: usize,
    /// MSE of the first rollout.
    pub first_mse: f64,
    /// MSE of the best rollout, whose θ was consolidated.
    pub best_mse: f64,
    /// Why the ILC stopped.
    pub reason: StopReason,
    /// Delay used for this task.
    pub delay: DelayEstimate,
    /// Memory version after consolidation.
    pub version: u64,
}

/// The journal entry that consolidates `outcome` on `task` as memory
/// version `version` (of the session task `tag`, if any).
#[must_use]
pub fn sample_of(
    task: &Task,
    outcome: &IlcOutcome,
    version: u64,
    tag: Option<SessionTag>,
) -> Sample {
    Sample {
        version,
        task: task.clone(),
        theta: outcome.best_theta.clone(),
        delay: outcome.delay,
        rollouts: outcome.rollouts() as u64,
        first_mse: outcome.mse[0],
        best_mse: outcome.best_mse(),
        stop: format!("{:?}", outcome.reason),
        session: tag,
    }
}

/// A skill being learnt: its settings and its state (memory and delay
/// history), durable when it was opened on a memory directory.
#[derive(Debug)]
pub struct Skill {
    spec: SkillSpec,
    state: State,
    store: Option<MemoryStore>,
    maps: MapCache,
}

impl Skill {
    /// A skill with an untrained memory, in RAM only.
    pub fn new(spec: SkillSpec) -> Result<Self, SkillError> {
        let memory = SkillMemory::new(
            spec.memory,
            &spec.name,
            spec.space.clone(),
            spec.dof,
            &spec.dmp,
        )?;
        Ok(Self {
            maps: MapCache::new(spec.dmp.clone()),
            state: State {
                memory,
                delays: DelayHistory::default(),
                floors: crate::floor::FloorHistory::default(),
            },
            store: None,
            spec,
        })
    }

    /// The skill with its state in the memory directory `dir` (created if
    /// need be): recovered from it, and every later change journalled there
    /// before it takes effect ([`crate::store`]).
    pub fn open(spec: SkillSpec, dir: &std::path::Path) -> Result<(Self, Recovery), SkillError> {
        let mut skill = Self::new(spec)?;
        let fresh = skill.state.clone();
        let (store, state, recovery) = MemoryStore::open(dir, fresh)?;
        skill.state = state;
        skill.store = Some(store);
        Ok((skill, recovery))
    }

    /// The memory directory, if the state is durable.
    #[must_use]
    pub fn store(&self) -> Option<&MemoryStore> {
        self.store.as_ref()
    }

    /// Applies `entry`: journalled first when the skill has a store.
    fn commit(&mut self, entry: Entry) -> Result<(), SkillError> {
        match &mut self.store {
            Some(store) => store.commit(&mut self.state, entry)?,
            None => store::apply(&mut self.state, &entry)?,
        }
        Ok(())
    }

    /// The settings.
    #[must_use]
    pub fn spec(&self) -> &SkillSpec {
        &self.spec
    }

    /// The skill memory.
    #[must_use]
    pub fn memory(&self) -> &SkillMemory {
        &self.state.memory
    }

    /// The skill's delay prior (median input → output delay of its tasks).
    #[must_use]
    pub fn delay(&self) -> Option<DelayEstimate> {
        self.state.delays.prior()
    }

    /// True when the skill's delay comes from a probe that has not run yet.
    #[must_use]
    pub fn needs_probe(&self) -> bool {
        self.spec.ilc.delay_method.probes()
            && self.spec.ilc.fixed_delay_s.is_none()
            && self.state.delays.prior().is_none()
    }

    /// The delay probe ([`DelayMethod::probes`]): on the probe task, a
    /// warm-up rollout with zero feed-forward (not used), then
    /// `PROBE_REPEATS` pairs of a rollout with zero feed-forward and one
    /// with a bump of the middle basis function on every joint
    /// (`PROBE_HEIGHT`), in the order zero, bump, bump, zero, …; its two
    /// readings between the two averages ([`ProbeReading`]) are the
    /// [`pulse_delay`] and the [`io_delay`], and the skill's delay method
    /// picks the one that becomes its delay for every task
    /// ([`ProbeReading::for_method`]). A probe that gives no reading is run again, up
    /// to `PROBE_ATTEMPTS` in all; after that the skill has no delay and its
    /// tasks fall back as without a probe ([`crate::optimize`]), and the
    /// next task probes again. The rollouts are not part of any task's count.
    /// Without the warm-up the flow model's probe read 0 ms on a fresh plant
    /// (its first rollout after rest differs from the next by more than the
    /// bump's response). A probe costs 17 rollouts, a skill whose
    /// probes all fail 51 before each of its tasks.
    pub fn probe_delay<R: RolloutRunner + ?Sized>(
        &mut self,
        runner: &mut R,
    ) -> Result<Option<DelayEstimate>, SkillError> {
        let d = Self::measure_probe(&self.spec, runner)?;
        if let Some(d) = d {
            self.record_probe(d)?;
        }
        Ok(d)
    }

    /// Records a delay [`Skill::measure_probe`] measured (journalled first,
    /// with a durable memory).
    pub fn record_probe(&mut self, d: DelayEstimate) -> Result<(), SkillError> {
        self.commit(Entry::Probe(d))
    }

    /// The rollouts and the estimate of [`Skill::probe_delay`], without the
    /// skill: a session runs them without holding it (the `predict`
    /// queryable and the other edges' workers need it meanwhile), then
    /// [`Skill::record_probe`]s the result.
    pub fn measure_probe<R: RolloutRunner + ?Sized>(
        spec: &SkillSpec,
        runner: &mut R,
    ) -> Result<Option<DelayEstimate>, SkillError> {
        Ok(Self::probe_readings(spec, runner)?.for_method(spec.ilc.delay_method))
    }

    /// Both readings of the probe [`Skill::measure_probe`] runs (up to
    /// `PROBE_ATTEMPTS` probes, until the one the skill's delay method
    /// uses is there; with a method that does not probe, until either is):
    /// what `experiment plant` reports. Empty without a probe task.
    pub fn probe_readings<R: RolloutRunner + ?Sized>(
        spec: &SkillSpec,
        runner: &mut R,
    ) -> Result<ProbeReading, SkillError> {
        let mut reading = ProbeReading::default();
        let Some(task) = spec.probe_task.clone() else {
            return Ok(reading);
        };
        let method = spec.ilc.delay_method;
        for _ in 0..PROBE_ATTEMPTS {
            reading = Self::probe_once(spec, &task, runner)?;
            let done = if method.probes() {
                reading.for_method(method).is_some()
            } else {
                reading.pulse.is_some() || reading.correlation.is_some()
            };
            if done {
                break;
            }
        }
        Ok(reading)
    }

    /// One probe of [`Skill::probe_delay`]: its warm-up and pairs on `task`.
    fn probe_once<R: RolloutRunner + ?Sized>(
        spec: &SkillSpec,
        task: &Task,
        runner: &mut R,
    ) -> Result<ProbeReading, SkillError> {
        let per_dof = spec.dmp.params_per_dof();
        let zero = Theta::zeros(spec.dof, per_dof);
        let mut bump = zero.clone();
        let k = spec.dmp.basis / 2;
        for j in 0..spec.dof {
            bump.of_dof_mut(j)[k] = PROBE_HEIGHT * spec.dmp.k_s;
        }
        // A warm-up rollout first, not used: a plant's first rollout after
        // rest (integrators, regulator play, stiction) differs from the next
        // ones by more than the bump's response on the flow model. Then
        // PROBE_REPEATS rollouts of each, averaged, in the order zero, bump,
        // bump, zero, … so that a drift from rollout to rollout cancels;
        // every rollout has its own transport delay, whose effect on a moving
        // task averages out while the bump's response adds up.
        runner.rollout(task, &zero)?;
        let add = |sum: &mut RolloutRecord, r: &RolloutRecord| {
            for (x, y) in sum.q.as_mut_slice().iter_mut().zip(r.q.as_slice()) {
                *x += y;
            }
        };
        let mut a = runner.rollout(task, &zero)?;
        let mut b = runner.rollout(task, &bump)?;
        for i in 1..PROBE_REPEATS {
            let bump_first = i % 2 == 1;
            for bumped in [bump_first, !bump_first] {
                let r = runner.rollout(task, if bumped { &bump } else { &zero })?;
                add(if bumped { &mut b } else { &mut a }, &r);
            }
        }
        let w = 1.0 / PROBE_REPEATS as f64;
        a.q.as_mut_slice().iter_mut().for_each(|x| *x *= w);
        b.q.as_mut_slice().iter_mut().for_each(|x| *x *= w);
        let period = a.q.period_s();
        let max = (spec.ilc.max_delay_s / period.max(f64::MIN_POSITIVE)).round() as usize;
        let reading = |steps: Option<usize>, source| {
            steps.map(|steps| DelayEstimate::new(steps, period, source))
        };
        Ok(ProbeReading {
            pulse: reading(pulse_delay(&a, &b, max), DelaySource::Probe),
            // q(t) is read before u(t) is sent: a lag of 0 is no reading.
            correlation: reading(
                io_delay(&a, &b, max).filter(|&d| d > 0),
                DelaySource::ProbeCorrelation,
            ),
        })
    }

    /// Runs ILC on `task` from θ₀ = PS(τ) without consolidating (nor
    /// recording its delay; [`Skill::finish_task`] does both). Runs the
    /// skill's delay probe first if it needs one.
    pub fn optimize<R: RolloutRunner + ?Sized>(
        &mut self,
        runner: &mut R,
        task: &Task,
    ) -> Result<IlcOutcome, SkillError> {
        if self.needs_probe() {
            self.probe_delay(runner)?;
        }
        let start = self.begin_task(task)?;
        let outcome = optimize(
            runner,
            task,
            start.theta0,
            &self.spec.ilc,
            &mut self.maps,
            start.prior,
            start.floor,
        )?;
        Ok(outcome)
    }

    /// One bootstrapping step: ILC from PS(τ), then consolidate (τ, θ*).
    pub fn train<R: RolloutRunner + ?Sized>(
        &mut self,
        runner: &mut R,
        task: &Task,
    ) -> Result<TaskReport, SkillError> {
        let outcome = self.optimize(runner, task)?;
        self.finish_task(task, &outcome)
    }

    /// What an ILC run on `task` needs from the skill, for running it without
    /// holding the skill (several edges at once): θ₀ = PS(τ), the delay
    /// prior and, with the stop rule's floor rule on, the task's floor.
    pub fn begin_task(&self, task: &Task) -> Result<TaskStart, SkillError> {
        let floor = match self.spec.ilc.stop.floor_margin {
            Some(_) => self.state.floors.estimate(
                &self
                    .state
                    .memory
                    .space()
                    .scale(task)
                    .map_err(MemoryError::from)?,
            ),
            None => None,
        };
        Ok(TaskStart {
            theta0: self.state.memory.predict(task)?,
            prior: self.state.delays.prior(),
            floor,
        })
    }

    /// Consolidates the outcome of an ILC run on `task` (see [`Skill::begin_task`])
    /// and records the delay it measured.
    pub fn finish_task(
        &mut self,
        task: &Task,
        outcome: &IlcOutcome,
    ) -> Result<TaskReport, SkillError> {
        self.finish_session_task(task, outcome, None)
    }

    /// [`Skill::finish_task`] for the task `tag` of a training session (a
    /// session resumed after a crash skips the tags already consolidated).
    /// With a memory directory the sample is on disk when this returns.
    pub fn finish_session_task(
        &mut self,
        task: &Task,
        outcome: &IlcOutcome,
        tag: Option<SessionTag>,
    ) -> Result<TaskReport, SkillError> {
        let version = self.state.memory.version() + 1;
        self.commit(Entry::Sample(sample_of(task, outcome, version, tag)))?;
        Ok(TaskReport {
            task: task.clone(),
            rollouts: outcome.rollouts(),
            first_mse: outcome.mse[0],
            best_mse: outcome.best_mse(),
            reason: outcome.reason,
            delay: outcome.delay,
            version,
        })
    }

    /// Joint-space MSE of each task run with θ = PS(τ), no ILC (the rollouts
    /// are independent: a runner may run them at once).
    pub fn evaluate<R: RolloutRunner + ?Sized>(
        &self,
        runner: &mut R,
        tasks: &[Task],
    ) -> Result<Vec<f64>, SkillError> {
        let jobs = tasks
            .iter()
            .map(|t| Ok((t.clone(), self.state.memory.predict(t)?)))
            .collect::<Result<Vec<_>, SkillError>>()?;
        runner
            .rollout_many(&jobs)
            .into_iter()
            .map(|r| Ok(r?.mse()))
            .collect()
    }
}
