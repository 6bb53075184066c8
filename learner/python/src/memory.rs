//! `skillmem.Memory`: the OS-ELM skill memory PS(τ), in the learner's
//! `--memory DIR` format.
//!
//! `Memory.open(DIR)` recovers the directory as the learner does (the newest
//! snapshot, then the journal; `skillmem_core::store`), `predict(task)` is
//! PS(τ), `consolidate(task, theta)` one OS-ELM update (a journal entry),
//! and `save(DIR)` writes a new directory holding every entry, which the
//! learner (`--memory DIR`) and `Memory.open` read back bit for bit.

use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use skillmem_core::delay::{DelayEstimate, DelaySource};
use skillmem_core::store::export::{self, Export};
use skillmem_core::store::{self, Entry, Meta, Sample, State};
use skillmem_shared::task::Task;

use crate::err;
use crate::runner::{array_to_theta, theta_to_array};

/// A skill memory: `Memory.open(DIR)`, or a skill's (`Skill.memory`).
#[pyclass(module = "skillmem", unsendable)]
pub struct Memory {
    meta: Meta,
    state: State,
    entries: Vec<Entry>,
}

impl Memory {
    /// The memory `meta` describes after `entries`, replayed.
    pub fn replay(meta: Meta, entries: Vec<Entry>) -> PyResult<Self> {
        let mut state = store::fresh_state(&meta).map_err(|e| err::runtime(&e))?;
        for (i, e) in entries.iter().enumerate() {
            store::apply(&mut state, e)
                .map_err(|e| err::value(format!("entry {i} does not replay: {e}")))?;
        }
        Ok(Self {
            meta,
            state,
            entries,
        })
    }

    /// Writes a new memory directory `dir` of `meta` and `entries`.
    pub fn write(meta: &Meta, entries: &[Entry], dir: &str) -> PyResult<u64> {
        let file = Export {
            format: export::FORMAT.into(),
            version: export::VERSION,
            meta: meta.clone(),
            entries: entries.to_vec(),
        };
        export::import(&file, std::path::Path::new(dir)).map_err(|e| err::runtime(&e))
    }
}

#[pymethods]
impl Memory {
    /// Reads the memory directory `dir` (a learner's `--memory DIR`, or
    /// one `save` wrote) without changing it.
    #[staticmethod]
    fn open(dir: &str) -> PyResult<Self> {
        let (inspection, state, entries) =
            store::inspect(std::path::Path::new(dir), store::fresh_state)
                .map_err(|e| err::runtime(&e))?;
        Ok(Self {
            meta: inspection.meta,
            state,
            entries,
        })
    }

    /// θ = PS(τ), DOF × (K + 2).
    fn predict<'py>(&self, py: Python<'py>, task: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let theta = self.state.memory.predict(&Task(task)).map_err(err::value)?;
        Ok(theta_to_array(py, &theta))
    }

    /// Learns (τ, θ): one OS-ELM update; returns the new version. `best_mse`
    /// is what θ reached on τ (the stop rule's floor of later neighbours);
    /// the delay recorded is the memory's prior (0 s when it has none).
    #[pyo3(signature = (task, theta, best_mse = 0.0))]
    fn consolidate(
        &mut self,
        task: Vec<f64>,
        theta: PyReadonlyArray2<'_, f64>,
        best_mse: f64,
    ) -> PyResult<u64> {
        let theta = array_to_theta(&theta)?;
        let delay = self.state.delays.prior().unwrap_or(DelayEstimate {
            steps: 0,
            seconds: 0.0,
            source: DelaySource::Configured,
        });
        let entry = Entry::Sample(Sample {
            version: self.state.memory.version() + 1,
            task: Task(task),
            theta,
            delay,
            rollouts: 0,
            first_mse: best_mse,
            best_mse,
            stop: "Python".into(),
            session: None,
        });
        store::apply(&mut self.state, &entry).map_err(err::value)?;
        self.entries.push(entry);
        Ok(self.state.memory.version())
    }

    /// Writes the memory as a new memory directory `dir` (absent or empty),
    /// every entry in it: a learner started with `--memory DIR` goes on from it.
    fn save(&self, dir: &str) -> PyResult<u64> {
        Self::write(&self.meta, &self.entries, dir)
    }

    /// The skill it is of.
    #[getter]
    fn skill(&self) -> String {
        self.meta.skill.clone()
    }

    /// Its version (consolidations).
    #[getter]
    fn version(&self) -> u64 {
        self.state.memory.version()
    }

    /// Samples learnt.
    #[getter]
    fn samples(&self) -> u64 {
        self.state.memory.samples()
    }

    /// The readout β, R × N (R the features: H, or 2H with a factor axis;
    /// N = DOF × (K + 2)), for comparisons.
    #[getter]
    fn beta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let m = self.state.memory.snapshot();
        let h = m.input.features();
        let n = m.beta.len() / h.max(1);
        numpy::ndarray::Array2::from_shape_fn((h, n), |(i, k)| m.beta[k * h + i]).into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Memory(skill={:?}, version={}, samples={})",
            self.meta.skill,
            self.version(),
            self.samples()
        )
    }
}
