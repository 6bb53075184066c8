//! Seal friction with stiction (Stribeck) for the `flow` model.
//!
//! Per joint, at velocity `v` (rad/s), acting against the motion:
//!
//! ```text
//! F(v) = (F_c + (F_s − F_c) · exp(−(v / v_s)²)) · tanh(v / v_ε) + b · v
//! ```
//!
//! `F_c` Coulomb, `F_s` static (break-away) friction, `v_s` the Stribeck
//! velocity, `b` viscous, `v_ε` the width of the stick band: below it the
//! friction is a stiff damper of slope `F_s / v_ε`, so that a joint whose
//! drive τ stays well below `F_s` creeps at about `v_ε · τ / F_s` (more as τ
//! nears `F_s`, where tanh saturates) — it sticks.
//! The integrator takes the stiff part implicitly: [`Stribeck::damping`]
//! goes into the damping matrix of the semi-implicit step
//! (`(M + h D) q̈ = τ − F(q̇) + D q̇ − D q̇ − h(q, q̇)`). It is the larger of
//! the local slope `dF/dv` and the secant `F(v)/v`: with the slope alone,
//! taken just outside the stick band where it is only `b`, a light joint
//! jumps across the band every step (a period-2 velocity chatter of
//! ±0.02–0.1 rad/s at 2–10 g·m², found in review); the secant is the stiff
//! damping the band would apply, so the step lands in it and sticks.
//!
//! | parameter | default | source |
//! |---|---|---|
//! | `F_c` | 5 % of the joint's full piston torque (`r·A·600 kPa`): 0.44 N·m (joints 1–3, 25 mm bore, 30 mm arm), 0.19 N·m (4–6, 20 mm, 20 mm) | the brief: Coulomb ≈ 5 % of full force for small cylinders' seals |
//! | `F_s` | 1.3 × `F_c` | the brief: static ≈ 1.3 × Coulomb |
//! | `b` | 0.2 N·m·s/rad (joints 1–3), 0.1 (4–6) | the brief: viscous ≤ 0.1–0.3 N·m·s/rad |
//! | `v_s` | 0.2 rad/s (6 mm/s at a 30 mm arm) | Stribeck velocities of pneumatic cylinders are a few mm/s to ~10 mm/s at the piston |
//! | `v_ε` | 0.0005 rad/s | numerical: creep ≈ 0.015°/s at half the break-away torque; at 0.002 a held shoulder crept 2 % of its range in 15 s |

use serde::{Deserialize, Serialize};

use super::common::{invalid, Error, N_JOINTS};

/// Stribeck friction parameters per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stribeck {
    /// Coulomb friction `F_c`, N·m.
    pub coulomb_nm: [f64; N_JOINTS],
    /// Static (break-away) friction `F_s ≥ F_c`, N·m.
    pub static_nm: [f64; N_JOINTS],
    /// Viscous coefficient `b`, N·m·s/rad.
    pub viscous_nms_per_rad: [f64; N_JOINTS],
    /// Stribeck velocity `v_s`, rad/s.
    pub stribeck_vel_rad_per_s: f64,
    /// Width of the stick band `v_ε`, rad/s.
    pub stick_vel_rad_per_s: f64,
}

impl Default for Stribeck {
    fn default() -> Self {
        let coulomb = [0.44, 0.44, 0.44, 0.19, 0.19, 0.19];
        Self {
            coulomb_nm: coulomb,
            static_nm: coulomb.map(|c| 1.3 * c),
            viscous_nms_per_rad: [0.2, 0.2, 0.2, 0.1, 0.1, 0.1],
            stribeck_vel_rad_per_s: 0.2,
            stick_vel_rad_per_s: 0.0005,
        }
    }
}

fn non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl Stribeck {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.coulomb_nm.iter().all(|&x| non_negative(x)) {
            return Err(invalid("coulomb_nm", "must be finite and >= 0"));
        }
        if !self
            .static_nm
            .iter()
            .zip(&self.coulomb_nm)
            .all(|(&s, &c)| s.is_finite() && s >= c)
        {
            return Err(invalid("static_nm", "must be finite and >= coulomb_nm"));
        }
        if !self.viscous_nms_per_rad.iter().all(|&x| non_negative(x)) {
            return Err(invalid("viscous_nms_per_rad", "must be finite and >= 0"));
        }
        for (name, v) in [
            ("stribeck_vel_rad_per_s", self.stribeck_vel_rad_per_s),
            ("stick_vel_rad_per_s", self.stick_vel_rad_per_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, "must be finite and > 0"));
            }
        }
        Ok(())
    }

    /// The same seals with the Coulomb and static friction of every joint
    /// times `factor` (viscous friction and the velocities unchanged): how a
    /// study varies the stiction (`[plant] friction_scale`).
    #[must_use]
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            coulomb_nm: self.coulomb_nm.map(|c| c * factor),
            static_nm: self.static_nm.map(|c| c * factor),
            ..*self
        }
    }

    /// The friction force `F(v)` of joint `j` (N·m, the sign of `v`; it acts
    /// as `−F`).
    #[must_use]
    pub fn force(&self, j: usize, v: f64) -> f64 {
        let level = self.coulomb_nm[j]
            + (self.static_nm[j] - self.coulomb_nm[j])
                * (-(v / self.stribeck_vel_rad_per_s).powi(2)).exp();
        level * (v / self.stick_vel_rad_per_s).tanh() + self.viscous_nms_per_rad[j] * v
    }

    /// The damping the semi-implicit step takes implicitly for joint `j` at
    /// `v` (N·m·s/rad): `max(dF/dv, F(v)/v, b)` (module doc; the Stribeck
    /// curve's negative slope is left explicit). At `v = 0`, `F_s / v_ε + b`.
    #[must_use]
    pub fn damping(&self, j: usize, v: f64) -> f64 {
        let secant = if v.abs() > 1e-12 {
            self.force(j, v) / v
        } else {
            self.static_nm[j] / self.stick_vel_rad_per_s + self.viscous_nms_per_rad[j]
        };
        let d = self.slope(j, v).max(secant);
        if d.is_finite() {
            d
        } else {
            self.viscous_nms_per_rad[j]
        }
    }

    /// `max(dF/dv, b)` of joint `j` at `v` (N·m·s/rad).
    #[must_use]
    pub fn slope(&self, j: usize, v: f64) -> f64 {
        let (vs, ve) = (self.stribeck_vel_rad_per_s, self.stick_vel_rad_per_s);
        let extra = self.static_nm[j] - self.coulomb_nm[j];
        let g = (-(v / vs).powi(2)).exp();
        let level = self.coulomb_nm[j] + extra * g;
        let dlevel = extra * g * (-2.0 * v / (vs * vs));
        let th = (v / ve).tanh();
        let d = dlevel * th + level * (1.0 - th * th) / ve + self.viscous_nms_per_rad[j];
        d.max(self.viscous_nms_per_rad[j])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_curve_has_breakaway_coulomb_and_viscous_parts() {
        let f = Stribeck::default();
        // Odd in v.
        for v in [1e-4, 0.01, 0.3, 2.0] {
            assert_relative_eq!(f.force(0, -v), -f.force(0, v), epsilon = 1e-12);
        }
        // Just out of the stick band: ≈ F_s; far beyond v_s: F_c + b v.
        assert_relative_eq!(
            f.force(0, 0.02),
            f.static_nm[0] + 0.2 * 0.02,
            max_relative = 0.02
        );
        assert_relative_eq!(f.force(0, 2.0), 0.44 + 0.2 * 2.0, max_relative = 1e-6);
        // The Stribeck dip: friction at 0.3 rad/s is below that at 0.02.
        assert!(f.force(0, 0.3) < f.force(0, 0.02));
        assert_eq!(f.force(3, 0.0), 0.0);
    }

    #[test]
    fn scaling_scales_coulomb_and_static_and_keeps_the_rest() {
        let f = Stribeck::default();
        let half = f.scaled(0.5);
        for j in 0..N_JOINTS {
            assert_relative_eq!(half.coulomb_nm[j], 0.5 * f.coulomb_nm[j]);
            assert_relative_eq!(half.static_nm[j], 0.5 * f.static_nm[j]);
            assert_eq!(half.viscous_nms_per_rad[j], f.viscous_nms_per_rad[j]);
        }
        assert_eq!(half.stribeck_vel_rad_per_s, f.stribeck_vel_rad_per_s);
        assert_eq!(half.stick_vel_rad_per_s, f.stick_vel_rad_per_s);
        assert!(half.validate().is_ok());
        // Without Coulomb and static friction only the viscous part is left.
        let none = f.scaled(0.0);
        assert!(none.validate().is_ok());
        assert_relative_eq!(none.force(0, 2.0), 0.2 * 2.0, epsilon = 1e-12);
        assert_eq!(f.scaled(1.0), f);
    }

    #[test]
    fn slope_is_the_derivative_where_it_is_positive() {
        let f = Stribeck::default();
        for v in [0.0, 5e-4, 1e-3, 0.004, 1.0] {
            let dv = 1e-7;
            let numeric = (f.force(1, v + dv) - f.force(1, v - dv)) / (2.0 * dv);
            let want = numeric.max(0.2);
            assert_relative_eq!(f.slope(1, v), want, max_relative = 1e-4);
        }
        // In the stick band, a stiff damper.
        assert!(f.slope(0, 0.0) > 100.0);
        // The implicit damping is at least the secant F(v)/v.
        for v in [0.0, 1e-4, 0.003, 0.01, 0.5] {
            let d = f.damping(0, v);
            assert!(d >= f.slope(0, v) && d.is_finite());
            if v > 0.0 {
                assert!(d >= f.force(0, v) / v - 1e-12);
            }
        }
    }

    /// One light joint (2 g·m²) under a small net torque, semi-implicit
    /// steps as the plant takes them: it sticks (no period-2 chatter).
    #[test]
    fn a_light_joint_under_a_small_torque_sticks() {
        let f = Stribeck::default();
        let (m, h, tau) = (0.002, 1e-3, 0.05);
        let mut v = 0.05;
        let mut late = Vec::new();
        for k in 0..2000 {
            let d = f.damping(3, v);
            let a = (tau - f.force(3, v)) / (m + h * d);
            v += h * a;
            if k >= 1900 {
                late.push(v);
            }
        }
        let max = late.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Creep ≈ v_ε τ / F_s = 0.0005 · 0.05 / 0.247 ≈ 1e-4 rad/s.
        assert!(max < 1e-3, "velocity {max} rad/s after 2 s");
    }

    #[test]
    fn static_below_coulomb_is_refused() {
        let f = Stribeck {
            static_nm: [0.1; N_JOINTS],
            ..Stribeck::default()
        };
        let e = f.validate().expect_err("static < coulomb");
        assert!(e.to_string().contains("static_nm"), "{e}");
    }
}
