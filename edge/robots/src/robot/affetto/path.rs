//! The family of closed hand paths (a circle morphing into a figure-eight),
//! their minimum-jerk timing, and joint trajectories obtained by seeded IK.
//!
//! # Geometry
//!
//! For shape parameter `s ∈ [0, 1]` and path parameter `σ ∈ [0, 1]`:
//!
//! ```text
//! circle(σ) = (sin 2πσ, 1 − cos 2πσ)
//! eight(σ)  = (sin 2πσ, sin 4πσ)
//! p₂(σ; s)  = (1 − s)·circle(σ) + s·eight(σ)        (dimensionless)
//! p(σ; s)   = (x_plane, c_y + r·p₂,₁, c_z + r·p₂,₂)  (m, base frame)
//! ```
//!
//! Every path starts and ends at the centre `c = (x_plane, c_y, c_z)`
//! (`p₂(0) = p₂(1) = 0`). The plane is vertical, `x = x_plane` in front of
//! the robot; the first 2-D coordinate maps to base y (towards the robot's
//! left), the second to base z (up). Over the family, `p₂,₁ ∈ [−1, 1]` and
//! `p₂,₂ ∈ [−1, 2]`, so the hand stays in `y ∈ c_y ± r`,
//! `z ∈ [c_z − r, c_z + 2r]`.
//!
//! Defaults ([`PathParams::default`]): `x_plane = 0.20 m`,
//! `c = (y, z) = (−0.12, −0.14) m`, `r = 0.05 m`. The centre lies about 7 cm
//! straight behind the rest-pose hand `(0.274, −0.125, −0.139) m`. Over the
//! 101 shapes `s = 0, 0.01, …, 1` the IK solutions keep the elbow bent
//! (elbow flexion 1.15…1.84 rad), stay ≥ 0.29 rad from every joint limit and
//! ≥ 0.099 m/rad in the smallest singular value of `J` (run the
//! `family_report` example). The brief's suggested `x_plane ≈ 0.18 m` also
//! works but flexes the elbow to 1.97 rad (0.23 rad from its limit) with a
//! slightly retracted shoulder; 0.20 m is more comfortable.
//!
//! # Timing
//!
//! A trajectory with timing `τ = (s, T)` lasts `D = t_rest + T + t_rest`
//! seconds (`t_rest = 0.5 s`): rest at the start point, motion for `T`
//! seconds, rest at the (same) end point. During the motion the path
//! parameter follows the minimum-jerk profile
//!
//! ```text
//! σ(t) = 10u³ − 15u⁴ + 6u⁵,   u = (t − t_rest) / T ∈ [0, 1]
//! ```
//!
//! (σ = 0 before, σ = 1 after). `T ∈ [1.6, 26.6] s`. Samples are taken at
//! `t_k = k·Δt`, `k = 0, 1, …, ⌊D/Δt⌋`.
//!
//! # Joint trajectory
//!
//! [`Planner::joint_trajectory`] **solves IK per sample**: the first sample
//! from the rest pose, each later sample seeded with the previous solution,
//! every solve iterated to full convergence (step < 10⁻¹⁰ rad). A converged
//! solution is the fixed point of the IK iteration for its target within the
//! branch followed, so the joint path is a function of σ alone: it depends
//! on `T` only through the timing σ(t), the joint path is continuous, and it
//! closes on itself (first sample = last sample).

// Index loops mirror the equations in the module doc.
#![allow(clippy::needless_range_loop)]

use core::f64::consts::TAU;
use core::fmt;

use nalgebra::Vector3;

use super::ik::{Ik, IkError};
use crate::plant::affetto::chain::NJ;

/// Shortest allowed motion duration `T`, s.
pub const MIN_MOTION_DURATION_S: f64 = 1.6;
/// Longest allowed motion duration `T`, s.
pub const MAX_MOTION_DURATION_S: f64 = 26.6;

/// Unit circle through the origin: `(sin 2πσ, 1 − cos 2πσ)`.
pub fn circle(sigma: f64) -> [f64; 2] {
    let (s, c) = (TAU * sigma).sin_cos();
    [s, 1.0 - c]
}

/// Figure-eight through the origin: `(sin 2πσ, sin 4πσ)`.
pub fn eight(sigma: f64) -> [f64; 2] {
    [(TAU * sigma).sin(), (2.0 * TAU * sigma).sin()]
}

/// Dimensionless family member `(1 − s)·circle(σ) + s·eight(σ)`.
pub fn shape_2d(s: f64, sigma: f64) -> [f64; 2] {
    let c = circle(sigma);
    let e = eight(sigma);
    [(1.0 - s) * c[0] + s * e[0], (1.0 - s) * c[1] + s * e[1]]
}

/// Minimum-jerk profile `10u³ − 15u⁴ + 6u⁵`, with `u` clamped to `[0, 1]`.
pub fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
}

/// Placement of the path family in the base frame, and the rest phases.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathParams {
    /// x coordinate of the vertical path plane, m.
    pub x_plane_m: f64,
    /// Base-frame y of the path centre (start/end point), m.
    pub center_y_m: f64,
    /// Base-frame z of the path centre (start/end point), m.
    pub center_z_m: f64,
    /// Scale `r` of the dimensionless shapes, m.
    pub radius_m: f64,
    /// Rest duration at the start and at the end, s.
    pub rest_duration_s: f64,
}

impl Default for PathParams {
    /// `x_plane = 0.20 m`, centre `(y, z) = (−0.12, −0.14) m`, `r = 0.05 m`,
    /// rest phases of 0.5 s.
    fn default() -> Self {
        Self {
            x_plane_m: 0.20,
            center_y_m: -0.12,
            center_z_m: -0.14,
            radius_m: 0.05,
            rest_duration_s: 0.5,
        }
    }
}

impl PathParams {
    /// Hand target `p(σ; s)` in the base frame, m.
    pub fn point(&self, s: f64, sigma: f64) -> Vector3<f64> {
        let p = shape_2d(s, sigma);
        Vector3::new(
            self.x_plane_m,
            self.center_y_m + self.radius_m * p[0],
            self.center_z_m + self.radius_m * p[1],
        )
    }

    /// Start (= end) point of every path, m.
    pub fn center(&self) -> Vector3<f64> {
        Vector3::new(self.x_plane_m, self.center_y_m, self.center_z_m)
    }

    /// Total duration `D = 2 t_rest + T`, s.
    pub fn total_duration_s(&self, motion_duration_s: f64) -> f64 {
        2.0 * self.rest_duration_s + motion_duration_s
    }

    /// Path parameter σ at time `t_s` for motion duration `T`.
    pub fn sigma_at(&self, t_s: f64, motion_duration_s: f64) -> f64 {
        min_jerk((t_s - self.rest_duration_s) / motion_duration_s)
    }

    /// Sample times `k·Δt`, `k = 0…⌊D/Δt⌋` (the quotient is rounded when it is
    /// within 10⁻⁹ of an integer, so `D` itself is included then).
    pub fn sample_times(&self, motion_duration_s: f64, sample_period_s: f64) -> Vec<f64> {
        let d = self.total_duration_s(motion_duration_s);
        let ratio = d / sample_period_s;
        let n = if (ratio - ratio.round()).abs() < 1e-9 {
            ratio.round()
        } else {
            ratio.floor()
        } as usize;
        (0..=n).map(|k| k as f64 * sample_period_s).collect()
    }
}

/// Why a trajectory could not be generated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathError {
    /// Shape parameter outside `[0, 1]` or not finite.
    InvalidShape(f64),
    /// Motion duration outside `[1.6, 26.6] s` or not finite.
    InvalidDuration(f64),
    /// Sample period not in `(0, t_rest]` (the end rest must be sampled).
    InvalidSamplePeriod(f64),
    /// IK failed at a sample.
    Ik {
        /// Index of the failing sample.
        sample: usize,
        /// The IK failure.
        error: IkError,
    },
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidShape(s) => write!(f, "shape parameter {s} not in [0, 1]"),
            Self::InvalidDuration(t) => write!(
                f,
                "motion duration {t} s not in [{MIN_MOTION_DURATION_S}, {MAX_MOTION_DURATION_S}] s"
            ),
            Self::InvalidSamplePeriod(dt) => write!(f, "invalid sample period {dt} s"),
            Self::Ik { sample, error } => write!(f, "IK failed at sample {sample}: {error}"),
        }
    }
}

impl std::error::Error for PathError {}

/// Generates hand and joint trajectories for the path family.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Planner {
    ik: Ik,
    path: PathParams,
}

impl Planner {
    /// Planner using `ik` (whose chain supplies rest pose and limits) and
    /// the path placement `path`.
    pub fn new(ik: Ik, path: PathParams) -> Self {
        Self { ik, path }
    }

    /// The IK solver.
    pub fn ik(&self) -> &Ik {
        &self.ik
    }

    /// The path placement.
    pub fn path(&self) -> &PathParams {
        &self.path
    }

    fn check(&self, s: f64, t: f64, dt: f64) -> Result<(), PathError> {
        if !(0.0..=1.0).contains(&s) {
            return Err(PathError::InvalidShape(s));
        }
        if !(MIN_MOTION_DURATION_S..=MAX_MOTION_DURATION_S).contains(&t) {
            return Err(PathError::InvalidDuration(t));
        }
        if !(dt > 0.0 && dt <= self.path.rest_duration_s) {
            return Err(PathError::InvalidSamplePeriod(dt));
        }
        Ok(())
    }

    /// Hand targets (m) at the sample times for timing `(s, T)` and sample
    /// period `Δt` (s).
    pub fn hand_trajectory(
        &self,
        s: f64,
        motion_duration_s: f64,
        sample_period_s: f64,
    ) -> Result<Vec<Vector3<f64>>, PathError> {
        self.check(s, motion_duration_s, sample_period_s)?;
        Ok(self
            .path
            .sample_times(motion_duration_s, sample_period_s)
            .into_iter()
            .map(|t| self.path.point(s, self.path.sigma_at(t, motion_duration_s)))
            .collect())
    }

    /// Joint trajectory (rad) for timing `(s, T)` sampled every `Δt` s, by
    /// IK per sample seeded with the previous solution (see module doc).
    pub fn joint_trajectory(
        &self,
        s: f64,
        motion_duration_s: f64,
        sample_period_s: f64,
    ) -> Result<Vec<[f64; NJ]>, PathError> {
        let targets = self.hand_trajectory(s, motion_duration_s, sample_period_s)?;
        let mut out = Vec::with_capacity(targets.len());
        let mut seed = self.ik.chain().params().rest_pose_rad;
        for (k, target) in targets.iter().enumerate() {
            let q = self
                .ik
                .solve(target, &seed)
                .map_err(|error| PathError::Ik { sample: k, error })?;
            out.push(q);
            seed = q;
        }
        Ok(out)
    }
}

/// [`Planner::joint_trajectory`] with the default chain, IK constants and
/// path placement.
pub fn joint_trajectory(
    s: f64,
    motion_duration_s: f64,
    sample_period_s: f64,
) -> Result<Vec<[f64; NJ]>, PathError> {
    Planner::default().joint_trajectory(s, motion_duration_s, sample_period_s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn shapes_start_and_end_at_origin() {
        for s in [0.0, 0.3, 1.0] {
            let a = shape_2d(s, 0.0);
            let b = shape_2d(s, 1.0);
            assert!(a[0].abs() < 1e-15 && a[1].abs() < 1e-15);
            assert!(b[0].abs() < 1e-12 && b[1].abs() < 1e-12);
        }
    }

    #[test]
    fn circle_and_eight_geometry() {
        // circle: every point at distance 1 from (0, 1); top at σ = ½.
        for k in 0..50 {
            let c = circle(k as f64 / 50.0);
            assert_relative_eq!(c[0].hypot(c[1] - 1.0), 1.0, epsilon = 1e-14);
        }
        assert_relative_eq!(circle(0.5)[1], 2.0, epsilon = 1e-15);
        // eight: crosses the origin at σ = ½, mirror-symmetric about both axes.
        let m = eight(0.5);
        assert!(m[0].abs() < 1e-15 && m[1].abs() < 1e-15);
        let a = eight(0.2);
        let b = eight(0.7);
        let c = eight(0.3);
        assert_relative_eq!(a[0], -b[0], epsilon = 1e-14);
        assert_relative_eq!(a[1], b[1], epsilon = 1e-14);
        assert_relative_eq!(a[0], c[0], epsilon = 1e-14);
        assert_relative_eq!(a[1], -c[1], epsilon = 1e-14);
        // morph is the convex combination
        let p = shape_2d(0.25, 0.1);
        assert_relative_eq!(p[0], (TAU * 0.1).sin(), epsilon = 1e-15);
        assert_relative_eq!(
            p[1],
            0.75 * (1.0 - (TAU * 0.1).cos()) + 0.25 * (2.0 * TAU * 0.1).sin(),
            epsilon = 1e-15
        );
    }

    #[test]
    fn min_jerk_boundary_conditions() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_relative_eq!(min_jerk(1.0), 1.0, epsilon = 1e-15);
        assert_relative_eq!(min_jerk(0.5), 0.5, epsilon = 1e-15);
        assert_eq!(min_jerk(-1.0), 0.0);
        assert_relative_eq!(min_jerk(2.0), 1.0, epsilon = 1e-15);
        // zero velocity and acceleration at both ends (finite differences)
        let h = 1e-4;
        assert!(min_jerk(h) < 1e-10);
        assert!(1.0 - min_jerk(1.0 - h) < 1e-10);
        // peak velocity 15/8 at u = ½
        let v = (min_jerk(0.5 + h) - min_jerk(0.5 - h)) / (2.0 * h);
        assert_relative_eq!(v, 1.875, epsilon = 1e-6);
    }

    #[test]
    fn sampling_and_phases() {
        let p = PathParams::default();
        let times = p.sample_times(1.6, 0.01);
        assert_eq!(times.len(), 261);
        assert_relative_eq!(times[260], 2.6, epsilon = 1e-12);
        assert_eq!(p.sigma_at(0.3, 1.6), 0.0);
        assert_relative_eq!(p.sigma_at(0.5 + 0.8, 1.6), 0.5, epsilon = 1e-15);
        assert_relative_eq!(p.sigma_at(2.2, 1.6), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn argument_validation() {
        let planner = Planner::default();
        assert_eq!(
            planner.joint_trajectory(1.1, 2.0, 0.01).err(),
            Some(PathError::InvalidShape(1.1))
        );
        assert_eq!(
            planner.joint_trajectory(0.5, 1.0, 0.01).err(),
            Some(PathError::InvalidDuration(1.0))
        );
        assert_eq!(
            planner.joint_trajectory(0.5, 2.0, 0.0).err(),
            Some(PathError::InvalidSamplePeriod(0.0))
        );
        assert!(planner.joint_trajectory(f64::NAN, 2.0, 0.01).is_err());
    }
}
