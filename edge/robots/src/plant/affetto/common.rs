//! Shared pieces of the simulated Affetto arm's pneumatics, sensors and PIDF.
//!
//! Everything between the controller's valve commands and the joint torque:
//!
//! * [`valve`]: command quantisation (8 bit, 0–600 kPa), transport delay, the
//!   chamber pressure lag and rate limit, piston torque, friction and
//!   joint-limit torques.
//! * [`sensor`]: 100 Hz joint-angle (% of range) and pressure sensing with
//!   noise and a 5th-order Butterworth low-pass on the angles.
//! * [`pidf`]: Affetto's PIDF pressure controller (30 Hz).
//!
//! # Conventions used by every module
//!
//! * 6 joints, indexed 0–5 (Affetto's joints 1–6).
//! * 12 chambers, interleaved per joint: `[a₁, b₁, a₂, b₂, …, a₆, b₆]`.
//!   Chamber `a` produces positive torque, `b` negative:
//!   τ = r·A·(p_a − p_b).
//! * Pressures are gauge pressures in kPa; angles in rad inside the physics,
//!   in % of the joint range (0 at the lower limit, 100 at the upper) at the
//!   sensor and controller; torques in N·m; time in s.
//! * Step functions never allocate: every buffer is sized at construction.
//!
//! The joint-angle mapping used by sensor and controller is
//! `q_% = 100 · (q − q_lo) / (q_hi − q_lo)` ([`JointLimits::to_percent`]).

use rand::Rng;
use std::fmt;

/// Number of joints of the arm.
pub const N_JOINTS: usize = 6;
/// Number of air chambers (two per joint, interleaved `a, b`).
pub const N_CHAMBERS: usize = 2 * N_JOINTS;

/// Deterministic RNG used by the simulation (seedable, portable).
pub type SimRng = rand_chacha::ChaCha8Rng;

/// Errors raised when a parameter is invalid.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A parameter is out of its valid range.
    InvalidParameter {
        /// Name of the parameter (struct field).
        name: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The requested transport delay exceeds the delay line's capacity.
    DelayTooLong {
        /// Requested delay in physics steps.
        requested: usize,
        /// Capacity of the delay line in physics steps.
        capacity: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, reason } => {
                write!(f, "invalid parameter `{name}`: {reason}")
            }
            Error::DelayTooLong {
                requested,
                capacity,
            } => write!(
                f,
                "transport delay of {requested} steps exceeds the delay line capacity of {capacity} steps"
            ),
        }
    }
}

impl std::error::Error for Error {}

pub(crate) fn invalid(name: &'static str, reason: &'static str) -> Error {
    Error::InvalidParameter { name, reason }
}

/// Joint position limits in rad, per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    lower_rad: [f64; N_JOINTS],
    upper_rad: [f64; N_JOINTS],
}

impl JointLimits {
    /// Limits from per-joint lower and upper bounds (rad). Each bound must be
    /// finite and `lower < upper`.
    pub fn new(lower_rad: [f64; N_JOINTS], upper_rad: [f64; N_JOINTS]) -> Result<Self, Error> {
        for j in 0..N_JOINTS {
            if !lower_rad[j].is_finite() || !upper_rad[j].is_finite() {
                return Err(invalid("joint limits", "bounds must be finite"));
            }
            if lower_rad[j] >= upper_rad[j] {
                return Err(invalid("joint limits", "lower bound must be below upper"));
            }
        }
        Ok(Self {
            lower_rad,
            upper_rad,
        })
    }

    /// Lower bounds (rad).
    pub fn lower_rad(&self) -> &[f64; N_JOINTS] {
        &self.lower_rad
    }

    /// Upper bounds (rad).
    pub fn upper_rad(&self) -> &[f64; N_JOINTS] {
        &self.upper_rad
    }

    /// Joint `j`'s angle `q_rad` in % of its range: 0 at the lower limit,
    /// 100 at the upper. Not clipped (a joint beyond a limit reads < 0 or
    /// > 100). Panics if `j >= 6`.
    pub fn to_percent(&self, j: usize, q_rad: f64) -> f64 {
        100.0 * (q_rad - self.lower_rad[j]) / (self.upper_rad[j] - self.lower_rad[j])
    }

    /// Inverse of [`to_percent`](Self::to_percent): % of range → rad.
    /// Panics if `j >= 6`.
    pub fn from_percent(&self, j: usize, q_pct: f64) -> f64 {
        self.lower_rad[j] + q_pct / 100.0 * (self.upper_rad[j] - self.lower_rad[j])
    }
}

/// One standard-normal draw (mean 0, variance 1) by the Box–Muller
/// transform: `z = √(−2 ln u₁) · cos(2π u₂)`, `u₁ ∈ (0, 1]`, `u₂ ∈ [0, 1)`.
/// Consumes exactly two `f64` draws from `rng`.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn joint_limits_reject_bad_bounds() {
        let mut lo = [-1.0; N_JOINTS];
        let hi = [1.0; N_JOINTS];
        assert!(JointLimits::new(lo, hi).is_ok());
        lo[3] = 1.0;
        assert!(JointLimits::new(lo, hi).is_err());
        lo[3] = f64::NAN;
        assert!(JointLimits::new(lo, hi).is_err());
    }

    #[test]
    fn percent_round_trip() {
        let lim = JointLimits::new([-0.5; N_JOINTS], [1.5; N_JOINTS]).expect("valid limits");
        for j in 0..N_JOINTS {
            let q = 0.3 + 0.1 * j as f64;
            approx::assert_relative_eq!(
                lim.from_percent(j, lim.to_percent(j, q)),
                q,
                epsilon = 1e-12
            );
        }
        approx::assert_relative_eq!(lim.to_percent(0, 0.5), 50.0, epsilon = 1e-12);
    }

    #[test]
    fn standard_normal_moments() {
        let mut rng = SimRng::seed_from_u64(7);
        let n = 200_000;
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let z = standard_normal(&mut rng);
            s += z;
            s2 += z * z;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "var {var}");
    }
}
