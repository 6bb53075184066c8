//! Normalised Gaussian basis of the DMP forcing term (paper eq. 2).
//!
//! `ψₖ(x) = exp(−V (x − Cₖ)²)`, `Cₖ = k / (K − 1)`, `V = 1 / (2 (σ_rel h)²)`,
//! `h = 1 / (K − 1)`; the forcing term is `f(x) = Σₖ φₖ(x) wₖ` with the
//! normalised activations `φₖ = ψₖ / Σᵢ ψᵢ` (which sum to one).

use super::DmpConfig;

/// Centres and width of the K basis functions.
#[derive(Clone, Debug)]
pub struct Basis {
    centres: Vec<f64>,
    width: f64,
}

impl Basis {
    /// The basis for `config` (assumed validated).
    #[must_use]
    pub fn new(config: &DmpConfig) -> Self {
        let k = config.basis.max(2);
        let spacing = 1.0 / (k - 1) as f64;
        let sigma = config.width_per_spacing * spacing;
        Self {
            centres: (0..k).map(|i| i as f64 * spacing).collect(),
            width: 1.0 / (2.0 * sigma * sigma),
        }
    }

    /// Number of basis functions K.
    #[must_use]
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a basis has at least two functions.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The width V.
    #[must_use]
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Writes the normalised activations `φₖ(x)` into `out` (length K).
    pub fn activations(&self, x: f64, out: &mut [f64]) {
        let mut sum = 0.0;
        for (o, c) in out.iter_mut().zip(&self.centres) {
            let d = x - c;
            *o = (-self.width * d * d).exp();
            sum += *o;
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }

    /// `f(x, w) = Σₖ φₖ(x) wₖ`.
    #[must_use]
    pub fn forcing(&self, x: f64, weights: &[f64]) -> f64 {
        let mut num = 0.0;
        let mut den = 0.0;
        for (c, w) in self.centres.iter().zip(weights) {
            let d = x - c;
            let psi = (-self.width * d * d).exp();
            num += psi * w;
            den += psi;
        }
        num / den
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activations_are_a_partition_of_unity_peaking_at_the_centres() {
        let b = Basis::new(&DmpConfig::default());
        let mut phi = vec![0.0; b.len()];
        for i in 0..=100 {
            b.activations(i as f64 / 100.0, &mut phi);
            assert!((phi.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        b.activations(0.5 + 0.5 / 19.0, &mut phi);
        let argmax = phi
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i);
        assert_eq!(argmax, Some(10));
        // Constant weights give a constant forcing term.
        assert!((b.forcing(0.3, &[2.5; 20]) - 2.5).abs() < 1e-12);
    }
}
