//! Kinematic model of the right arm of the pneumatic child humanoid Affetto
//! (6 revolute joints): parameters, joint frames, hand position and the
//! analytic position Jacobian.
//!
//! # Conventions and units
//!
//! * SI units throughout: metres, radians, kilograms, seconds, newtons.
//! * Base frame `B`: x forward, y to the robot's left, z up. The right arm
//!   therefore extends towards −y. Gravity is `g = (0, 0, −9.81) m/s²`.
//! * Joints are numbered 1…6 in the docs (indices 0…5 in code), in chain
//!   order: shoulder_elevation, shoulder_abduction, shoulder_flexion,
//!   elbow_rotation, elbow_flexion, wrist_supination.
//! * Link `i` is the body moved by joint `i`; link 0 is the base. Each joint
//!   is a fixed translation `tᵢ` expressed in the frame of link `i−1`,
//!   followed by a rotation by `qᵢ` about the unit axis `aᵢ` (expressed in the
//!   same frame, unchanged by the rotation). The frame of link `i` has its
//!   origin on the joint axis.
//!
//! # Equations
//!
//! With `R₀ = I`, `o₀ = 0` (the base frame) and Rodrigues' formula
//! `Rot(a, q) = cos q·I + sin q·[a]× + (1 − cos q)·a aᵀ`:
//!
//! ```text
//! oᵢ = oᵢ₋₁ + Rᵢ₋₁ tᵢ            joint i origin (base frame)
//! zᵢ = Rᵢ₋₁ aᵢ                    joint i axis  (base frame)
//! Rᵢ = Rᵢ₋₁ Rot(aᵢ, qᵢ)           orientation of link i
//! p  = o₆ + R₆ p_hand             hand point (the tracked end effector)
//! J[:, i] = zᵢ × (p − oᵢ)         3×6 position Jacobian, ∂p/∂qᵢ
//! ```
//!
//! # Parameters and the changes made to the brief
//!
//! [`ChainParams::default`] holds the brief's table (translations, masses,
//! COM offsets, uniform-rod inertias `m L²/12` about the two axes
//! perpendicular to the rod and `10⁻⁶·m` about it, armature, limits, rest
//! pose) with **one deliberate change: the signs of the joint axes**. The
//! brief lists the axes as `x, x, y, z, y, z`. With y pointing to the
//! robot's *left* and the right arm on −y, positive rotations about `+x` and
//! `+y` would make positive `q` mean shoulder *depression*, *adduction* into
//! the torso, shoulder *extension* (arm backwards) and elbow
//! *hyper-extension*. Then the rest pose `[0.1, 0.2, 0.4, 0, 1.0, 0]` puts the
//! hand about 0.27 m *behind* the robot, and the asymmetric limits (e.g.
//! `j3 ∈ [−1.2, 1.6]`, `j5 ∈ [0, 2.2]`) contradict human-like ranges
//! (large forward flexion, elbow that only bends forward). The requested hand
//! paths in front of the robot (x ≈ 0.18 m, elbow bent) are then not
//! reachable in a comfortable posture. Using the axes
//! `−x, −x, −y, +z, −y, +z` makes every positive angle the anatomical
//! direction named by the joint (elevation raises the shoulder, abduction
//! moves the arm away from the body, flexion moves the arm / forearm
//! forward) and puts the rest-pose hand in front of the chest. All numbers in
//! the table are otherwise unchanged. The link-3 rod (0.16 m) reaches past
//! joint 4 (0.10 m below joint 3): it is kept as given, read as an outer
//! upper-arm shell around the inner elbow-rotation part; the overlap is on the
//! joint-4 axis, so no geometric inconsistency arises.

// Index loops mirror the equations in the module doc.
#![allow(clippy::needless_range_loop)]

use core::fmt;

use nalgebra::{Matrix3, Matrix3x6, Vector3};

/// Number of joints of the chain.
pub const NJ: usize = 6;

/// Standard gravity magnitude used by the default parameters, m/s².
pub const STANDARD_GRAVITY_MPS2: f64 = 9.81;

/// All physical parameters of the arm. Every field is public so that other
/// code can change them; [`Chain::new`] validates them.
///
/// Index `i` (0…5) of each array refers to joint `i+1` / link `i+1`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainParams {
    /// Affetto's joint names, in chain order.
    pub joint_names: [&'static str; NJ],
    /// Fixed translation `tᵢ` before joint `i`, in the parent link's frame, m.
    pub translations_m: [Vector3<f64>; NJ],
    /// Joint axis `aᵢ` in the parent link's frame (normalised by
    /// [`Chain::new`]); positive `qᵢ` rotates right-handedly about it.
    pub axes: [Vector3<f64>; NJ],
    /// Mass of link `i` (the body after joint `i`), kg.
    pub link_mass_kg: [f64; NJ],
    /// Centre of mass of link `i` in its own frame, m.
    pub link_com_m: [Vector3<f64>; NJ],
    /// Rotational inertia of link `i` about its COM, in its own frame
    /// (symmetric, positive definite), kg·m².
    pub link_inertia_kgm2: [Matrix3<f64>; NJ],
    /// Hand point (tracked end effector) in the frame of link 6, m.
    pub hand_point_m: Vector3<f64>,
    /// Per-joint armature (reflected actuator inertia), added to the
    /// diagonal of the mass matrix as in MuJoCo, kg·m².
    pub armature_kgm2: [f64; NJ],
    /// Lower joint limits, rad.
    pub lower_limit_rad: [f64; NJ],
    /// Upper joint limits, rad.
    pub upper_limit_rad: [f64; NJ],
    /// Rest pose (also the IK null-space attractor), rad.
    pub rest_pose_rad: [f64; NJ],
    /// Gravity acceleration in the base frame, m/s².
    pub gravity_mps2: Vector3<f64>,
}

/// Inertia about the COM of a uniform thin rod of mass `mass_kg` and length
/// `length_m` lying along local axis `axis` (0 = x, 1 = y, 2 = z), kg·m²:
/// `m L²/12` about the two perpendicular axes and `10⁻⁶·m` (numerically
/// small but positive) about the rod axis.
///
/// An `axis` above 2 is treated as z.
pub fn rod_inertia(mass_kg: f64, length_m: f64, axis: usize) -> Matrix3<f64> {
    let perp = mass_kg * length_m * length_m / 12.0;
    let along = 1e-6 * mass_kg;
    let mut d = Vector3::new(perp, perp, perp);
    d[axis.min(2)] = along;
    Matrix3::from_diagonal(&d)
}

/// Isotropic ("small box") inertia `value` kg·m² about each axis.
pub fn isotropic_inertia(value_kgm2: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal_element(value_kgm2)
}

impl Default for ChainParams {
    /// The brief's Affetto right-arm parameters (with the axis signs
    /// explained in the module doc).
    fn default() -> Self {
        let v = Vector3::new;
        Self {
            joint_names: [
                "shoulder_elevation",
                "shoulder_abduction",
                "shoulder_flexion",
                "elbow_rotation",
                "elbow_flexion",
                "wrist_supination",
            ],
            translations_m: [
                v(0.0, 0.0, 0.0),
                v(0.0, -0.08, 0.0),
                v(0.0, 0.0, 0.0),
                v(0.0, 0.0, -0.10),
                v(0.0, 0.0, -0.06),
                v(0.0, 0.0, -0.14),
            ],
            axes: [
                v(-1.0, 0.0, 0.0),
                v(-1.0, 0.0, 0.0),
                v(0.0, -1.0, 0.0),
                v(0.0, 0.0, 1.0),
                v(0.0, -1.0, 0.0),
                v(0.0, 0.0, 1.0),
            ],
            link_mass_kg: [0.20, 0.10, 0.40, 0.10, 0.30, 0.15],
            link_com_m: [
                v(0.0, -0.04, 0.0),
                v(0.0, 0.0, 0.0),
                v(0.0, 0.0, -0.08),
                v(0.0, 0.0, -0.03),
                v(0.0, 0.0, -0.07),
                v(0.015, 0.0, -0.04),
            ],
            link_inertia_kgm2: [
                rod_inertia(0.20, 0.08, 1),
                isotropic_inertia(2e-5),
                rod_inertia(0.40, 0.16, 2),
                rod_inertia(0.10, 0.06, 2),
                rod_inertia(0.30, 0.14, 2),
                isotropic_inertia(1e-4),
            ],
            hand_point_m: v(0.03, 0.0, -0.07),
            armature_kgm2: [0.004, 0.004, 0.003, 0.002, 0.002, 0.001],
            lower_limit_rad: [-0.2, -0.3, -1.2, -1.0, 0.0, -1.2],
            upper_limit_rad: [0.6, 1.2, 1.6, 1.0, 2.2, 1.2],
            rest_pose_rad: [0.1, 0.2, 0.4, 0.0, 1.0, 0.0],
            gravity_mps2: v(0.0, 0.0, -STANDARD_GRAVITY_MPS2),
        }
    }
}

/// Why a [`ChainParams`] was rejected by [`ChainParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub enum ParamError {
    /// A number is NaN or infinite (field name, joint index 0…5 or 6 for
    /// the hand point / gravity).
    NonFinite(&'static str, usize),
    /// The joint axis has (near) zero length.
    ZeroAxis(usize),
    /// Link mass is not strictly positive.
    NonPositiveMass(usize),
    /// Link inertia is not symmetric positive definite or violates the
    /// triangle inequality of principal moments.
    BadInertia(usize),
    /// Armature is negative.
    NegativeArmature(usize),
    /// Lower limit is not below the upper limit.
    BadLimits(usize),
    /// The rest pose lies outside the joint limits.
    RestOutsideLimits(usize),
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(field, i) => write!(f, "non-finite value in {field}[{i}]"),
            Self::ZeroAxis(i) => write!(f, "joint {} axis has zero length", i + 1),
            Self::NonPositiveMass(i) => write!(f, "link {} mass must be > 0", i + 1),
            Self::BadInertia(i) => write!(f, "link {} inertia is not physical", i + 1),
            Self::NegativeArmature(i) => write!(f, "joint {} armature is negative", i + 1),
            Self::BadLimits(i) => write!(f, "joint {} lower limit >= upper limit", i + 1),
            Self::RestOutsideLimits(i) => write!(f, "joint {} rest pose outside limits", i + 1),
        }
    }
}

impl std::error::Error for ParamError {}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl ChainParams {
    /// Checks that the parameters describe a physical chain: finite numbers,
    /// non-zero axes, positive masses, symmetric positive-definite inertias
    /// satisfying the principal-moment triangle inequality, non-negative
    /// armature, `lower < upper` and rest pose within limits. These
    /// guarantee a symmetric positive-definite mass matrix.
    pub fn validate(&self) -> Result<(), ParamError> {
        for i in 0..NJ {
            if !finite3(&self.translations_m[i]) {
                return Err(ParamError::NonFinite("translations_m", i));
            }
            if !finite3(&self.axes[i]) {
                return Err(ParamError::NonFinite("axes", i));
            }
            if !finite3(&self.link_com_m[i]) {
                return Err(ParamError::NonFinite("link_com_m", i));
            }
            if !self.link_inertia_kgm2[i].iter().all(|x| x.is_finite()) {
                return Err(ParamError::NonFinite("link_inertia_kgm2", i));
            }
            let scalars = [
                self.link_mass_kg[i],
                self.armature_kgm2[i],
                self.lower_limit_rad[i],
                self.upper_limit_rad[i],
                self.rest_pose_rad[i],
            ];
            if !scalars.iter().all(|x| x.is_finite()) {
                return Err(ParamError::NonFinite("scalar joint parameters", i));
            }
            if self.axes[i].norm() < 1e-12 {
                return Err(ParamError::ZeroAxis(i));
            }
            if self.link_mass_kg[i] <= 0.0 {
                return Err(ParamError::NonPositiveMass(i));
            }
            let inertia = &self.link_inertia_kgm2[i];
            let asym = (inertia - inertia.transpose()).abs().max();
            let eig = inertia.symmetric_eigenvalues();
            let (a, b, c) = (eig[0], eig[1], eig[2]);
            let tol = 1e-12 * (a.abs() + b.abs() + c.abs());
            if asym > tol
                || eig.min() <= 0.0
                || a > b + c + tol
                || b > a + c + tol
                || c > a + b + tol
            {
                return Err(ParamError::BadInertia(i));
            }
            if self.armature_kgm2[i] < 0.0 {
                return Err(ParamError::NegativeArmature(i));
            }
            if self.lower_limit_rad[i] >= self.upper_limit_rad[i] {
                return Err(ParamError::BadLimits(i));
            }
            let rest = self.rest_pose_rad[i];
            if rest < self.lower_limit_rad[i] || rest > self.upper_limit_rad[i] {
                return Err(ParamError::RestOutsideLimits(i));
            }
        }
        if !finite3(&self.hand_point_m) {
            return Err(ParamError::NonFinite("hand_point_m", NJ));
        }
        if !finite3(&self.gravity_mps2) {
            return Err(ParamError::NonFinite("gravity_mps2", NJ));
        }
        Ok(())
    }
}

/// Poses of all joint frames for one joint configuration, in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames {
    /// Orientation `Rᵢ` of link `i` (after joint `i` rotated).
    pub rotation: [Matrix3<f64>; NJ],
    /// Origin `oᵢ` of joint `i` / link `i` frame, m.
    pub origin: [Vector3<f64>; NJ],
    /// Unit axis `zᵢ` of joint `i`.
    pub axis: [Vector3<f64>; NJ],
    /// Hand point `p`, m.
    pub hand: Vector3<f64>,
}

/// A validated chain, ready for fast kinematics and dynamics queries.
///
/// All query methods work on stack-allocated fixed-size types and never
/// allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    pub(crate) params: ChainParams,
    /// Unit joint axes in the parent frames.
    pub(crate) unit_axes: [Vector3<f64>; NJ],
    /// `aᵢ aᵢᵀ` for Rodrigues' formula.
    pub(crate) axis_outer: [Matrix3<f64>; NJ],
    /// `[aᵢ]×` for Rodrigues' formula.
    pub(crate) axis_cross: [Matrix3<f64>; NJ],
}

/// Rodrigues rotation from precomputed `a aᵀ` and `[a]×`.
#[inline(always)]
pub(crate) fn rodrigues(outer: &Matrix3<f64>, cross: &Matrix3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    Matrix3::from_diagonal_element(c) + cross * s + outer * (1.0 - c)
}

impl Default for Chain {
    /// Chain built from [`ChainParams::default`] (which always validates).
    fn default() -> Self {
        Self::from_params_unchecked(ChainParams::default())
    }
}

impl Chain {
    /// Validates `params` and precomputes the per-joint constants.
    pub fn new(params: ChainParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self::from_params_unchecked(params))
    }

    fn from_params_unchecked(params: ChainParams) -> Self {
        let mut unit_axes = [Vector3::zeros(); NJ];
        let mut axis_outer = [Matrix3::zeros(); NJ];
        let mut axis_cross = [Matrix3::zeros(); NJ];
        for i in 0..NJ {
            let a = params.axes[i] / params.axes[i].norm();
            unit_axes[i] = a;
            axis_outer[i] = a * a.transpose();
            axis_cross[i] = a.cross_matrix();
        }
        Self {
            params,
            unit_axes,
            axis_outer,
            axis_cross,
        }
    }

    /// The parameters this chain was built from.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    /// Unit joint axis `aᵢ` in the parent link's frame.
    pub fn unit_axis(&self, i: usize) -> Vector3<f64> {
        self.unit_axes[i]
    }

    /// Poses of all joint frames and the hand point for configuration `q`
    /// (rad). Does not allocate.
    pub fn frames(&self, q: &[f64; NJ]) -> Frames {
        let p = &self.params;
        let mut rotation = [Matrix3::identity(); NJ];
        let mut origin = [Vector3::zeros(); NJ];
        let mut axis = [Vector3::zeros(); NJ];
        let mut r_prev = Matrix3::identity();
        let mut o_prev = Vector3::zeros();
        for i in 0..NJ {
            let o = o_prev + r_prev * p.translations_m[i];
            axis[i] = r_prev * self.unit_axes[i];
            let r = r_prev * rodrigues(&self.axis_outer[i], &self.axis_cross[i], q[i]);
            origin[i] = o;
            rotation[i] = r;
            r_prev = r;
            o_prev = o;
        }
        let hand = o_prev + r_prev * p.hand_point_m;
        Frames {
            rotation,
            origin,
            axis,
            hand,
        }
    }

    /// Hand position `p(q)` in the base frame, m. Does not allocate.
    pub fn forward(&self, q: &[f64; NJ]) -> Vector3<f64> {
        let p = &self.params;
        let mut r = Matrix3::identity();
        let mut o = Vector3::zeros();
        for i in 0..NJ {
            o += r * p.translations_m[i];
            r *= rodrigues(&self.axis_outer[i], &self.axis_cross[i], q[i]);
        }
        o + r * p.hand_point_m
    }

    /// Analytic 3×6 position Jacobian `∂p/∂q` (m/rad), column `i` =
    /// `zᵢ × (p − oᵢ)`. Does not allocate.
    pub fn jacobian(&self, q: &[f64; NJ]) -> Matrix3x6<f64> {
        self.forward_and_jacobian(q).1
    }

    /// Hand position and Jacobian from a single kinematic pass.
    pub fn forward_and_jacobian(&self, q: &[f64; NJ]) -> (Vector3<f64>, Matrix3x6<f64>) {
        let f = self.frames(q);
        let mut j = Matrix3x6::zeros();
        for i in 0..NJ {
            j.set_column(i, &f.axis[i].cross(&(f.hand - f.origin[i])));
        }
        (f.hand, j)
    }

    /// `q` clamped component-wise to the joint limits.
    pub fn clamp_to_limits(&self, q: &[f64; NJ]) -> [f64; NJ] {
        let mut out = *q;
        for (i, v) in out.iter_mut().enumerate() {
            *v = v.clamp(
                self.params.lower_limit_rad[i],
                self.params.upper_limit_rad[i],
            );
        }
        out
    }

    /// Whether every joint of `q` lies within its limits, widened by `tol_rad`.
    pub fn within_limits(&self, q: &[f64; NJ], tol_rad: f64) -> bool {
        (0..NJ).all(|i| {
            q[i] >= self.params.lower_limit_rad[i] - tol_rad
                && q[i] <= self.params.upper_limit_rad[i] + tol_rad
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn default_params_validate() {
        assert_eq!(ChainParams::default().validate(), Ok(()));
    }

    #[test]
    fn validation_rejects_bad_params() {
        let mut p = ChainParams::default();
        p.link_mass_kg[2] = 0.0;
        assert_eq!(Chain::new(p).err(), Some(ParamError::NonPositiveMass(2)));
        let mut p = ChainParams::default();
        p.link_inertia_kgm2[4] = Matrix3::from_diagonal(&Vector3::new(1.0, 0.1, 0.1));
        assert_eq!(p.validate(), Err(ParamError::BadInertia(4)));
        let mut p = ChainParams::default();
        p.rest_pose_rad[4] = -0.1;
        assert_eq!(p.validate(), Err(ParamError::RestOutsideLimits(4)));
        let mut p = ChainParams::default();
        p.axes[1] = Vector3::zeros();
        assert_eq!(p.validate(), Err(ParamError::ZeroAxis(1)));
    }

    #[test]
    fn rod_inertia_values() {
        let i = rod_inertia(0.4, 0.16, 2);
        assert_relative_eq!(i[(0, 0)], 0.4 * 0.16 * 0.16 / 12.0, max_relative = 1e-15);
        assert_relative_eq!(i[(1, 1)], 0.4 * 0.16 * 0.16 / 12.0, max_relative = 1e-15);
        assert_relative_eq!(i[(2, 2)], 0.4e-6, max_relative = 1e-15);
        assert_eq!(i[(0, 1)], 0.0);
    }

    #[test]
    fn zero_pose_hangs_straight_down() {
        // Sum of translations plus the hand point.
        let chain = Chain::default();
        let p = chain.forward(&[0.0; NJ]);
        assert_relative_eq!(p, Vector3::new(0.03, -0.08, -0.37), epsilon = 1e-15);
    }

    #[test]
    fn elbow_flexion_quarter_turn_points_forearm_forward() {
        // Joint 5 origin is at (0, -0.08, -0.16); the distal offset
        // (0.03, 0, -0.21) rotated by +90° about -y becomes (0.21, 0, 0.03).
        let chain = Chain::default();
        let mut q = [0.0; NJ];
        q[4] = core::f64::consts::FRAC_PI_2;
        let p = chain.forward(&q);
        assert_relative_eq!(p, Vector3::new(0.21, -0.08, -0.13), epsilon = 1e-14);
    }

    #[test]
    fn positive_angles_are_anatomical() {
        let chain = Chain::default();
        let p0 = chain.forward(&[0.0; NJ]);
        let mut q = [0.0; NJ];
        q[0] = 0.3; // elevation raises the hand
        assert!(chain.forward(&q).z > p0.z);
        let mut q = [0.0; NJ];
        q[1] = 0.3; // abduction moves the right hand away from the body (−y)
        assert!(chain.forward(&q).y < p0.y - 0.05);
        let mut q = [0.0; NJ];
        q[2] = 0.3; // shoulder flexion moves the hand forward
        assert!(chain.forward(&q).x > p0.x + 0.05);
    }

    #[test]
    fn rest_pose_hand_is_in_front() {
        let chain = Chain::default();
        let p = chain.forward(&chain.params().rest_pose_rad);
        assert!(p.x > 0.15, "rest hand {p:?}");
    }

    #[test]
    fn literal_table_axes_would_put_rest_hand_behind_the_robot() {
        // Justification of the axis-sign change documented above: with the
        // brief's literal axes (+x, +x, +y, +z, +y, +z) the rest pose reaches
        // backwards and the shoulder flexion / elbow flexion point the arm
        // behind the body.
        let mut p = ChainParams::default();
        for (axis, literal) in p.axes.iter_mut().zip([0usize, 0, 1, 2, 1, 2]) {
            *axis = Vector3::zeros();
            axis[literal] = 1.0;
        }
        let literal = Chain::new(p).expect("valid");
        let hand = literal.forward(&literal.params().rest_pose_rad);
        assert!(hand.x < -0.2, "literal-axes rest hand {hand:?}");
        let hand = Chain::default().forward(&ChainParams::default().rest_pose_rad);
        assert!(hand.x > 0.2, "rest hand {hand:?}");
    }

    #[test]
    fn frames_consistent_with_forward_and_rotations_orthonormal() {
        let chain = Chain::default();
        let q = [0.3, -0.2, 0.7, 0.5, 1.1, -0.4];
        let f = chain.frames(&q);
        assert_relative_eq!(f.hand, chain.forward(&q), epsilon = 1e-15);
        for r in &f.rotation {
            assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
            assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
        }
        // Joint 2 sits 0.08 m from joint 1 (clavicle length).
        assert_relative_eq!((f.origin[1] - f.origin[0]).norm(), 0.08, epsilon = 1e-15);
        // Axis of joint i+1 expressed with link i's rotation.
        for i in 1..NJ {
            assert_relative_eq!(
                f.axis[i],
                f.rotation[i - 1] * chain.unit_axis(i),
                epsilon = 1e-15
            );
        }
    }

    #[test]
    fn clamp_and_limits() {
        let chain = Chain::default();
        let q = chain.clamp_to_limits(&[5.0, -5.0, 0.0, 0.0, -1.0, 3.0]);
        assert_eq!(q, [0.6, -0.3, 0.0, 0.0, 0.0, 1.2]);
        assert!(chain.within_limits(&q, 0.0));
        assert!(!chain.within_limits(&[0.0, 0.0, 0.0, 0.0, -0.01, 0.0], 0.0));
    }
}
