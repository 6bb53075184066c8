//! `skillmem.Skill`: a skill's settings and memory, learning on any robot
//! with a Python driver.
//!
//! ```python
//! skill = skillmem.Skill("arm2", seed=0)        # or "affetto", or a spec dict
//! out = skill.optimize(rollout, task)            # ILC alone from PS(τ)
//! out = skill.train(rollout, task)               # … then (τ, θ*) into the memory
//! ```
//!
//! `rollout` is a callable `u_ffwd (samples × DOF) → q (samples × DOF)`:
//! the robot plays the feed-forward under its own feedback controller and
//! returns the measured joint positions. The ILC is skillmem-core's
//! (`skillmem_core::optimize`: the skill's law, delay estimation and stop
//! rule); `train` is `Skill::train` (the bootstrapping step of the paper's
//! Fig. 3), and its memory is journalled in memory (`Skill.memory`,
//! `Skill.save(DIR)`: the learner's `--memory DIR` format).
//!
//! A custom skill is a dict: `name`, `dof`, `axes` (`[[name, low, high], …]`),
//! `period_s`, `reference` (a callable `task → q̃`, samples × DOF) and
//! optionally `dmp` (`{"basis", "k_s"}`), `ilc` (`{"kp", "kd", "window",
//! "max_delay_s", "tolerance", "min_gain", "patience", "max_rollouts"}`) and
//! `memory` (`{"hidden", "ridge", "seed"}`); the defaults are the paper's
//! (K = 20, H = 50, λ = 1e-3) and arm2's stop rule.

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use skillmem_core::delay::DelayMethod;
use skillmem_core::ilc::IlcGains;
use skillmem_core::optimize::{IlcConfig, IlcLaw, IlcOutcome};
use skillmem_core::skill::{sample_of, Skill as CoreSkill, SkillSpec};
use skillmem_core::skill_memory::MemoryConfig;
use skillmem_core::stop::StopRule;
use skillmem_core::store::{Entry, Meta};
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::signal::Signal;
use skillmem_shared::task::{Task, TaskSpace};

use crate::err;
use crate::memory::Memory;
use crate::plants::control_reference;
use crate::runner::{array_to_signal, signal_to_array, theta_to_array, PyRunner};

/// Where a skill's references come from.
enum References {
    Arm2(Box<Arm2Robot>),
    Affetto(Box<AffettoRobot>),
    /// A Python callable `task → q̃` at `period_s`.
    Python(Py<PyAny>, f64),
}

impl References {
    fn of(&self, py: Python<'_>, task: &Task) -> PyResult<Signal> {
        match self {
            References::Arm2(r) => control_reference(r.as_ref(), task),
            References::Affetto(r) => control_reference(r.as_ref(), task),
            References::Python(f, period) => {
                let q = f.bind(py).call1((task.0.clone(),))?;
                let q = q
                    .extract::<numpy::PyReadonlyArray2<'_, f64>>()
                    .map_err(|_| {
                        err::value(
                            "the reference must return q̃ as a float64 array of samples × DOF",
                        )
                    })?;
                array_to_signal(&q, *period, "the reference")
            }
        }
    }
}

/// What one ILC run on a task gave.
#[pyclass(module = "skillmem", unsendable)]
pub struct Outcome {
    /// MSE of every rollout, in order (the first: θ₀ = PS(τ)).
    #[pyo3(get)]
    mse: Vec<f64>,
    /// The best rollout's MSE.
    #[pyo3(get)]
    best_mse: f64,
    /// Rollouts run, the first included.
    #[pyo3(get)]
    rollouts: usize,
    /// Why the ILC stopped: "Tolerance", "Stalled", "Cap" or "Floor".
    #[pyo3(get)]
    stop: String,
    /// The delay used from the second update on, s.
    #[pyo3(get)]
    delay_s: f64,
    /// The memory's version after `train` (`None` after `optimize`).
    #[pyo3(get)]
    version: Option<u64>,
    best: Theta,
}

#[pymethods]
impl Outcome {
    /// The best θ, DOF × (K + 2).
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        theta_to_array(py, &self.best)
    }

    fn __repr__(&self) -> String {
        format!(
            "Outcome(rollouts={}, best_mse={:e}, stop={:?})",
            self.rollouts, self.best_mse, self.stop
        )
    }
}

impl Outcome {
    fn of(o: &IlcOutcome, version: Option<u64>) -> Self {
        Self {
            mse: o.mse.clone(),
            best_mse: o.best_mse(),
            rollouts: o.rollouts(),
            stop: format!("{:?}", o.reason),
            delay_s: o.delay.seconds,
            version,
            best: o.best_theta.clone(),
        }
    }
}

/// A skill: its settings (ILC, DMP, memory) and its memory.
#[pyclass(module = "skillmem", unsendable)]
pub struct Skill {
    inner: CoreSkill,
    references: References,
    /// Every change of the memory, as the learner's journal holds them.
    entries: Vec<Entry>,
    meta: Meta,
}

fn get<'py, T>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<T>>
where
    T: for<'a> FromPyObject<'a, 'py>,
    for<'a> <T as FromPyObject<'a, 'py>>::Error: Into<PyErr>,
{
    match d.get_item(key)? {
        Some(v) => v.extract::<T>().map(Some).map_err(|e| {
            let e: PyErr = e.into();
            err::value(format!("spec field {key:?}: {e}"))
        }),
        None => Ok(None),
    }
}

/// A custom skill's spec from its dict (module doc).
fn custom(spec: &Bound<'_, PyDict>, seed: u64) -> PyResult<(SkillSpec, References)> {
    let need = |key: &str| err::value(format!("a skill spec needs {key:?}"));
    let name: String = get(spec, "name")?.ok_or_else(|| need("name"))?;
    let dof: usize = get(spec, "dof")?.ok_or_else(|| need("dof"))?;
    let axes: Vec<Bound<'_, PyAny>> = get(spec, "axes")?.ok_or_else(|| need("axes"))?;
    let axes = axes
        .iter()
        .map(|a| {
            let v: Vec<Bound<'_, PyAny>> = a.extract()?;
            match v.as_slice() {
                [name, lo, hi] => Ok((
                    name.extract::<String>()?,
                    lo.extract::<f64>()?,
                    hi.extract::<f64>()?,
                )),
                _ => Err(err::value("an axis is [name, low, high]")),
            }
        })
        .collect::<PyResult<Vec<(String, f64, f64)>>>()
        .map_err(|e| err::value(format!("spec field \"axes\": {e}")))?;
    let period_s: f64 = get(spec, "period_s")?.ok_or_else(|| need("period_s"))?;
    let reference: Py<PyAny> = get(spec, "reference")?.ok_or_else(|| need("reference"))?;
    let bounds: Vec<(&str, f64, f64)> = axes
        .iter()
        .map(|(n, lo, hi)| (n.as_str(), *lo, *hi))
        .collect();
    let space = TaskSpace::from_bounds(&bounds).map_err(err::value)?;
    let mut dmp = DmpConfig::default();
    if let Some(d) = get::<Bound<'_, PyDict>>(spec, "dmp")? {
        dmp.basis = get(&d, "basis")?.unwrap_or(dmp.basis);
        dmp.k_s = get(&d, "k_s")?.unwrap_or(dmp.k_s);
    }
    let arm2 = skillmem_core::skills::arm2::arm2_spec(0).ilc;
    let mut ilc = IlcConfig {
        gains: IlcGains {
            kp: vec![1.0; dof],
            kd: vec![0.0; dof],
        },
        window: arm2.window,
        max_delay_s: arm2.max_delay_s,
        fixed_delay_s: None,
        delay_method: DelayMethod::CrossCorrelation,
        stop: StopRule {
            tolerance_mse: 0.0,
            ..arm2.stop
        },
        law: IlcLaw::default(),
    };
    if let Some(d) = get::<Bound<'_, PyDict>>(spec, "ilc")? {
        ilc.gains.kp = get(&d, "kp")?.unwrap_or(ilc.gains.kp);
        ilc.gains.kd = get(&d, "kd")?.unwrap_or(ilc.gains.kd);
        ilc.window = get(&d, "window")?.unwrap_or(ilc.window);
        ilc.max_delay_s = get(&d, "max_delay_s")?.unwrap_or(ilc.max_delay_s);
        ilc.stop.tolerance_mse = get(&d, "tolerance")?.unwrap_or(ilc.stop.tolerance_mse);
        ilc.stop.min_gain = get(&d, "min_gain")?.unwrap_or(ilc.stop.min_gain);
        ilc.stop.patience = get(&d, "patience")?.unwrap_or(ilc.stop.patience);
        ilc.stop.max_rollouts = get(&d, "max_rollouts")?.unwrap_or(ilc.stop.max_rollouts);
    }
    if ilc.gains.kp.len() != dof || ilc.gains.kd.len() != dof {
        return Err(err::value(format!(
            "ilc kp and kd need {dof} gains each (one per DOF)"
        )));
    }
    let mut memory = MemoryConfig {
        seed,
        ..MemoryConfig::default()
    };
    if let Some(d) = get::<Bound<'_, PyDict>>(spec, "memory")? {
        memory.hidden = get(&d, "hidden")?.unwrap_or(memory.hidden);
        memory.ridge = get(&d, "ridge")?.unwrap_or(memory.ridge);
        memory.seed = get(&d, "seed")?.unwrap_or(memory.seed);
    }
    let spec = SkillSpec {
        name,
        dof,
        space,
        dmp,
        ilc,
        memory,
        probe_task: None,
    };
    Ok((spec, References::Python(reference, period_s)))
}

impl Skill {
    /// Runs the ILC on `task` through `rollout` (and the skill's probe
    /// first, if it needs one, recorded as the learner records it).
    fn run(
        &mut self,
        py: Python<'_>,
        rollout: &Bound<'_, PyAny>,
        task: &Task,
    ) -> PyResult<IlcOutcome> {
        let probe = self.inner.needs_probe();
        let references = &self.references;
        let mut reference = |t: &Task| references.of(py, t);
        let mut runner = PyRunner {
            py,
            rollout,
            reference: &mut reference,
            maps: MapCache::new(self.inner.spec().dmp.clone()),
            error: None,
        };
        let result = self.inner.optimize(&mut runner, task);
        if let Some(e) = runner.error.take() {
            return Err(e);
        }
        let out = result.map_err(|e| err::runtime(&e))?;
        if probe {
            if let Some(d) = self.inner.delay() {
                self.entries.push(Entry::Probe(d));
            }
        }
        Ok(out)
    }
}

#[pymethods]
impl Skill {
    /// `Skill("arm2")`, `Skill("affetto")` (the learner's skills, the
    /// simulated plants' references) or `Skill({...})` (module doc); the
    /// memory's hidden weights drawn from `seed`.
    #[new]
    #[pyo3(signature = (skill, seed = 0))]
    fn new(skill: &Bound<'_, PyAny>, seed: u64) -> PyResult<Self> {
        let (spec, references) = if let Ok(name) = skill.extract::<String>() {
            let def = skillmem_core::skills::find(&name).map_err(err::value)?;
            let refs = match def.name {
                "arm2" => References::Arm2(Box::default()),
                "affetto" => References::Affetto(Box::default()),
                other => return Err(err::value(format!("no reference model for {other:?}"))),
            };
            ((def.spec)(seed), refs)
        } else if let Ok(d) = skill.cast::<PyDict>() {
            custom(d, seed)?
        } else {
            return Err(err::value(
                "a skill is \"arm2\", \"affetto\" or a spec dict",
            ));
        };
        let inner = CoreSkill::new(spec).map_err(|e| err::runtime(&e))?;
        let meta = Meta::of(inner.memory());
        Ok(Self {
            inner,
            references,
            entries: Vec::new(),
            meta,
        })
    }

    /// ILC alone on `task` from θ₀ = PS(τ) until the stop rule; the memory
    /// is not changed.
    fn optimize(
        &mut self,
        py: Python<'_>,
        rollout: &Bound<'_, PyAny>,
        task: Vec<f64>,
    ) -> PyResult<Outcome> {
        let out = self.run(py, rollout, &Task(task))?;
        Ok(Outcome::of(&out, None))
    }

    /// The bootstrapping step: ILC from PS(τ), then (τ, θ*) consolidated.
    fn train(
        &mut self,
        py: Python<'_>,
        rollout: &Bound<'_, PyAny>,
        task: Vec<f64>,
    ) -> PyResult<Outcome> {
        let task = Task(task);
        let out = self.run(py, rollout, &task)?;
        let report = self
            .inner
            .finish_task(&task, &out)
            .map_err(|e| err::runtime(&e))?;
        self.entries
            .push(Entry::Sample(sample_of(&task, &out, report.version, None)));
        Ok(Outcome::of(&out, Some(report.version)))
    }

    /// θ = PS(τ), DOF × (K + 2).
    fn predict<'py>(&self, py: Python<'py>, task: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let theta = self
            .inner
            .memory()
            .predict(&Task(task))
            .map_err(err::value)?;
        Ok(theta_to_array(py, &theta))
    }

    /// The reference q̃ of `task`, samples × DOF.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        task: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(signal_to_array(py, &self.references.of(py, &Task(task))?))
    }

    /// The skill's memory now (a copy: its own `consolidate` does not
    /// change the skill's).
    #[getter]
    fn memory(&self) -> PyResult<Memory> {
        Memory::replay(self.meta.clone(), self.entries.clone())
    }

    /// Writes the memory as a new memory directory `dir` (the learner's
    /// `--memory DIR` format).
    fn save(&self, dir: &str) -> PyResult<u64> {
        Memory::write(&self.meta, &self.entries, dir)
    }

    /// The skill's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.spec().name.clone()
    }

    /// Degrees of freedom.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.spec().dof
    }
}
