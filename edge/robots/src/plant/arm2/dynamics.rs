//! Closed-form rigid-body dynamics of the compliant 2-DOF arm.
//!
//! Generalised coordinates `q = [q_a1, q_p1, q_a2, q_p2]` (rad, counter-clockwise,
//! all zero = arm straight along +x). In absolute angles
//! `z = S q = [θ_h1, φ₁, θ_h2, φ₂]` — hub 1, link 1, hub 2, link 2, with S the
//! lower-triangular matrix of ones — the kinetic energy separates:
//!
//! ```text
//! T = ½ I_h1 θ̇_h1² + ½ I_h2 θ̇_h2² + ½ A φ̇₁² + ½ B φ̇₂² + C cos(φ₂ − φ₁) φ̇₁ φ̇₂
//! A = m₁ l₁²/3 + (m_h2 + m₂ + m_L) l₁²         (link 1 about the shoulder, elbow masses at l₁)
//! B = m₂ l₂²/3 + m_L l₂²                        (link 2 and load about the elbow)
//! C = (m₂ l₂/2 + m_L l₂) l₁
//! V = g (G₁ sin φ₁ + G₂ sin φ₂) + ½ k₁ q_p1² + ½ k₂ q_p2²
//! G₁ = m₁ l₁/2 + (m_h2 + m₂ + m_L) l₁,   G₂ = m₂ l₂/2 + m_L l₂
//! ```
//!
//! (hub 1 sits on the fixed shoulder axis, so its mass does not move). The
//! generalised forces `Q = [τ₁, −k₁q_p1 − c₁q̇_p1, τ₂, −k₂q_p2 − c₂q̇_p2]` map to
//! `Q_z = S⁻ᵀ Q = [Q₀−Q₁, Q₁−Q₂, Q₂−Q₃, Q₃]`, and Lagrange's equations in z are
//! two decoupled hub equations `I_h z̈ = Q_z` plus the 2×2 link system
//!
//! ```text
//! [A      C cosδ] [φ̈₁]   [Q_z1 + C sinδ φ̇₂² − g G₁ cos φ₁]
//! [C cosδ B     ] [φ̈₂] = [Q_z3 − C sinδ φ̇₁² − g G₂ cos φ₂],   δ = φ₂ − φ₁
//! ```
//!
//! and `q̈ = S⁻¹ z̈` (successive differences). This is exact for the model of
//! [`super::Arm2Params`]; the energy test integrates it with damping off.

use super::Arm2Params;

/// Mass and gravity coefficients derived once from the parameters.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients {
    i_h1: f64,
    i_h2: f64,
    a: f64,
    b: f64,
    c: f64,
    g1: f64,
    g2: f64,
    k: [f64; 2],
    damping: [f64; 2],
}

impl Coefficients {
    /// Derives the coefficients of the equations of motion.
    #[must_use]
    pub fn new(p: &Arm2Params) -> Self {
        let [d1, d2] = p.dof;
        let (l1, l2) = (d1.link_length_m, d2.link_length_m);
        let (m1, m2, ml) = (d1.link_mass_kg, d2.link_mass_kg, p.load_kg);
        let elbow_mass = d2.hub_mass_kg + m2 + ml;
        let g = p.gravity_mps2;
        Self {
            i_h1: d1.hub_inertia_kgm2,
            i_h2: d2.hub_inertia_kgm2,
            a: m1 * l1 * l1 / 3.0 + elbow_mass * l1 * l1,
            b: m2 * l2 * l2 / 3.0 + ml * l2 * l2,
            c: (m2 * l2 / 2.0 + ml * l2) * l1,
            g1: g * (m1 * l1 / 2.0 + elbow_mass * l1),
            g2: g * (m2 * l2 / 2.0 + ml * l2),
            k: [d1.stiffness_nm_per_rad, d2.stiffness_nm_per_rad],
            damping: [d1.damping_nms_per_rad, d2.damping_nms_per_rad],
        }
    }

    /// Accelerations `q̈` for positions `q`, velocities `qd` and actuator torques `tau` (N·m).
    #[must_use]
    #[inline]
    pub fn accelerations(&self, q: &[f64; 4], qd: &[f64; 4], tau: [f64; 2]) -> [f64; 4] {
        let phi1 = q[0] + q[1];
        let phi2 = phi1 + q[2] + q[3];
        let w1 = qd[0] + qd[1];
        let w2 = w1 + qd[2] + qd[3];
        let (s1, c1) = phi1.sin_cos();
        let (s2, c2) = phi2.sin_cos();
        // sin/cos of δ = φ₂ − φ₁ from the two angles.
        let sd = s2 * c1 - c2 * s1;
        let cd = c2 * c1 + s2 * s1;
        let f = [
            tau[0],
            -self.k[0] * q[1] - self.damping[0] * qd[1],
            tau[1],
            -self.k[1] * q[3] - self.damping[1] * qd[3],
        ];
        let qz = [f[0] - f[1], f[1] - f[2], f[2] - f[3], f[3]];
        let zdd0 = qz[0] / self.i_h1;
        let zdd2 = qz[2] / self.i_h2;
        let r1 = qz[1] + self.c * sd * w2 * w2 - self.g1 * c1;
        let r2 = qz[3] - self.c * sd * w1 * w1 - self.g2 * c2;
        let m12 = self.c * cd;
        let det = self.a * self.b - m12 * m12;
        let zdd1 = (self.b * r1 - m12 * r2) / det;
        let zdd3 = (self.a * r2 - m12 * r1) / det;
        [zdd0, zdd1 - zdd0, zdd2 - zdd1, zdd3 - zdd2]
    }

    /// Total mechanical energy `T + V` in J (gravity zero at y = 0).
    #[must_use]
    pub fn energy(&self, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
        let phi1 = q[0] + q[1];
        let phi2 = phi1 + q[2] + q[3];
        let wh1 = qd[0];
        let w1 = qd[0] + qd[1];
        let wh2 = w1 + qd[2];
        let w2 = wh2 + qd[3];
        let kinetic = 0.5 * self.i_h1 * wh1 * wh1
            + 0.5 * self.i_h2 * wh2 * wh2
            + 0.5 * self.a * w1 * w1
            + 0.5 * self.b * w2 * w2
            + self.c * (phi2 - phi1).cos() * w1 * w2;
        let potential = self.g1 * phi1.sin()
            + self.g2 * phi2.sin()
            + 0.5 * self.k[0] * q[1] * q[1]
            + 0.5 * self.k[1] * q[3] * q[3];
        kinetic + potential
    }

    /// Static equilibrium holding the link-side angles `q_link = [φ₁, φ₂ − φ₁]`:
    /// the joint positions and the actuator torques that hold them at rest.
    #[must_use]
    pub fn equilibrium(&self, q_link: [f64; 2]) -> ([f64; 4], [f64; 2]) {
        let phi1 = q_link[0];
        let phi2 = q_link[0] + q_link[1];
        let tau2 = self.g2 * phi2.cos();
        let tau1 = self.g1 * phi1.cos() + tau2;
        let q_p2 = -tau2 / self.k[1];
        let q_p1 = -tau1 / self.k[0];
        ([phi1 - q_p1, q_p1, q_link[1] - q_p2, q_p2], [tau1, tau2])
    }
}
