//! The skill memory PS(τ): an extreme learning machine from task to θ (paper eq. 4).
//!
//! ```text
//! τ̂ = scale(τ) ∈ [−1, 1]ᴹ                      (the skill's declared bounds)
//! h = σ(W_inp τ̂ + b),  σ(x) = 1 / (1 + e^{−x})  (H = 50 hidden units)
//! PS(τ) = βᵀ h ∈ ℝᴺ,   N = DOF × (K + 2)        (θ, DOF-major)
//! ```
//!
//! `W_inp` (H × M) and `b` (H) are drawn uniformly from [−1, 1] by a ChaCha8
//! generator from the memory's recorded seed, so a memory is reproducible
//! from (seed, samples). β is learnt incrementally by the regularised OS-ELM
//! of [`crate::oselm`], starting from β = 0: the untrained memory predicts
//! θ = 0, a zero feed-forward signal. Each [`SkillMemory::consolidate`] adds
//! one sample (τ, θ*) and bumps the model version.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::{Theta, ThetaError};
use skillmem_shared::task::{Task, TaskError, TaskSpace};
use thiserror::Error;

use crate::oselm::{Oselm, OselmError};

/// Hyper-parameters of a skill memory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MemoryConfig {
    /// Hidden units H (paper: 50).
    pub hidden: usize,
    /// Ridge λ of the OS-ELM (1e-3 … 1e-2).
    pub ridge: f64,
    /// Forgetting factor μ ∈ (0, 1] (1: remember everything).
    pub forgetting: f64,
    /// Seed of the random input weights and biases.
    pub seed: u64,
}

impl Default for MemoryConfig {
    fn default() -> Self {
        Self {
            hidden: 50,
            ridge: 1e-3,
            forgetting: 1.0,
            seed: 0,
        }
    }
}

/// Why the skill memory refused an operation.
#[derive(Debug, Error)]
pub enum MemoryError {
    /// τ is outside the skill's task space.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// θ has the wrong shape or is not finite.
    #[error(transparent)]
    Theta(#[from] ThetaError),
    /// Bad OS-ELM parameters.
    #[error(transparent)]
    Oselm(#[from] OselmError),
}

/// PS(τ) of one skill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillMemory {
    config: MemoryConfig,
    space: TaskSpace,
    dof: usize,
    per_dof: usize,
    w_inp: Vec<f64>,
    bias: Vec<f64>,
    readout: Oselm,
    version: u64,
}

impl SkillMemory {
    /// An untrained memory for θ of `dof × per_dof` values over `space`.
    pub fn new(
        config: MemoryConfig,
        space: TaskSpace,
        dof: usize,
        per_dof: usize,
    ) -> Result<Self, MemoryError> {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let m = space.dim();
        let w_inp = (0..config.hidden * m)
            .map(|_| rng.random_range(-1.0..=1.0))
            .collect();
        let bias = (0..config.hidden)
            .map(|_| rng.random_range(-1.0..=1.0))
            .collect();
        Ok(Self {
            readout: Oselm::new(
                config.hidden,
                dof * per_dof,
                config.ridge,
                config.forgetting,
            )?,
            config,
            space,
            dof,
            per_dof,
            w_inp,
            bias,
            version: 0,
        })
    }

    /// The task space.
    #[must_use]
    pub fn space(&self) -> &TaskSpace {
        &self.space
    }

    /// Model version: the number of consolidations.
    #[must_use]
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Samples learnt.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.readout.samples()
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &MemoryConfig {
        &self.config
    }

    /// Hidden activations `h(τ)`.
    pub fn hidden(&self, task: &Task) -> Result<Vec<f64>, TaskError> {
        let x = self.space.scale(task)?;
        let m = x.len();
        Ok(self
            .bias
            .iter()
            .enumerate()
            .map(|(j, b)| {
                let a: f64 = self.w_inp[j * m..(j + 1) * m]
                    .iter()
                    .zip(&x)
                    .map(|(w, x)| w * x)
                    .sum::<f64>()
                    + b;
                1.0 / (1.0 + (-a).exp())
            })
            .collect())
    }

    /// θ = PS(τ).
    pub fn predict(&self, task: &Task) -> Result<Theta, MemoryError> {
        let h = self.hidden(task)?;
        let mut out = vec![0.0; self.dof * self.per_dof];
        self.readout.predict(&h, &mut out);
        Ok(Theta::from_values(self.dof, self.per_dof, out)?)
    }

    /// Learns one sample (τ, θ*) and bumps the version.
    pub fn consolidate(&mut self, task: &Task, theta: &Theta) -> Result<u64, MemoryError> {
        if theta.dof() != self.dof || theta.per_dof() != self.per_dof {
            return Err(ThetaError::Length {
                got: theta.values().len(),
                dof: self.dof,
                per_dof: self.per_dof,
            }
            .into());
        }
        // Re-validate finiteness through the constructor.
        Theta::from_values(self.dof, self.per_dof, theta.values().to_vec())?;
        let h = self.hidden(task)?;
        self.readout.update(&h, theta.values());
        self.version += 1;
        Ok(self.version)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::task::TaskAxis;

    fn memory(seed: u64) -> SkillMemory {
        let space = TaskSpace::new(vec![
            TaskAxis {
                name: "shape".into(),
                low: 0.0,
                high: 1.0,
            },
            TaskAxis {
                name: "load_kg".into(),
                low: 0.0,
                high: 2.0,
            },
        ])
        .expect("valid");
        SkillMemory::new(
            MemoryConfig {
                seed,
                ..MemoryConfig::default()
            },
            space,
            2,
            22,
        )
        .expect("valid")
    }

    #[test]
    fn untrained_memory_predicts_zero_feed_forward() {
        let m = memory(1);
        assert!(m
            .predict(&Task(vec![0.3, 1.2]))
            .expect("in space")
            .is_zero());
    }

    #[test]
    fn learns_a_smooth_map_and_interpolates() {
        let mut m = memory(7);
        let target = |s: f64, l: f64| -> Theta {
            let v = (0..44)
                .map(|i| (i as f64 * 0.1 + s).sin() * (1.0 + l))
                .collect();
            Theta::from_values(2, 22, v).expect("finite")
        };
        for i in 0..6 {
            for k in 0..5 {
                let (s, l) = (i as f64 / 5.0, k as f64 / 2.0);
                m.consolidate(&Task(vec![s, l]), &target(s, l))
                    .expect("valid");
            }
        }
        assert_eq!(m.version(), 30);
        let (s, l) = (0.55, 1.3);
        let p = m.predict(&Task(vec![s, l])).expect("in space");
        let t = target(s, l);
        let err = p
            .values()
            .iter()
            .zip(t.values())
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm = t.values().iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!(
            err < 0.1 * norm,
            "relative interpolation error {}",
            err / norm
        );
    }

    #[test]
    fn same_seed_same_weights_and_rejects_bad_input() {
        assert_eq!(memory(3), memory(3));
        assert_ne!(memory(3), memory(4));
        let mut m = memory(3);
        assert!(m.predict(&Task(vec![1.5, 0.0])).is_err());
        assert!(m
            .consolidate(&Task(vec![0.5, 0.0]), &Theta::zeros(1, 22))
            .is_err());
        let nan = Theta::from_values(2, 22, vec![0.0; 44]).expect("finite");
        assert!(m.consolidate(&Task(vec![0.5, f64::NAN]), &nan).is_err());
        assert_eq!(m.version(), 0);
    }
}
