//! Regularised online-sequential ELM readout with forgetting (paper eq. 4, refs. \[36\]–\[38\]).
//!
//! The readout β (H × N) of an extreme learning machine is learnt by
//! recursive least squares on the hidden activations h (H) and targets t (N):
//!
//! ```text
//! P₀ = I / λ,  β₀ = 0
//! k = P h / (μ + hᵀ P h)
//! β ← β + k (tᵀ − hᵀ β)
//! P ← (P − k hᵀ P) / μ
//! ```
//!
//! With forgetting μ = 1 this is exactly ridge regression on every sample seen,
//! `β = (HᵀH + λI)⁻¹ HᵀT` (tested to 1e-9 against the batch solution); with
//! μ < 1, sample i of n has weight μ^{n−i} and the ridge fades as μⁿ λ.
//! Storage: P row-major (symmetric), β column-major (one contiguous column of
//! H values per output), and scratch vectors, so an update allocates nothing.
//! Cost per update: ~2H² + 2HN multiply–adds (H = 50, N = 132: ~18k).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why an OS-ELM could not be built.
#[derive(Debug, Error, PartialEq)]
pub enum OselmError {
    /// λ must be finite and > 0.
    #[error("ridge λ = {0} must be finite and > 0")]
    Ridge(f64),
    /// μ must lie in (0, 1].
    #[error("forgetting μ = {0} must lie in (0, 1]")]
    Forgetting(f64),
}

/// The recursive least-squares readout of an ELM. Equality is of the state
/// (P, β, counts), not of the scratch buffer.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Oselm {
    hidden: usize,
    outputs: usize,
    forgetting: f64,
    p: Vec<f64>,
    beta: Vec<f64>,
    samples: u64,
    /// Scratch for P h (not state: not saved, not compared).
    #[serde(skip)]
    ph: Vec<f64>,
}

impl PartialEq for Oselm {
    fn eq(&self, o: &Self) -> bool {
        (self.hidden, self.outputs, self.samples) == (o.hidden, o.outputs, o.samples)
            && self.forgetting.to_bits() == o.forgetting.to_bits()
            && bits(&self.p).eq(bits(&o.p))
            && bits(&self.beta).eq(bits(&o.beta))
    }
}

fn bits(v: &[f64]) -> impl Iterator<Item = u64> + '_ {
    v.iter().map(|x| x.to_bits())
}

impl Oselm {
    /// An untrained readout (β = 0) with ridge λ and forgetting μ.
    pub fn new(
        hidden: usize,
        outputs: usize,
        ridge: f64,
        forgetting: f64,
    ) -> Result<Self, OselmError> {
        if !(ridge.is_finite() && ridge > 0.0) {
            return Err(OselmError::Ridge(ridge));
        }
        if !(forgetting > 0.0 && forgetting <= 1.0) {
            return Err(OselmError::Forgetting(forgetting));
        }
        let mut p = vec![0.0; hidden * hidden];
        for i in 0..hidden {
            p[i * hidden + i] = 1.0 / ridge;
        }
        Ok(Self {
            hidden,
            outputs,
            forgetting,
            p,
            beta: vec![0.0; hidden * outputs],
            samples: 0,
            ph: vec![0.0; hidden],
        })
    }

    /// Hidden size H.
    #[must_use]
    pub fn hidden(&self) -> usize {
        self.hidden
    }

    /// Output size N.
    #[must_use]
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// Samples learnt.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// β, column-major: `beta()[n·H + i]` = β_{i,n}.
    #[must_use]
    pub fn beta(&self) -> &[f64] {
        &self.beta
    }

    /// Learns one sample: hidden activations `h` (H) and target `t` (N).
    pub fn update(&mut self, h: &[f64], t: &[f64]) {
        let hn = self.hidden;
        if self.ph.len() != hn {
            self.ph = vec![0.0; hn];
        }
        // ph = P h = Σ_j P[:, j] h_j (P symmetric: rows are columns), as
        // contiguous axpys; hᵀP = phᵀ.
        self.ph.fill(0.0);
        for (row, &hj) in self.p.chunks_exact(hn).zip(h) {
            for (o, pij) in self.ph.iter_mut().zip(row) {
                *o += pij * hj;
            }
        }
        let denom = self.forgetting + dot(h, &self.ph);
        // β ← β + k (t − βᵀh)ᵀ with k = ph / denom, one output column at a time.
        for (n, &target) in t.iter().enumerate().take(self.outputs) {
            let col = &mut self.beta[n * hn..(n + 1) * hn];
            let residual = (target - dot(col, h)) / denom;
            for (b, &k) in col.iter_mut().zip(&self.ph) {
                *b += k * residual;
            }
        }
        // P ← (P − ph phᵀ / denom) / μ.
        let inv_mu = 1.0 / self.forgetting;
        for i in 0..hn {
            let ki = self.ph[i] / denom;
            let row = &mut self.p[i * hn..(i + 1) * hn];
            for (pij, &phj) in row.iter_mut().zip(&self.ph) {
                *pij = (*pij - ki * phj) * inv_mu;
            }
        }
        self.samples += 1;
    }

    /// Writes the prediction `βᵀ h` (N) into `out` (the shared readout of
    /// [`skillmem_shared::model::readout`]).
    pub fn predict(&self, h: &[f64], out: &mut [f64]) {
        for (o, v) in out
            .iter_mut()
            .zip(skillmem_shared::model::readout(&self.beta, h))
        {
            *o = v;
        }
    }
}

/// Dot product with four independent accumulators, so that it vectorises.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Weighted batch ridge: β = (Σ wᵢ hᵢhᵢᵀ + w₀ λ I)⁻¹ Σ wᵢ hᵢ tᵢᵀ, by Cholesky.
    fn batch_ridge(h: &[Vec<f64>], t: &[Vec<f64>], ridge: f64, mu: f64) -> DMatrix<f64> {
        let (hn, nn, n) = (h[0].len(), t[0].len(), h.len());
        let mut a = DMatrix::<f64>::identity(hn, hn) * (ridge * mu.powi(n as i32));
        let mut b = DMatrix::<f64>::zeros(hn, nn);
        for (i, (hi, ti)) in h.iter().zip(t).enumerate() {
            let w = mu.powi((n - 1 - i) as i32);
            let hv = DMatrix::from_column_slice(hn, 1, hi);
            let tv = DMatrix::from_row_slice(1, nn, ti);
            a += &hv * hv.transpose() * w;
            b += &hv * tv * w;
        }
        a.cholesky().expect("positive definite").solve(&b)
    }

    fn samples(n: usize, hn: usize, nn: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let h = (0..n)
            .map(|_| (0..hn).map(|_| rng.random_range(0.0..1.0)).collect())
            .collect();
        let t = (0..n)
            .map(|_| (0..nn).map(|_| rng.random_range(-100.0..100.0)).collect())
            .collect();
        (h, t)
    }

    fn max_relative_error(model: &Oselm, reference: &DMatrix<f64>) -> f64 {
        let hn = model.hidden();
        let scale = reference.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        (0..model.outputs())
            .flat_map(|n| (0..hn).map(move |i| (i, n)))
            .map(|(i, n)| (model.beta()[n * hn + i] - reference[(i, n)]).abs() / scale)
            .fold(0.0, f64::max)
    }

    #[test]
    fn equals_batch_ridge_regression_with_mu_one() {
        for (n, ridge, seed) in [(10, 1e-3, 1), (30, 1e-2, 2), (80, 1e-3, 3)] {
            let (h, t) = samples(n, 50, 44, seed);
            let mut model = Oselm::new(50, 44, ridge, 1.0).expect("valid");
            for (hi, ti) in h.iter().zip(&t) {
                model.update(hi, ti);
            }
            let err = max_relative_error(&model, &batch_ridge(&h, &t, ridge, 1.0));
            assert!(err < 1e-9, "n = {n}: relative error {err:e}");
        }
    }

    #[test]
    fn forgetting_equals_exponentially_weighted_ridge() {
        let (h, t) = samples(25, 20, 6, 9);
        let mut model = Oselm::new(20, 6, 1e-2, 0.9).expect("valid");
        for (hi, ti) in h.iter().zip(&t) {
            model.update(hi, ti);
        }
        let err = max_relative_error(&model, &batch_ridge(&h, &t, 1e-2, 0.9));
        assert!(err < 1e-9, "relative error {err:e}");
    }

    #[test]
    fn untrained_predicts_zero_and_rejects_bad_parameters() {
        let model = Oselm::new(5, 3, 1e-3, 1.0).expect("valid");
        let mut out = [1.0; 3];
        model.predict(&[0.3; 5], &mut out);
        assert_eq!(out, [0.0; 3]);
        assert!(Oselm::new(5, 3, 0.0, 1.0).is_err());
        assert!(Oselm::new(5, 3, 1e-3, 1.5).is_err());
        assert!(Oselm::new(5, 3, f64::NAN, 1.0).is_err());
    }
}
