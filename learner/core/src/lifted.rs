//! A model-based ILC update in θ-space: the plant's response identified
//! from the task's own rollouts, the step that minimizes the tracking error
//! through it (the `lifted` ILC law; the paper's PD law is [`crate::ilc`]).
//!
//! # Model
//!
//! Per DOF `j`, the change of the measured joint position between two
//! rollouts is taken as a causal convolution of the change of the played
//! feed-forward: `Δq_j(t) = Σ_{k=0}^{L−1} h_j(k) Δu_j(t − k)`, `L = 2 d_max + 1`
//! taps (Affetto: 31, 1 s; chosen on shapes #25 and #75 at T = 1.6 and 5 s
//! among 16, 31 and 46: 46 taps overfit the 78 samples of a 1.6 s rollout).
//! The taps are fitted by ridge least squares over every pair of
//! consecutive rollouts of the task so far ([`ImpulseFit`]):
//!
//! ```text
//! ĥ_j = argmin_h Σ_pairs Σ_t (Δq_j(t) − Σ_k h_k Δu_j(t − k))² + λ_h ‖h‖²,   λ_h = 10⁻³ · tr(XᵀX) / L
//! ```
//!
//! Each joint is modelled on its own (the coupling through the arm lands in
//! the residual), and the model is only a local, linear one: the update
//! below takes a fraction γ of its step.
//!
//! # Update (norm-optimal ILC on the DMP's parameters)
//!
//! The feed-forward is `u_j = D θ_j` ([`DmpMap`], `D` of `len × (K+2)`), so
//! through the model a change `Δθ_j` moves q by `B_j Δθ_j`, `B_j = G_j D`
//! (`G_j` the lower-triangular Toeplitz matrix of `ĥ_j`). With the error
//! `e_j = q̃_j − q_j` of the rollout updated from:
//!
//! ```text
//! Δθ_j = γ (B_jᵀ B_j + ρ · diag(B_jᵀ B_j))⁻¹ B_jᵀ e_j
//! u_{j+1} = u_j + D Δθ_j,   θ_{j+1} = encode(u_{j+1})
//! ```
//!
//! a (K+2) × (K+2) = 22 × 22 solve per joint: the lifted system's size is
//! the DMP's, not the rollout's (830 samples at T = 26.6 s), so no large
//! dense solve is needed. With a perfect model and γ = 1 one step reaches
//! the least-squares optimum of the DMP family; γ < 1 and ρ keep it safe
//! where rollouts do not repeat exactly.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::DmpMap;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::signal::Signal;

/// The lifted law's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiftedGains {
    /// Fraction γ of the model's step taken (0, 1].
    pub gain: f64,
    /// Relative ridge ρ of the θ-step.
    pub ridge: f64,
}

impl Default for LiftedGains {
    fn default() -> Self {
        Self {
            gain: 0.5,
            ridge: 1e-3,
        }
    }
}

/// Accumulated normal equations of the impulse-response fit, per DOF.
#[derive(Clone, Debug)]
pub struct ImpulseFit {
    taps: usize,
    xtx: Vec<DMatrix<f64>>,
    xty: Vec<DVector<f64>>,
    pairs: usize,
}

impl ImpulseFit {
    /// An empty fit of `taps` taps for `dof` joints.
    #[must_use]
    pub fn new(dof: usize, taps: usize) -> Self {
        let taps = taps.max(1);
        Self {
            taps,
            xtx: vec![DMatrix::zeros(taps, taps); dof],
            xty: vec![DVector::zeros(taps); dof],
            pairs: 0,
        }
    }

    /// Pairs of rollouts added.
    #[must_use]
    pub fn pairs(&self) -> usize {
        self.pairs
    }

    /// Adds the pair (`a` → `b`): Δu = b's played feed-forward − a's, Δq
    /// likewise. Records of another shape are ignored.
    pub fn add(&mut self, a: &RolloutRecord, b: &RolloutRecord) {
        let (dof, n) = (a.q.channels(), a.q.len());
        if b.q.len() != n || b.q.channels() != dof || dof != self.xtx.len() {
            return;
        }
        let taps = self.taps.min(n);
        for j in 0..dof {
            let du: Vec<f64> = (0..n)
                .map(|t| b.u_ffwd.at(j, t) - a.u_ffwd.at(j, t))
                .collect();
            let dq: Vec<f64> = (0..n).map(|t| b.q.at(j, t) - a.q.at(j, t)).collect();
            let (xtx, xty) = (&mut self.xtx[j], &mut self.xty[j]);
            for t in 0..n {
                let m = taps.min(t + 1);
                for k in 0..m {
                    let xk = du[t - k];
                    if xk == 0.0 {
                        continue;
                    }
                    xty[k] += xk * dq[t];
                    for l in 0..m {
                        xtx[(k, l)] += xk * du[t - l];
                    }
                }
            }
        }
        self.pairs += 1;
    }

    /// The fitted impulse response of each joint (`None` for a joint whose
    /// feed-forward never changed).
    #[must_use]
    pub fn impulse_responses(&self) -> Vec<Option<Vec<f64>>> {
        self.xtx
            .iter()
            .zip(&self.xty)
            .map(|(xtx, xty)| {
                let trace = xtx.trace();
                if !(trace > 0.0 && trace.is_finite()) {
                    return None;
                }
                let mut a = xtx.clone();
                let ridge = 1e-3 * trace / self.taps as f64;
                for k in 0..self.taps {
                    a[(k, k)] += ridge;
                }
                a.cholesky().map(|c| c.solve(xty).iter().copied().collect())
            })
            .collect()
    }
}

/// The next feed-forward `u_{j+1} = u_j + D Δθ` of the lifted law (module
/// doc) from `record`, with the impulse responses `h` (per joint; a joint
/// without one keeps its feed-forward).
#[must_use]
pub fn next_signal(
    record: &RolloutRecord,
    h: &[Option<Vec<f64>>],
    gains: &LiftedGains,
    scale: f64,
    map: &DmpMap,
) -> Signal {
    let (dof, n) = (record.q.channels(), record.q.len());
    let p = map.config().params_per_dof();
    let mut out = record.u_ffwd.clone();
    if n != map.len() {
        return out;
    }
    for j in 0..dof {
        let Some(hj) = h.get(j).and_then(Option::as_ref) else {
            continue;
        };
        // B = G D, column by column.
        let mut b = DMatrix::<f64>::zeros(n, p);
        for c in 0..p {
            let d = map.decode_column(c);
            for t in 0..n {
                let mut acc = 0.0;
                for (k, hk) in hj.iter().enumerate().take(t + 1) {
                    acc += hk * d[t - k];
                }
                b[(t, c)] = acc;
            }
        }
        let e =
            DVector::from_iterator(n, (0..n).map(|t| record.q_ref.at(j, t) - record.q.at(j, t)));
        let mut btb = b.transpose() * &b;
        let trace = btb.trace();
        if !(trace > 0.0 && trace.is_finite()) {
            continue;
        }
        // Levenberg–Marquardt scaling: each column's own ridge (the DMP's
        // weight columns are ~1/k_s of the start and goal columns, and a
        // ridge on the trace would erase them).
        let floor = 1e-12 * trace / p as f64;
        for c in 0..p {
            btb[(c, c)] += gains.ridge * btb[(c, c)] + floor;
        }
        let rhs = b.transpose() * e;
        let Some(step) = btb.cholesky().map(|c| c.solve(&rhs)) else {
            continue;
        };
        let step = step * (gains.gain * scale);
        let ch = out.channel_mut(j);
        for c in 0..p {
            let d = map.decode_column(c);
            for (u, dc) in ch.iter_mut().zip(d) {
                *u += step[c] * dc;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::dmp::DmpConfig;
    use skillmem_shared::rollout::RolloutStats;

    const N: usize = 120;
    const DT: f64 = 1.0 / 30.0;
    const H: [f64; 6] = [0.0, 0.0, 0.1, 0.4, 0.3, 0.1];

    fn plant(u: &Signal) -> RolloutRecord {
        let mut q = Signal::zeros(1, N, DT);
        let mut q_ref = Signal::zeros(1, N, DT);
        for t in 0..N {
            let mut y = 0.0;
            for (k, hk) in H.iter().enumerate() {
                if let Some(s) = t.checked_sub(k) {
                    y += hk * u.at(0, s);
                }
            }
            let x = t as f64 / N as f64;
            q.set(0, t, y);
            q_ref.set(0, t, (std::f64::consts::PI * x).sin().powi(2));
        }
        RolloutRecord {
            q_ref,
            q,
            u_ffwd: u.clone(),
            u_fb: Signal::zeros(1, N, DT),
            pressure: None,
            stats: RolloutStats::default(),
        }
    }

    #[test]
    fn the_fit_recovers_an_exact_fir_plant_and_one_step_reaches_the_optimum() {
        let config = DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        };
        let map = DmpMap::new(&config, N, DT).expect("valid");
        let zero = Signal::zeros(1, N, DT);
        // Excitation: a rich signal in the DMP's span.
        let mut theta: Vec<f64> = (0..config.params_per_dof())
            .map(|c| ((c * 7 % 5) as f64 - 2.0) * 50.0)
            .collect();
        theta[config.params_per_dof() - 1] = 0.0;
        let mut u = vec![0.0; N];
        map.decode_dof(&theta, &mut u);
        let excited = Signal::from_channels(&[u], DT).expect("one channel");
        let (a, b) = (plant(&zero), plant(&excited));
        let mut fit = ImpulseFit::new(1, 10);
        fit.add(&a, &b);
        let h = fit.impulse_responses();
        let hj = h[0].as_ref().expect("excited");
        for (k, want) in H.iter().enumerate() {
            assert!((hj[k] - want).abs() < 0.02, "tap {k}: {} vs {want}", hj[k]);
        }
        // One full step (γ = 1) from zero: the error left is (nearly) the
        // least-squares residual of the DMP family through the plant, far
        // below the first error.
        let gains = LiftedGains {
            gain: 1.0,
            ridge: 1e-9,
        };
        let u1 = next_signal(&a, &h, &gains, 1.0, &map);
        let r1 = plant(&u1);
        assert!(r1.mse() < 0.01 * a.mse(), "{} vs {}", r1.mse(), a.mse());
    }
}
