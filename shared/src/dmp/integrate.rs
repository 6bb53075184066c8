//! Reference decode: integrate one DOF of the DMP step by step.
//!
//! Semi-implicit Euler at the control period `Δ`, with `xₙ = 1 − n / (len − 1)`:
//!
//! ```text
//! aₙ   = k_s (g − uₙ) − k_d vₙ + f(xₙ, w)
//! vₙ₊₁ = vₙ + Δ aₙ
//! uₙ₊₁ = uₙ + Δ vₙ₊₁,          u₀ = θ's u₀,  v₀ = 0
//! ```
//!
//! [`super::DmpMap`] computes the same numbers as a matrix product; this
//! function is the definition it is tested against.

use super::{Basis, DmpConfig};

/// Decodes one DOF's parameters `[w…, u₀, g]` into `len` samples at `period_s`.
#[must_use]
pub fn integrate(config: &DmpConfig, params: &[f64], len: usize, period_s: f64) -> Vec<f64> {
    let basis = Basis::new(config);
    let k = basis.len();
    let (weights, u0, goal) = (&params[..k], params[k], params[k + 1]);
    let k_d = config.k_d();
    let mut out = Vec::with_capacity(len);
    let (mut u, mut v) = (u0, 0.0);
    let last = len.saturating_sub(1).max(1) as f64;
    for n in 0..len {
        out.push(u);
        let x = 1.0 - n as f64 / last;
        let a = config.k_s * (goal - u) - k_d * v + basis.forcing(x, weights);
        v += period_s * a;
        u += period_s * v;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_forcing_converges_to_the_goal_from_the_start() {
        let c = DmpConfig::default();
        let mut p = vec![0.0; 22];
        p[20] = -1.5; // u0
        p[21] = 2.0; // g
        let u = integrate(&c, &p, 400, 0.02);
        assert_eq!(u[0], -1.5);
        assert!((u[399] - 2.0).abs() < 1e-6, "end {}", u[399]);
        // Critically damped: no overshoot.
        assert!(u.iter().all(|&x| x <= 2.0 + 1e-9));
    }
}
