//! `skillmem` for Python: the learning core (`skillmem-core`) on numpy
//! arrays, for any robot with a Python driver.
//!
//! * [`dmp::Dmp`] — fit a feed-forward signal to θ, decode θ (the DMP of the
//!   paper's eq. 1–2, skillmem's map at the control rate);
//! * [`memory::Memory`] — the OS-ELM skill memory PS(τ) (eq. 4): open a
//!   learner's `--memory DIR`, predict, consolidate, save in that format;
//! * [`skill::Skill`] — one skill's settings and memory: ILC (eq. 3, with
//!   delay estimation and the stop rule) on a Python callable
//!   `u_ffwd (samples × DOF) → q (samples × DOF)`, and the bootstrapping
//!   step (ILC from PS(τ), then consolidate);
//! * [`plants::Arm2`], [`plants::Affetto`] — the simulated plants under their
//!   own feedback controllers, `rollout(task, u_ffwd) → q`;
//! * [`training_tasks`], [`rep_seed`] — the training tasks and memory seeds
//!   of the experiments (`learner/core/src/seeds.rs`).
//!
//! Arrays are `float64`, samples × DOF for signals and DOF × (K + 2) for θ.
//! Units are the skill's (arm2: rad, N·m; Affetto: % of range, kPa).

mod dmp;
mod memory;
mod plants;
mod runner;
mod skill;

use pyo3::prelude::*;

/// The memory seed of repetition `rep` under master seed `seed` (fig7's and
/// fig9's: `skillmem_core::seeds::rep_seed`).
#[pyfunction]
fn rep_seed(seed: u64, rep: usize) -> u64 {
    skillmem_core::seeds::rep_seed(seed, rep)
}

/// The first `n` training tasks of repetition `rep` of master seed `seed`
/// for the skill `skill` ("arm2" or "affetto"), in the experiments' order
/// (a session, `train --seed S`, is repetition 0).
#[pyfunction]
fn training_tasks(skill: &str, seed: u64, rep: usize, n: usize) -> PyResult<Vec<Vec<f64>>> {
    let def = skillmem_core::skills::find(skill).map_err(err::value)?;
    let mut order = skillmem_core::seeds::task_order(skillmem_core::seeds::rep_seed(seed, rep));
    Ok((0..n).map(|_| (def.sample)(&mut order).0).collect())
}

/// The fixed test set of the skill's bootstrapping figure.
#[pyfunction]
fn test_set(skill: &str) -> PyResult<Vec<Vec<f64>>> {
    let def = skillmem_core::skills::find(skill).map_err(err::value)?;
    Ok((def.test_set)().into_iter().map(|t| t.0).collect())
}

mod err {
    use pyo3::exceptions::{PyRuntimeError, PyValueError};
    use pyo3::PyErr;

    /// A `ValueError` with `e`'s message (bad input).
    pub fn value(e: impl std::fmt::Display) -> PyErr {
        PyValueError::new_err(e.to_string())
    }

    /// A `RuntimeError` with `e`'s message and causes.
    pub fn runtime(e: &(dyn std::error::Error + 'static)) -> PyErr {
        let mut msg = e.to_string();
        let mut cause = e.source();
        while let Some(c) = cause {
            msg.push_str(": ");
            msg.push_str(&c.to_string());
            cause = c.source();
        }
        PyRuntimeError::new_err(msg)
    }
}

#[pymodule]
fn skillmem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<dmp::Dmp>()?;
    m.add_class::<memory::Memory>()?;
    m.add_class::<skill::Skill>()?;
    m.add_class::<skill::Outcome>()?;
    m.add_class::<plants::Arm2>()?;
    m.add_class::<plants::Affetto>()?;
    m.add_function(wrap_pyfunction!(rep_seed, m)?)?;
    m.add_function(wrap_pyfunction!(training_tasks, m)?)?;
    m.add_function(wrap_pyfunction!(test_set, m)?)?;
    Ok(())
}
