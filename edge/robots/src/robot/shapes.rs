//! The family of end-effector curves of the arm2 tracking task (paper Fig. 4).
//!
//! A smooth morph between a circle and a figure-eight, both closed curves that
//! start and end at the centre point `c` (m, in the arm's vertical plane):
//!
//! ```text
//! circle(σ) = (sin 2πσ, 1 − cos 2πσ)
//! eight(σ)  = (sin 2πσ, sin 4πσ)
//! p(σ; s)   = c + r · ((1 − s) · circle(σ) + s · eight(σ)),   σ ∈ [0, 1], s ∈ [0, 1]
//! ```
//!
//! Shape #i of 100 is `s = (i − 1) / 99`: #1 the circle, #100 the figure-eight.
//! The path parameter follows a minimum-jerk profile in time,
//! `σ(t) = 10 τ³ − 15 τ⁴ + 6 τ⁵` with `τ = t / T_move`, so the tip starts and
//! stops at rest.

use serde::{Deserialize, Serialize};

/// Centre and size of the curve family.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeFamily {
    /// Start/end point c in m, shoulder at the origin, y up.
    pub centre_m: [f64; 2],
    /// Size r in m.
    pub radius_m: f64,
}

impl Default for ShapeFamily {
    fn default() -> Self {
        Self {
            centre_m: [0.35, 0.05],
            radius_m: 0.12,
        }
    }
}

impl ShapeFamily {
    /// Shape parameter of shape #`index` (1-based, 1..=100).
    #[must_use]
    pub fn shape_of_index(index: usize) -> f64 {
        (index.clamp(1, 100) - 1) as f64 / 99.0
    }

    /// Tip position for path parameter `sigma` ∈ [0, 1] on shape `s` ∈ [0, 1].
    #[must_use]
    pub fn point(&self, s: f64, sigma: f64) -> [f64; 2] {
        let a = 2.0 * std::f64::consts::PI * sigma;
        let circle = [a.sin(), 1.0 - a.cos()];
        let eight = [a.sin(), (2.0 * a).sin()];
        let r = self.radius_m;
        [
            self.centre_m[0] + r * ((1.0 - s) * circle[0] + s * eight[0]),
            self.centre_m[1] + r * ((1.0 - s) * circle[1] + s * eight[1]),
        ]
    }
}

/// Minimum-jerk time scaling `σ(τ)` for `τ` ∈ [0, 1] (clamped outside).
#[must_use]
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_are_closed_and_morph_smoothly() {
        let f = ShapeFamily::default();
        for s in [0.0, 0.3, 1.0] {
            let (a, b) = (f.point(s, 0.0), f.point(s, 1.0));
            assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
            assert_eq!(a, f.centre_m);
        }
        assert_eq!(ShapeFamily::shape_of_index(1), 0.0);
        assert_eq!(ShapeFamily::shape_of_index(100), 1.0);
        assert!((ShapeFamily::shape_of_index(50) - 49.0 / 99.0).abs() < 1e-15);
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-15);
    }
}
