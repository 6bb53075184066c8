//! `skillmem.Dmp`: a feed-forward signal as DMP parameters θ and back.
//!
//! θ has K + 2 values per DOF (the K basis weights, start and goal;
//! `skillmem_shared::dmp`); fitting is the ridge fit of skillmem's DMP map
//! at the signal's length and period, decoding integrates the DMP at the
//! control rate. The map of each (length, period) is built once.

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use skillmem_shared::dmp::{DmpConfig, MapCache};

use crate::err;
use crate::runner::{array_to_signal, array_to_theta, signal_to_array, theta_to_array};

/// A DMP: `Dmp(basis=20, k_s=100.0)` (the paper's K = 20; arm2's skill uses
/// k_s = 400), or `Dmp.of_skill("arm2")`.
#[pyclass(module = "skillmem", unsendable)]
pub struct Dmp {
    maps: MapCache,
}

#[pymethods]
impl Dmp {
    #[new]
    #[pyo3(signature = (basis = None, k_s = None))]
    fn new(basis: Option<usize>, k_s: Option<f64>) -> Self {
        let d = DmpConfig::default();
        let config = DmpConfig {
            basis: basis.unwrap_or(d.basis),
            k_s: k_s.unwrap_or(d.k_s),
            ..d
        };
        Self {
            maps: MapCache::new(config),
        }
    }

    /// The DMP a skill ("arm2", "affetto") encodes its feed-forward with.
    #[staticmethod]
    fn of_skill(skill: &str) -> PyResult<Self> {
        let def = skillmem_core::skills::find(skill).map_err(err::value)?;
        Ok(Self {
            maps: MapCache::new((def.spec)(0).dmp),
        })
    }

    /// Basis functions K.
    #[getter]
    fn basis(&self) -> usize {
        self.maps.config().basis
    }

    /// Values of θ per DOF, K + 2.
    #[getter]
    fn per_dof(&self) -> usize {
        self.maps.config().params_per_dof()
    }

    /// θ (DOF × (K + 2)) of the signal `u` (samples × DOF) sampled every
    /// `period_s` seconds.
    fn fit<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray2<'py, f64>,
        period_s: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = array_to_signal(&u, period_s, "u")?;
        let map = self.maps.get(s.len(), period_s).map_err(err::value)?;
        Ok(theta_to_array(py, &map.encode(&s)))
    }

    /// The signal (samples × DOF) θ decodes to over `samples` control
    /// periods of `period_s`.
    fn decode<'py>(
        &mut self,
        py: Python<'py>,
        theta: PyReadonlyArray2<'py, f64>,
        samples: usize,
        period_s: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let theta = array_to_theta(&theta)?;
        if theta.per_dof() != self.per_dof() {
            return Err(err::value(format!(
                "θ has {} values per DOF, this DMP {}",
                theta.per_dof(),
                self.per_dof()
            )));
        }
        let map = self.maps.get(samples, period_s).map_err(err::value)?;
        Ok(signal_to_array(py, &map.decode(&theta)))
    }
}
