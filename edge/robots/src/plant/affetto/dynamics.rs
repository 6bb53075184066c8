//! Rigid-body dynamics of the arm: mass matrix by the composite-rigid-body
//! algorithm (CRBA), bias forces / inverse dynamics by the recursive
//! Newton–Euler algorithm (RNEA), forward dynamics by a fixed-size 6×6
//! Cholesky solve, gravity torques and energies.
//!
//! # Conventions and units
//!
//! * Everything is expressed in the base frame (x forward, y left, z up),
//!   SI units: rad, rad/s, rad/s², N·m, kg·m², J. Joint torque `τᵢ` is the
//!   moment about the joint axis `zᵢ` that the actuator applies to link `i`
//!   (and, reacting, to link `i−1`).
//! * Equation of motion (no friction, no damping, no joint limits):
//!
//!   ```text
//!   M(q) q̈ + h(q, q̇) = τ,      h(q, q̇) = C(q, q̇) q̇ + g(q)
//!   M(q) = Σₖ Jₖᵀ 𝕀ₖ Jₖ + diag(armature)
//!   ```
//!
//!   The armature (reflected actuator inertia, kg·m²) is added to the
//!   diagonal of `M` exactly as MuJoCo does; it contributes
//!   `½ Σ armatureᵢ q̇ᵢ²` to the kinetic energy and nothing to `h`.
//!
//! # Kinematic quantities (per link `k`, base frame)
//!
//! `oₖ`, `zₖ`, `Rₖ` as in [`crate::chain`]; COM `cₖ = oₖ + Rₖ comₖ`;
//! rotational inertia about the COM `Iₖ = Rₖ Iₖ,local Rₖᵀ`.
//!
//! # CRBA (mass matrix)
//!
//! With the Plücker motion vector of joint `i` at the base origin
//! `sᵢ = (zᵢ, oᵢ × zᵢ)` and the composite body `{i, …, 6}` summarised by its
//! mass `m_C`, first moment `h_C = Σ mₖ cₖ` and rotational inertia about the
//! base origin `I_C = Σ [Iₖ + mₖ(|cₖ|² 𝟙 − cₖ cₖᵀ)]`, the spatial force needed
//! to give the composite a unit acceleration of joint `i` at rest is
//!
//! ```text
//! n = I_C zᵢ + h_C × vᵢ,   f = m_C vᵢ − h_C × zᵢ,   vᵢ = oᵢ × zᵢ
//! M[j][i] = M[i][j] = zⱼ · n + (oⱼ × zⱼ) · f        for j ≤ i
//! M[i][i] += armatureᵢ
//! ```
//!
//! # RNEA (inverse dynamics)
//!
//! Gravity enters as a fictitious upward acceleration of the base,
//! `a₀ = −g`. Outward pass (`ω₀ = ω̇₀ = 0`, `o₀ = 0`, `dᵢ = oᵢ − oᵢ₋₁`):
//!
//! ```text
//! aᵢ  = aᵢ₋₁ + ω̇ᵢ₋₁ × dᵢ + ωᵢ₋₁ × (ωᵢ₋₁ × dᵢ)       acceleration of point oᵢ
//! ωᵢ  = ωᵢ₋₁ + zᵢ q̇ᵢ
//! ω̇ᵢ  = ω̇ᵢ₋₁ + zᵢ q̈ᵢ + ωᵢ₋₁ × zᵢ q̇ᵢ
//! a_cᵢ = aᵢ + ω̇ᵢ × rᵢ + ωᵢ × (ωᵢ × rᵢ),   rᵢ = cᵢ − oᵢ
//! Fᵢ  = mᵢ a_cᵢ,   Nᵢ = Iᵢ ω̇ᵢ + ωᵢ × Iᵢ ωᵢ
//! ```
//!
//! Inward pass (`f₇ = n₇ = 0`; `nᵢ` is the moment about `oᵢ`):
//!
//! ```text
//! fᵢ = Fᵢ + fᵢ₊₁
//! nᵢ = Nᵢ + rᵢ × Fᵢ + nᵢ₊₁ + (oᵢ₊₁ − oᵢ) × fᵢ₊₁
//! τᵢ = zᵢ · nᵢ + armatureᵢ q̈ᵢ
//! ```
//!
//! `h(q, q̇) = RNEA(q, q̇, 0)` and `g(q) = RNEA(q, 0, 0)`.
//!
//! # Energy
//!
//! ```text
//! T = Σₖ ½ mₖ |v_cₖ|² + ½ ωₖᵀ Iₖ ωₖ + ½ Σᵢ armatureᵢ q̇ᵢ²   (= ½ q̇ᵀ M q̇)
//! V = −Σₖ mₖ g · cₖ        (zero when every COM is at base height z = 0)
//! ```
//!
//! None of the functions in this module allocate.

// Index loops mirror the equations in the module doc.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::plant::affetto::chain::{rodrigues, Chain, NJ};

/// Kinetic and potential energy of the arm, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Kinetic energy including the armature term, J.
    pub kinetic_j: f64,
    /// Gravitational potential energy relative to base height z = 0, J.
    pub potential_j: f64,
}

impl Energy {
    /// Total mechanical energy `T + V`, J.
    pub fn total_j(&self) -> f64 {
        self.kinetic_j + self.potential_j
    }
}

/// Base-frame kinematic quantities needed by the dynamics algorithms.
struct Kin {
    origin: [Vector3<f64>; NJ],
    axis: [Vector3<f64>; NJ],
    com: [Vector3<f64>; NJ],
    inertia: [Matrix3<f64>; NJ],
}

impl Chain {
    #[inline(always)]
    fn kin(&self, q: &[f64; NJ]) -> Kin {
        let p = &self.params;
        let mut origin = [Vector3::zeros(); NJ];
        let mut axis = [Vector3::zeros(); NJ];
        let mut com = [Vector3::zeros(); NJ];
        let mut inertia = [Matrix3::zeros(); NJ];
        let mut r_prev = Matrix3::identity();
        let mut o_prev = Vector3::zeros();
        for i in 0..NJ {
            let o = o_prev + r_prev * p.translations_m[i];
            axis[i] = r_prev * self.unit_axes[i];
            let r = r_prev * rodrigues(&self.axis_outer[i], &self.axis_cross[i], q[i]);
            com[i] = o + r * p.link_com_m[i];
            inertia[i] = r * p.link_inertia_kgm2[i] * r.transpose();
            origin[i] = o;
            r_prev = r;
            o_prev = o;
        }
        Kin {
            origin,
            axis,
            com,
            inertia,
        }
    }

    fn crba(&self, k: &Kin) -> Matrix6<f64> {
        let p = &self.params;
        let mut m = Matrix6::zeros();
        let mut mass_c = 0.0;
        let mut h_c = Vector3::zeros();
        let mut i_c = Matrix3::zeros();
        let mut lin = [Vector3::zeros(); NJ];
        for i in 0..NJ {
            lin[i] = k.origin[i].cross(&k.axis[i]);
        }
        for i in (0..NJ).rev() {
            let mk = p.link_mass_kg[i];
            let c = k.com[i];
            mass_c += mk;
            h_c += c * mk;
            i_c += k.inertia[i]
                + (Matrix3::from_diagonal_element(c.norm_squared()) - c * c.transpose()) * mk;
            let z = k.axis[i];
            let v = lin[i];
            let n = i_c * z + h_c.cross(&v);
            let f = v * mass_c - h_c.cross(&z);
            for j in 0..=i {
                let mji = k.axis[j].dot(&n) + lin[j].dot(&f);
                m[(j, i)] = mji;
                m[(i, j)] = mji;
            }
            m[(i, i)] += p.armature_kgm2[i];
        }
        m
    }

    fn rnea(&self, k: &Kin, qd: &[f64; NJ], qdd: &[f64; NJ]) -> [f64; NJ] {
        let p = &self.params;
        let mut w = Vector3::zeros();
        let mut wd = Vector3::zeros();
        let mut a = -p.gravity_mps2;
        let mut o_prev = Vector3::zeros();
        let mut force = [Vector3::zeros(); NJ];
        let mut moment = [Vector3::zeros(); NJ];
        for i in 0..NJ {
            let d = k.origin[i] - o_prev;
            a += wd.cross(&d) + w.cross(&w.cross(&d));
            let zqd = k.axis[i] * qd[i];
            wd += k.axis[i] * qdd[i] + w.cross(&zqd);
            w += zqd;
            let r = k.com[i] - k.origin[i];
            let ac = a + wd.cross(&r) + w.cross(&w.cross(&r));
            let iw = k.inertia[i] * w;
            let fi = ac * p.link_mass_kg[i];
            force[i] = fi;
            // Moment of link i's own inertial wrench about oᵢ.
            moment[i] = k.inertia[i] * wd + w.cross(&iw) + r.cross(&fi);
            o_prev = k.origin[i];
        }
        let mut tau = [0.0; NJ];
        let mut f = Vector3::zeros();
        let mut n = Vector3::zeros();
        let mut o_next = k.origin[NJ - 1];
        for i in (0..NJ).rev() {
            n += moment[i] + (o_next - k.origin[i]).cross(&f);
            f += force[i];
            tau[i] = k.axis[i].dot(&n) + p.armature_kgm2[i] * qdd[i];
            o_next = k.origin[i];
        }
        tau
    }

    /// Joint-space mass matrix `M(q)` (kg·m², symmetric positive definite)
    /// by the composite-rigid-body algorithm, armature on the diagonal.
    pub fn mass_matrix(&self, q: &[f64; NJ]) -> Matrix6<f64> {
        self.crba(&self.kin(q))
    }

    /// Inverse dynamics by RNEA: the torques `τ = M(q) q̈ + h(q, q̇)` (N·m)
    /// that produce accelerations `qdd` (rad/s²) at state `(q, qd)`.
    pub fn inverse_dynamics(&self, q: &[f64; NJ], qd: &[f64; NJ], qdd: &[f64; NJ]) -> [f64; NJ] {
        self.rnea(&self.kin(q), qd, qdd)
    }

    /// Bias forces `h(q, q̇) = C(q, q̇) q̇ + g(q)` (N·m) by RNEA with `q̈ = 0`.
    pub fn bias_forces(&self, q: &[f64; NJ], qd: &[f64; NJ]) -> [f64; NJ] {
        self.rnea(&self.kin(q), qd, &[0.0; NJ])
    }

    /// Gravity torques `g(q)` (N·m): the torques that hold the arm still at
    /// `q` (RNEA with `q̇ = q̈ = 0`).
    pub fn gravity(&self, q: &[f64; NJ]) -> [f64; NJ] {
        self.rnea(&self.kin(q), &[0.0; NJ], &[0.0; NJ])
    }

    /// Forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (rad/s²) via a
    /// stack-allocated 6×6 Cholesky factorisation. Returns `None` only if
    /// `M` is not numerically positive definite (impossible for validated
    /// parameters) or the inputs are not finite.
    pub fn try_accelerations(
        &self,
        q: &[f64; NJ],
        qd: &[f64; NJ],
        tau: &[f64; NJ],
    ) -> Option<[f64; NJ]> {
        let k = self.kin(q);
        let m = self.crba(&k);
        let h = self.rnea(&k, qd, &[0.0; NJ]);
        let mut b = Vector6::zeros();
        for i in 0..NJ {
            b[i] = tau[i] - h[i];
        }
        let x = m.cholesky()?.solve(&b);
        let out: [f64; NJ] = x.into();
        if out.iter().all(|v| v.is_finite()) {
            Some(out)
        } else {
            None
        }
    }

    /// Forward dynamics `q̈ = M(q)⁻¹ (τ − h(q, q̇))` (rad/s²) for torques
    /// `tau` (N·m). Returns all-NaN if [`Chain::try_accelerations`] fails,
    /// which cannot happen for finite inputs and validated parameters.
    pub fn accelerations(&self, q: &[f64; NJ], qd: &[f64; NJ], tau: &[f64; NJ]) -> [f64; NJ] {
        self.try_accelerations(q, qd, tau).unwrap_or([f64::NAN; NJ])
    }

    /// One linearly implicit step of the damped dynamics: the accelerations
    /// `q̈` that solve `(M(q) + h B) q̈ = τ − h(q, q̇) − B q̇` for a diagonal
    /// viscous damping `B = diag(damping)` (N·m·s/rad), so that
    /// `q̇ₙ₊₁ = q̇ₙ + h q̈` is stable for any damping (the explicit step is
    /// not once `h b / I` nears 2). `tau` excludes the damping. Returns
    /// `None` if the factorisation fails.
    pub fn damped_accelerations(
        &self,
        q: &[f64; NJ],
        qd: &[f64; NJ],
        tau: &[f64; NJ],
        damping: &[f64; NJ],
        h: f64,
    ) -> Option<[f64; NJ]> {
        let k = self.kin(q);
        let mut m = self.crba(&k);
        let bias = self.rnea(&k, qd, &[0.0; NJ]);
        let mut b = Vector6::zeros();
        for i in 0..NJ {
            m[(i, i)] += h * damping[i];
            b[i] = tau[i] - bias[i] - damping[i] * qd[i];
        }
        let x = m.cholesky()?.solve(&b);
        let out: [f64; NJ] = x.into();
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Kinetic (including armature) and potential energy at `(q, qd)`, J,
    /// computed directly from link velocities, independently of `M`.
    pub fn energy(&self, q: &[f64; NJ], qd: &[f64; NJ]) -> Energy {
        let p = &self.params;
        let k = self.kin(q);
        let mut w = Vector3::zeros();
        let mut v = Vector3::zeros(); // velocity of point oᵢ
        let mut o_prev = Vector3::zeros();
        let mut kinetic = 0.0;
        let mut potential = 0.0;
        for i in 0..NJ {
            v += w.cross(&(k.origin[i] - o_prev));
            w += k.axis[i] * qd[i];
            let vc = v + w.cross(&(k.com[i] - k.origin[i]));
            let m = p.link_mass_kg[i];
            kinetic += 0.5 * m * vc.norm_squared()
                + 0.5 * w.dot(&(k.inertia[i] * w))
                + 0.5 * p.armature_kgm2[i] * qd[i] * qd[i];
            potential -= m * p.gravity_mps2.dot(&k.com[i]);
            o_prev = k.origin[i];
        }
        Energy {
            kinetic_j: kinetic,
            potential_j: potential,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const G: f64 = crate::plant::affetto::chain::STANDARD_GRAVITY_MPS2;

    #[test]
    fn gravity_at_zero_pose_matches_hand_calculation() {
        // Arm hanging straight down. Holding torques (N·m):
        // j1 (axis −x at the base): every COM is at y < 0, the weight pulls
        //   the shoulder down; τ₁ = g (0.04·0.20 + 0.08·(0.10+0.40+0.10+0.30+0.15)).
        // j2 (axis −x at y = −0.08): all distal COMs on its vertical → 0.
        // j3, j5 (axis −y): only the hand COM is off the vertical, 0.015 m
        //   forward: τ = 0.015 · 0.15 · g.
        // j4, j6 (vertical axes): 0.
        let chain = Chain::default();
        let t = chain.gravity(&[0.0; NJ]);
        let t1 = G * (0.04 * 0.20 + 0.08 * 1.05);
        let t35 = 0.015 * 0.15 * G;
        let expected = [t1, 0.0, t35, 0.0, t35, 0.0];
        for i in 0..NJ {
            assert_relative_eq!(t[i], expected[i], epsilon = 1e-12);
        }
    }

    #[test]
    fn mass_matrix_at_zero_pose_elbow_entry() {
        // M[4][4] at q = 0: forearm and hand rotating about the elbow-flexion
        // axis (−y through (0, −0.08, −0.16)).
        let chain = Chain::default();
        let m = chain.mass_matrix(&[0.0; NJ]);
        let forearm = 0.30 * 0.07f64.powi(2) + 0.30 * 0.14f64.powi(2) / 12.0;
        // Hand COM is 0.14 + 0.04 m below the elbow axis and 0.015 m forward.
        let hand = 0.15 * (0.015f64.powi(2) + 0.18f64.powi(2)) + 1e-4;
        let expected = forearm + hand + 0.002;
        assert_relative_eq!(m[(4, 4)], expected, max_relative = 1e-12);
        // M[5][5]: hand about the wrist (vertical) axis, COM 0.015 m off it.
        let expected = 0.15 * 0.015f64.powi(2) + 1e-4 + 0.001;
        assert_relative_eq!(m[(5, 5)], expected, max_relative = 1e-12);
    }

    #[test]
    fn mass_matrix_is_spd() {
        let chain = Chain::default();
        let m = chain.mass_matrix(&[0.3, 0.5, -0.4, 0.9, 1.7, -0.6]);
        assert_relative_eq!(m, m.transpose(), epsilon = 1e-15);
        assert!(m.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn energy_zero_velocity_is_potential_only() {
        let chain = Chain::default();
        let e = chain.energy(&[0.0; NJ], &[0.0; NJ]);
        assert_eq!(e.kinetic_j, 0.0);
        // Σ m z_c at the hanging pose.
        let mz =
            0.20 * 0.0 + 0.10 * 0.0 + 0.40 * -0.08 + 0.10 * -0.13 + 0.30 * -0.23 + 0.15 * -0.34;
        assert_relative_eq!(e.potential_j, G * mz, epsilon = 1e-12);
    }
}
