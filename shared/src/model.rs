//! The skill memory's model as edges use it: PS(τ) = βᵀ σ(W_inp τ̂ + b) (paper eq. 4).
//!
//! ```text
//! τ̂ = scale(τ) ∈ [−1, 1]ᴹ                      (the skill's declared bounds and scales)
//! h = σ(W_inp τ̂ + b),  σ(x) = 1 / (1 + e^{−x})  (H hidden units, paper: 50)
//! PS(τ) = βᵀ h ∈ ℝᴺ,   N = DOF × (K + 2)        (θ, DOF-major)
//! ```
//!
//! With factor axes ([`crate::task::AxisScale::Factor`], positions
//! `ℓ₁ … ℓ_F ∈ [0, 1]`) τ̂ holds the other axes only and the features are
//! `[h, ℓ₁ h, …, ℓ_F h]`, (1 + F)·H of them, so that PS is affine in each
//! factor; without factors (the paper's) they are h.
//!
//! [`ElmInput`] is the fixed random part (`W_inp`, `b` uniform in [−1, 1] from a
//! ChaCha8 generator seeded with the recorded seed); [`ElmModel`] adds the
//! readout β and a version. The learner trains β (OS-ELM) and publishes an
//! `ElmModel` after every consolidation, so that an edge can compute PS(τ)
//! for itself while the learner is away. β is stored column-major: output n
//! is `beta[n·R .. (n+1)·R]`, R = [`ElmInput::features`] (H without factors).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::dmp::{DmpConfig, Lead, Theta, ThetaError};
use crate::task::{Task, TaskError, TaskSpace};

/// The random input layer of an ELM.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ElmInput {
    space: TaskSpace,
    hidden: usize,
    seed: u64,
    w_inp: Vec<f64>,
    bias: Vec<f64>,
}

impl ElmInput {
    /// `hidden` units over `space`, weights and biases drawn from `seed`.
    #[must_use]
    pub fn new(space: TaskSpace, hidden: usize, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = space.hidden_dim();
        let w_inp = (0..hidden * m)
            .map(|_| rng.random_range(-1.0..=1.0))
            .collect();
        let bias = (0..hidden).map(|_| rng.random_range(-1.0..=1.0)).collect();
        Self {
            space,
            hidden,
            seed,
            w_inp,
            bias,
        }
    }

    /// The task space.
    #[must_use]
    pub fn space(&self) -> &TaskSpace {
        &self.space
    }

    /// Hidden units H.
    #[must_use]
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// The seed of the weights.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The number of features [`ElmInput::activations`] gives, the rows of
    /// β: H, or (1 + F)·H with F factor axes.
    #[must_use]
    pub fn features(&self) -> usize {
        self.hidden * (1 + self.space.factor_count())
    }

    /// The features of τ (module doc): the hidden activations `h(τ)`, then
    /// `ℓ·h(τ)` for each factor axis (length [`ElmInput::features`]).
    pub fn activations(&self, task: &Task) -> Result<Vec<f64>, TaskError> {
        let (x, factors) = self.space.split(task)?;
        let m = x.len();
        let h: Vec<f64> = self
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
            .collect();
        if factors.is_empty() {
            return Ok(h);
        }
        let mut out = Vec::with_capacity(self.features());
        out.extend_from_slice(&h);
        for l in factors {
            out.extend(h.iter().map(|v| l * v));
        }
        Ok(out)
    }
}

/// Why a prediction failed.
#[derive(Debug, Error, PartialEq)]
pub enum ModelError {
    /// τ outside the task space.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The readout does not fit (a corrupt model).
    #[error(transparent)]
    Theta(#[from] ThetaError),
}

/// A published version of a skill memory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ElmModel {
    /// Skill name.
    pub skill: String,
    /// Version: the number of consolidations (0 = untrained).
    pub version: u64,
    /// Samples learnt.
    pub samples: u64,
    /// DOF of θ.
    pub dof: usize,
    /// Parameters per DOF (K + 2).
    pub per_dof: usize,
    /// The DMP that decodes the predicted θ.
    pub dmp: DmpConfig,
    /// The memory's lead: its readout is θ in the reference's time, played
    /// advanced by it ([`crate::dmp::Lead`]); none: θ as played (the paper's).
    pub lead: Option<Lead>,
    /// Input layer.
    pub input: ElmInput,
    /// Readout β, column-major (N columns of [`ElmInput::features`] rows).
    pub beta: Vec<f64>,
    /// The learner that published it ("" before publication).
    pub learner: String,
    /// That learner's session: a random number drawn at its start, so that
    /// a restarted learner's versions are told from the old ones (0 before
    /// publication).
    pub session: u64,
}

/// The readout `βᵀ h`: one output per column of β (column-major, H rows).
#[must_use]
pub fn readout(beta: &[f64], h: &[f64]) -> Vec<f64> {
    beta.chunks_exact(h.len().max(1))
        .map(|col| col.iter().zip(h).map(|(b, x)| b * x).sum())
        .collect()
}

/// θ = PS(τ) as played: the readout of `beta` on the activations `h` of
/// `task`, advanced by `lead` if the memory has one. The one place where the
/// skill memory's output is computed, for the learner's memory and an
/// edge's copy alike.
pub fn played(
    beta: &[f64],
    h: &[f64],
    (dof, per_dof): (usize, usize),
    dmp: &DmpConfig,
    lead: Option<&Lead>,
    task: &Task,
) -> Result<Theta, ThetaError> {
    let theta = Theta::from_values(dof, per_dof, readout(beta, h))?;
    Ok(match lead {
        Some(lead) => lead.to_played(dmp, task, &theta),
        None => theta,
    })
}

impl ElmModel {
    /// θ = PS(τ), as played ([`played`]).
    pub fn predict(&self, task: &Task) -> Result<Theta, ModelError> {
        let h = self.input.activations(task)?;
        Ok(played(
            &self.beta,
            &h,
            (self.dof, self.per_dof),
            &self.dmp,
            self.lead.as_ref(),
            task,
        )?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::AxisScale;
    use proptest::prelude::*;

    fn arm2_space() -> TaskSpace {
        TaskSpace::from_bounds(&[("shape", 0.0, 1.0), ("load_kg", 0.0, 2.0)]).expect("valid")
    }

    #[test]
    fn without_factors_the_features_are_the_hidden_units() {
        let input = ElmInput::new(arm2_space(), 7, 3);
        let h = input.activations(&Task(vec![0.3, 1.2])).expect("in bounds");
        assert_eq!((h.len(), input.features()), (7, 7));
        assert!(h.iter().all(|v| *v > 0.0 && *v < 1.0));
    }

    #[test]
    fn a_factor_multiplies_a_copy_of_the_other_axes_units() {
        let space = arm2_space()
            .with_scale("load_kg", AxisScale::Factor)
            .expect("valid");
        let input = ElmInput::new(space, 5, 9);
        // The same draws as a memory of the shape alone.
        let shape = ElmInput::new(
            TaskSpace::from_bounds(&[("shape", 0.0, 1.0)]).expect("valid"),
            5,
            9,
        );
        let f = input.activations(&Task(vec![0.4, 1.5])).expect("in bounds");
        let h = shape.activations(&Task(vec![0.4])).expect("in bounds");
        assert_eq!((f.len(), input.features()), (10, 10));
        for (j, v) in h.iter().enumerate() {
            assert!((f[j] - v).abs() < 1e-15 && (f[5 + j] - 0.75 * v).abs() < 1e-15);
        }
    }

    proptest! {
        /// PS is affine in a factor: halfway along the load, halfway between
        /// the predictions at its bounds.
        #[test]
        fn the_prediction_is_affine_in_a_factor(
            s in 0.0f64..=1.0,
            l in 0.0f64..=1.0,
            seed in 0u64..1000,
            beta in prop::collection::vec(-5.0f64..5.0, 2 * 6 * 3),
        ) {
            let space = arm2_space().with_scale("load_kg", AxisScale::Factor).expect("valid");
            let input = ElmInput::new(space, 6, seed);
            let at = |m: f64| readout(&beta, &input.activations(&Task(vec![s, m])).expect("in"));
            let (lo, hi, mid) = (at(0.0), at(2.0), at(2.0 * l));
            for k in 0..3 {
                let want = lo[k] + l * (hi[k] - lo[k]);
                prop_assert!((mid[k] - want).abs() < 1e-9 * (1.0 + want.abs()));
            }
        }
    }
}
