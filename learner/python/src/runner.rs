//! Arrays in and out, and the rollout runner of a Python callable.
//!
//! A signal is `samples × DOF` in numpy and DOF channels of samples in
//! skillmem ([`Signal`]); θ is `DOF × (K + 2)` in numpy ([`Theta`]). The
//! runner [`PyRunner`] is what the ILC calls for a rollout: it decodes θ
//! into u_ffwd at the rollout's length and period (the task's reference),
//! hands it to the Python callable, and builds the record from the q it
//! returns.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use skillmem_core::runner::{RolloutRunner, RunnerError};
use skillmem_shared::dmp::{MapCache, Theta};
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

use crate::err;

/// `s` as a `samples × channels` array.
pub fn signal_to_array<'py>(py: Python<'py>, s: &Signal) -> Bound<'py, PyArray2<f64>> {
    let (n, c) = (s.len(), s.channels());
    Array2::from_shape_fn((n, c), |(i, j)| s.channel(j)[i]).into_pyarray(py)
}

/// A `samples × channels` array as a signal of period `period_s`.
pub fn array_to_signal(
    a: &PyReadonlyArray2<'_, f64>,
    period_s: f64,
    what: &str,
) -> PyResult<Signal> {
    let v = a.as_array();
    let (n, c) = v.dim();
    let channels: Vec<Vec<f64>> = (0..c)
        .map(|j| (0..n).map(|i| v[(i, j)]).collect())
        .collect();
    Signal::from_channels(&channels, period_s).ok_or_else(|| {
        err::value(format!(
            "{what}: {n} × {c} is no signal (empty, or a bad period)"
        ))
    })
}

/// θ as a `DOF × (K + 2)` array.
pub fn theta_to_array<'py>(py: Python<'py>, t: &Theta) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((t.dof(), t.per_dof()), |(j, k)| t.of_dof(j)[k]).into_pyarray(py)
}

/// A `DOF × (K + 2)` array as θ.
pub fn array_to_theta(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Theta> {
    let v = a.as_array();
    let (dof, per_dof) = v.dim();
    let values: Vec<f64> = v.iter().copied().collect();
    Theta::from_values(dof, per_dof, values).map_err(err::value)
}

/// The reference of a task at the control rate: `q̃` as a signal.
pub type Reference<'a> = dyn FnMut(&Task) -> PyResult<Signal> + 'a;

/// Rollouts through a Python callable `u_ffwd → q`.
pub struct PyRunner<'a, 'py> {
    pub py: Python<'py>,
    pub rollout: &'a Bound<'py, PyAny>,
    pub reference: &'a mut Reference<'a>,
    pub maps: MapCache,
    /// The first Python error, raised again after the ILC returns.
    pub error: Option<PyErr>,
}

impl PyRunner<'_, '_> {
    fn run(&mut self, task: &Task, theta: &Theta) -> PyResult<RolloutRecord> {
        let q_ref = (self.reference)(task)?;
        let (n, period) = (q_ref.len(), q_ref.period_s());
        let map = self.maps.get(n, period).map_err(err::value)?;
        let u = map.decode(theta);
        let q = self.rollout.call1((signal_to_array(self.py, &u),))?;
        let q: PyReadonlyArray2<'_, f64> = q.extract().map_err(|_| {
            err::value("the rollout must return q as a float64 array of samples × DOF")
        })?;
        let shape = (q.shape()[0], q.shape()[1]);
        if shape != (n, q_ref.channels()) {
            return Err(err::value(format!(
                "the rollout returned q of {} × {}, the task's reference is {n} × {}",
                shape.0,
                shape.1,
                q_ref.channels()
            )));
        }
        let q = array_to_signal(&q, period, "q")?;
        Ok(RolloutRecord {
            u_fb: Signal::zeros(q_ref.channels(), n, period),
            q_ref,
            q,
            u_ffwd: u,
            pressure: None,
            stats: Default::default(),
        })
    }
}

impl RolloutRunner for PyRunner<'_, '_> {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        self.run(task, theta).map_err(|e| {
            let msg = e.to_string();
            self.error.get_or_insert(e);
            RunnerError(msg.into())
        })
    }
}
