//! Planar kinematics of the 2-link arm on its link-side angles.
//!
//! Forward: with `q = [q₁, q₂]` (q₁ the shoulder's absolute angle, q₂ the
//! elbow's angle relative to link 1),
//! `p = l₁ (cos q₁, sin q₁) + l₂ (cos(q₁+q₂), sin(q₁+q₂))`.
//!
//! Inverse (analytic, one fixed elbow branch so that a smooth path maps to a
//! smooth joint trajectory): `cos q₂ = (|p|² − l₁² − l₂²) / (2 l₁ l₂)`,
//! `q₂ = ±acos(·)` by the branch, `q₁ = atan2(p_y, p_x) − atan2(l₂ sin q₂, l₁ + l₂ cos q₂)`.

use thiserror::Error;

/// Which of the two IK solutions: the sign of the elbow angle q₂.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elbow {
    /// q₂ ≥ 0.
    Positive,
    /// q₂ ≤ 0.
    Negative,
}

/// A point the arm cannot reach.
#[derive(Debug, Error, PartialEq)]
#[error(
    "point ({x:.4}, {y:.4}) m is out of reach: distance {dist:.4} m not in [{min:.4}, {max:.4}]"
)]
pub struct IkError {
    /// Target x in m.
    pub x: f64,
    /// Target y in m.
    pub y: f64,
    /// Its distance from the shoulder.
    pub dist: f64,
    /// Innermost reachable distance `|l₁ − l₂|`.
    pub min: f64,
    /// Outermost reachable distance `l₁ + l₂`.
    pub max: f64,
}

/// Tip position (m) for link-side angles `q` (rad) and link lengths `l` (m).
#[must_use]
pub fn forward(q: [f64; 2], l: [f64; 2]) -> [f64; 2] {
    let a = q[0] + q[1];
    [
        l[0] * q[0].cos() + l[1] * a.cos(),
        l[0] * q[0].sin() + l[1] * a.sin(),
    ]
}

/// Link-side angles that put the tip at `p`, on the given elbow branch.
pub fn inverse(p: [f64; 2], l: [f64; 2], elbow: Elbow) -> Result<[f64; 2], IkError> {
    let r2 = p[0] * p[0] + p[1] * p[1];
    let dist = r2.sqrt();
    let (min, max) = ((l[0] - l[1]).abs(), l[0] + l[1]);
    if !(dist >= min && dist <= max) {
        return Err(IkError {
            x: p[0],
            y: p[1],
            dist,
            min,
            max,
        });
    }
    let c2 = ((r2 - l[0] * l[0] - l[1] * l[1]) / (2.0 * l[0] * l[1])).clamp(-1.0, 1.0);
    let q2 = match elbow {
        Elbow::Positive => c2.acos(),
        Elbow::Negative => -c2.acos(),
    };
    let q1 = p[1].atan2(p[0]) - (l[1] * q2.sin()).atan2(l[0] + l[1] * q2.cos());
    Ok([q1, q2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const L: [f64; 2] = [0.40, 0.35];

    proptest! {
        #[test]
        fn ik_then_fk_round_trips(r in 0.06f64..0.74, a in -3.1f64..3.1, positive in any::<bool>()) {
            let p = [r * a.cos(), r * a.sin()];
            let elbow = if positive { Elbow::Positive } else { Elbow::Negative };
            let q = inverse(p, L, elbow).expect("reachable");
            let branch_ok = if positive { q[1] >= 0.0 } else { q[1] <= 0.0 };
            prop_assert!(branch_ok);
            let back = forward(q, L);
            prop_assert!((back[0] - p[0]).abs() < 1e-12 && (back[1] - p[1]).abs() < 1e-12);
        }

        #[test]
        fn fk_then_ik_recovers_the_angles(q1 in -3.0f64..3.0, q2 in 0.05f64..3.0) {
            let q = inverse(forward([q1, q2], L), L, Elbow::Positive).expect("reachable");
            let wrap = |x: f64| (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
            prop_assert!(wrap(q[0] - q1).abs() < 1e-9 && (q[1] - q2).abs() < 1e-9);
        }
    }

    #[test]
    fn out_of_reach_is_an_error() {
        assert!(inverse([0.8, 0.0], L, Elbow::Positive).is_err());
        assert!(inverse([0.01, 0.0], L, Elbow::Positive).is_err());
        assert!(inverse([f64::NAN, 0.0], L, Elbow::Positive).is_err());
    }
}
