//! Damped-least-squares inverse kinematics for the 3-D hand position with a
//! null-space pull towards the rest pose, clamped to the joint limits.
//!
//! # Iteration
//!
//! With hand error `e = p* − p(q)` (m), Jacobian `J = ∂p/∂q` (3×6, m/rad):
//!
//! ```text
//! J⁺_λ = Jᵀ (J Jᵀ + λ² I₃)⁻¹                                  (6×3, rad/m)
//! Δq   = J⁺_λ e + (I₆ − J⁺_λ J) k_null (q_rest − q)
//! q   ← clamp(q + α Δq, q_lower, q_upper),   α = min(1, Δ_max / ‖Δq‖∞)
//! ```
//!
//! Joint limits use a small active set: a joint that sits on a limit and
//! whose step would push it further out has its Jacobian column and its
//! null-space pull zeroed, and the step is recomputed, so the remaining
//! joints do the work instead of stalling against the clamp.
//!
//! # Constants ([`IkConfig::default`])
//!
//! | symbol | value | meaning |
//! |---|---|---|
//! | λ | 1·10⁻³ m | damping; keeps `J Jᵀ + λ² I` invertible near singularities |
//! | k_null | 0.5 | gain of the pull to the rest pose, per iteration |
//! | Δ_max | 0.2 rad | largest joint change per iteration (∞-norm) |
//! | max_iterations | 500 | iteration cap |
//! | step_tolerance | 1·10⁻¹⁰ rad | converged when ‖α Δq‖∞ falls below this |
//! | accept_residual | 1·10⁻³ m | `solve` fails if the final ‖e‖ exceeds this |
//!
//! Convergence is declared when the step, not only the residual, is tiny, so
//! the null-space motion has settled as well: the converged `q` is then (to
//! the tolerance) the fixed point of the iteration for that target, a
//! function of the target alone within one branch. That is what makes
//! seeded IK along a closed path return to its start configuration.
//!
//! Because the damped projector `I − J⁺_λ J` is not exact, the fixed point
//! keeps a residual of order `k_null λ² ‖q_rest − q‖ / σ_min(J)`, a few
//! micrometres here (σ_min ≈ 0.1 m/rad on the hand paths); this bias is
//! deterministic and far below the 1 mm acceptance threshold.

// Index loops mirror the equations in the module doc.
#![allow(clippy::needless_range_loop)]

use core::fmt;

use nalgebra::{Matrix3, Matrix6, Matrix6x3, Vector3, Vector6};

use crate::plant::affetto::chain::{Chain, NJ};

/// Tuning constants of the IK iteration (see the module doc for meaning).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConfig {
    /// Damping λ, m.
    pub lambda_m: f64,
    /// Null-space gain `k_null` (dimensionless, per iteration, in (0, 1]).
    pub k_null: f64,
    /// Largest allowed joint change per iteration, rad.
    pub max_step_rad: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Convergence threshold on the applied step (∞-norm), rad.
    pub step_tolerance_rad: f64,
    /// Largest hand error accepted by [`Ik::solve`], m.
    pub accept_residual_m: f64,
}

impl Default for IkConfig {
    /// λ = 1 mm, k_null = 0.5, Δ_max = 0.2 rad, 500 iterations, step
    /// tolerance 10⁻¹⁰ rad, accepted residual 1 mm.
    fn default() -> Self {
        Self {
            lambda_m: 1e-3,
            k_null: 0.5,
            max_step_rad: 0.2,
            max_iterations: 500,
            step_tolerance_rad: 1e-10,
            accept_residual_m: 1e-3,
        }
    }
}

/// Why [`Ik::solve`] failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkError {
    /// The hand error stayed above [`IkConfig::accept_residual_m`].
    ResidualTooLarge {
        /// Final hand error ‖e‖, m.
        residual_m: f64,
        /// Iterations performed.
        iterations: usize,
    },
    /// The target or the seed contains NaN or infinity.
    NonFiniteInput,
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ResidualTooLarge {
                residual_m,
                iterations,
            } => write!(
                f,
                "IK residual {:.3} mm above tolerance after {iterations} iterations",
                residual_m * 1e3
            ),
            Self::NonFiniteInput => write!(f, "IK target or seed is not finite"),
        }
    }
}

impl std::error::Error for IkError {}

/// Full result of one IK solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint configuration, rad (always within the limits).
    pub q: [f64; NJ],
    /// Final hand error ‖p* − p(q)‖, m.
    pub residual_m: f64,
    /// Iterations performed.
    pub iterations: usize,
    /// Whether the step tolerance was reached before the iteration cap.
    pub converged: bool,
}

/// Position IK solver for a [`Chain`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ik {
    chain: Chain,
    config: IkConfig,
}

impl Ik {
    /// Solver for `chain` with constants `config`; the rest pose and limits
    /// are taken from the chain's parameters.
    pub fn new(chain: Chain, config: IkConfig) -> Self {
        Self { chain, config }
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The iteration constants.
    pub fn config(&self) -> &IkConfig {
        &self.config
    }

    /// One IK step `Δq` (before step-size limiting) at `q` for hand error
    /// `e`, with joints on a limit removed when they would be pushed out.
    fn step(&self, q: &[f64; NJ], e: &Vector3<f64>, j: &nalgebra::Matrix3x6<f64>) -> Vector6<f64> {
        let p = self.chain.params();
        let lam2 = self.config.lambda_m * self.config.lambda_m;
        let mut free = [true; NJ];
        let mut dq = Vector6::zeros();
        // At most NJ + 1 passes: each extra pass freezes at least one joint.
        for _ in 0..=NJ {
            let mut jw = *j;
            let mut pull = Vector6::zeros();
            for i in 0..NJ {
                if free[i] {
                    pull[i] = self.config.k_null * (p.rest_pose_rad[i] - q[i]);
                } else {
                    jw.column_mut(i).fill(0.0);
                }
            }
            let a = jw * jw.transpose() + Matrix3::from_diagonal_element(lam2);
            let Some(a_inv) = a.try_inverse() else {
                return Vector6::zeros();
            };
            let jp: Matrix6x3<f64> = jw.transpose() * a_inv;
            let null = Matrix6::identity() - jp * jw;
            dq = jp * e + null * pull;
            for i in 0..NJ {
                if !free[i] {
                    dq[i] = 0.0;
                }
            }
            let mut changed = false;
            for i in 0..NJ {
                let at_lower = q[i] <= p.lower_limit_rad[i] && dq[i] < 0.0;
                let at_upper = q[i] >= p.upper_limit_rad[i] && dq[i] > 0.0;
                if free[i] && (at_lower || at_upper) {
                    free[i] = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        dq
    }

    /// Runs the iteration from `seed` (clamped to the limits first) and
    /// reports the result whether or not it is acceptable.
    pub fn solve_detailed(&self, target: &Vector3<f64>, seed: &[f64; NJ]) -> IkSolution {
        let mut q = self.chain.clamp_to_limits(seed);
        let mut iterations = 0;
        let mut converged = false;
        while iterations < self.config.max_iterations {
            let (p, j) = self.chain.forward_and_jacobian(&q);
            let e = target - p;
            let mut dq = self.step(&q, &e, &j);
            let max = dq.amax();
            if max > self.config.max_step_rad {
                dq *= self.config.max_step_rad / max;
            }
            let mut applied = 0.0f64;
            for i in 0..NJ {
                let new = (q[i] + dq[i]).clamp(
                    self.chain.params().lower_limit_rad[i],
                    self.chain.params().upper_limit_rad[i],
                );
                applied = applied.max((new - q[i]).abs());
                q[i] = new;
            }
            iterations += 1;
            if applied < self.config.step_tolerance_rad {
                converged = true;
                break;
            }
        }
        let residual_m = (target - self.chain.forward(&q)).norm();
        IkSolution {
            q,
            residual_m,
            iterations,
            converged,
        }
    }

    /// Solves for joint angles placing the hand at `target` (m, base frame),
    /// starting from `seed` (rad). Fails if the final hand error exceeds
    /// [`IkConfig::accept_residual_m`] (1 mm by default).
    pub fn solve(&self, target: &Vector3<f64>, seed: &[f64; NJ]) -> Result<[f64; NJ], IkError> {
        if !target.iter().chain(seed.iter()).all(|v| v.is_finite()) {
            return Err(IkError::NonFiniteInput);
        }
        let sol = self.solve_detailed(target, seed);
        if sol.residual_m.is_finite() && sol.residual_m <= self.config.accept_residual_m {
            Ok(sol.q)
        } else {
            Err(IkError::ResidualTooLarge {
                residual_m: sol.residual_m,
                iterations: sol.iterations,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_a_point_generated_by_forward_kinematics() {
        let ik = Ik::default();
        let chain = ik.chain();
        let q_true = [0.2, 0.4, 0.6, 0.3, 1.2, -0.2];
        let target = chain.forward(&q_true);
        let sol = ik.solve_detailed(&target, &chain.params().rest_pose_rad);
        assert!(sol.converged, "{sol:?}");
        assert!(sol.residual_m < 1e-5, "{sol:?}");
        assert!(chain.within_limits(&sol.q, 0.0));
    }

    #[test]
    fn rest_pose_target_returns_rest_pose() {
        // The rest pose is a fixed point: zero error and zero null pull.
        let ik = Ik::default();
        let rest = ik.chain().params().rest_pose_rad;
        let target = ik.chain().forward(&rest);
        let q = ik.solve(&target, &[0.0, 0.0, 0.0, 0.0, 0.5, 0.0]);
        let q = q.expect("rest pose is reachable");
        for i in 0..NJ {
            assert!((q[i] - rest[i]).abs() < 1e-6, "joint {i}: {q:?}");
        }
    }

    #[test]
    fn null_space_pull_does_not_move_the_hand_and_reduces_distance_to_rest() {
        // Solving the same target from two seeds gives the same hand position;
        // the solution is no farther from rest than the seed configuration.
        let ik = Ik::default();
        let chain = ik.chain();
        let rest = chain.params().rest_pose_rad;
        let q_seed = [0.4, 0.8, 0.2, 0.6, 1.5, 0.5];
        let target = chain.forward(&q_seed);
        let q = ik.solve(&target, &q_seed).expect("reachable");
        assert!((chain.forward(&q) - target).norm() < 1e-5);
        let dist = |a: &[f64; NJ]| -> f64 {
            a.iter()
                .zip(rest.iter())
                .map(|(x, r)| (x - r).powi(2))
                .sum::<f64>()
        };
        assert!(dist(&q) < dist(&q_seed) - 0.1, "{q:?}");
    }

    #[test]
    fn unreachable_target_is_an_error() {
        let ik = Ik::default();
        let far = Vector3::new(1.0, -0.1, 0.0);
        match ik.solve(&far, &ik.chain().params().rest_pose_rad) {
            Err(IkError::ResidualTooLarge { residual_m, .. }) => assert!(residual_m > 0.5),
            other => panic!("expected failure, got {other:?}"),
        }
        assert_eq!(
            ik.solve(&Vector3::new(f64::NAN, 0.0, 0.0), &[0.0; NJ]),
            Err(IkError::NonFiniteInput)
        );
    }

    #[test]
    fn respects_limits_when_target_needs_them() {
        // A target reachable only with the elbow at its 2.2 rad limit or
        // beyond: the solver must stay within limits while getting close.
        let ik = Ik::default();
        let chain = ik.chain();
        let mut q = chain.params().rest_pose_rad;
        q[4] = 2.2;
        let target = chain.forward(&q);
        let sol = ik.solve_detailed(&target, &chain.params().rest_pose_rad);
        assert!(chain.within_limits(&sol.q, 0.0));
        assert!(sol.residual_m < 1e-3, "{sol:?}");
    }
}
