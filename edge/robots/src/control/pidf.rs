//! Affetto's PIDF pressure controller, per joint, at each control tick `k`
//! (period Δ, default 1/30 s; the law itself works per tick).
//!
//! # Law
//!
//! With the desired angle `q̃` and the measured angle `q` in % of the joint
//! range, and the chamber pressures `p_a`, `p_b` in kPa:
//!
//! ```text
//! q̇_k  = q_k − q_{k−1}                       (% per tick)
//! Σ_k  = Σ_{k−1} + (q̃_k − q_k)               (% · tick; see anti-windup)
//! e    = k_P (q̃ − q) + k_D (q̃̇ − q̇) + k_I Σ_k    (kPa)
//! d    = k_F (p_a − p_b)                       (kPa)
//! a    = clip(stiff + e − d + u_ffwd/2, 0, 600)   (kPa)
//! b    = clip(stiff − e + d − u_ffwd/2, 0, 600)   (kPa)
//! u_fb = (a − b) − u_ffwd                      (kPa)
//! ```
//!
//! `q̃̇` is given by the caller in % per tick; `u_ffwd` is a desired pressure
//! difference `p_a − p_b` in kPa, so `u_fb + u_ffwd = a − b` is the difference
//! actually commanded.
//!
//! Gain units: `k_P` kPa/%, `k_D` kPa/(%/tick), `k_I` kPa/(%·tick), `k_F`
//! kPa/kPa, `stiff` and `i_limit` kPa.
//!
//! # Anti-windup
//!
//! * Conditional integration: the tick's increment `q̃ − q` is dropped
//!   (Σ_k = Σ_{k−1}) when, with it, a command would clip in the direction
//!   that the increment pushes: `k_I (q̃ − q) > 0` pushes `a` up and `b`
//!   down, so `a > 600` or `b < 0` blocks it; `k_I (q̃ − q) < 0` is blocked
//!   by `a < 0` or `b > 600`. The commands are then computed with Σ_{k−1}.
//! * Clamp: Σ is kept so that `|k_I Σ| ≤ i_limit` (default 200 kPa).
//!
//! # Numerical safety
//!
//! Every intermediate term is saturated to ±10¹² kPa (NaN → 0) before it is
//! summed, so that huge gains or inputs never produce NaN or ∞, and the
//! commands are always finite and within `[0, 600]` kPa.

use crate::control::FeedbackController;
use crate::plant::affetto::common::{invalid, Error, N_CHAMBERS, N_JOINTS};
use crate::plant::affetto::AffettoModel;
use crate::plant::Sensed;
use serde::{Deserialize, Serialize};

/// Upper bound of a valve command (kPa).
pub const COMMAND_MAX_KPA: f64 = 600.0;

/// Saturation level of intermediate terms (kPa, or % · tick for Σ).
const BIG: f64 = 1e12;

fn sat(x: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(-BIG, BIG)
    }
}

/// PIDF gains per joint (index 0–5 = joints 1–6). Deserialisable from a
/// config (e.g. TOML); unknown fields are rejected, missing fields take the
/// defaults.
///
/// The defaults are those of the `flow` plant model: affctrllib's PIDF
/// defaults ([`PidfGains::affctrllib`]), changed where a measurement on that
/// model said so (shape #50, PIDF alone; measured before the model's stick
/// band and regulator play were narrowed in review, `docs/plant.md`):
///
/// | gain | affctrllib | default | why |
/// |---|---|---|---|
/// | k_P | 1.5 | 3 | with seals at 5 % of full force, 1.5 leaves the shoulder in stick-slip: stuck 6–8 % off for seconds, MSE 21–23 %² at T = 26.6 s; 3: 7.6–8.9 %² |
/// | k_D | 0.02 per %/s | 0.6 per %/tick | the same gain: affctrllib differentiates per second, this law per tick (× 30 at 30 Hz) |
/// | k_I | 0.001 | 0.05 | at 0.001 the shoulder and elbow sag 24–53 % under gravity, and the integrator needs ~100 s to hold the arm |
/// | k_F | 1 (no `press_gain`: d = p_a − p_b) | 0.25 | at 1 the shoulder and elbow oscillate through the filtered pressure loop (second difference of q 2.5× the noise's) |
/// | stiff | 400 | 400 | |
///
/// [`PidfGains::smooth`] are the gains tuned on the `smooth` plant model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidfGains {
    /// Proportional gain `k_P` (kPa per %). Default 3.
    pub kp: [f64; N_JOINTS],
    /// Derivative gain `k_D` (kPa per % per tick). Default 0.6.
    pub kd: [f64; N_JOINTS],
    /// Integral gain `k_I` (kPa per % · tick). Default 0.05.
    pub ki: [f64; N_JOINTS],
    /// Pressure-difference feedback gain `k_F` (kPa per kPa). Default 0.25.
    pub kf: [f64; N_JOINTS],
    /// Stiffness (common-mode) pressure `stiff` (kPa). Default 400.
    pub stiff_kpa: [f64; N_JOINTS],
    /// Bound on the integral term `|k_I Σ|` (kPa, ≥ 0). Default 200.
    pub i_limit_kpa: [f64; N_JOINTS],
}

impl Default for PidfGains {
    fn default() -> Self {
        Self::uniform(3.0, 0.6, 0.05, 0.25, 400.0)
    }
}

impl PidfGains {
    /// affctrllib's PIDF defaults (`apps/config/config_example.toml`: kP
    /// 1.5, kD 0.02 per %/s, kI 0.001, stiff 400 on every joint, no
    /// `press_gain` so k_F = 1), in this law's per-tick units.
    #[must_use]
    pub fn affctrllib() -> Self {
        Self::uniform(1.5, 0.6, 0.001, 1.0, 400.0)
    }

    /// The gains tuned on the `smooth` plant model: k_P 3, k_D 0.4,
    /// k_I 0.05, k_F 0.25, stiff 300 (its heavy viscous friction keeps them
    /// stable there).
    #[must_use]
    pub fn smooth() -> Self {
        Self::uniform(3.0, 0.4, 0.05, 0.25, 300.0)
    }

    /// The same gains on every joint, `|k_I Σ|` bounded by 200 kPa.
    #[must_use]
    pub fn uniform(kp: f64, kd: f64, ki: f64, kf: f64, stiff_kpa: f64) -> Self {
        Self {
            kp: [kp; N_JOINTS],
            kd: [kd; N_JOINTS],
            ki: [ki; N_JOINTS],
            kf: [kf; N_JOINTS],
            stiff_kpa: [stiff_kpa; N_JOINTS],
            i_limit_kpa: [200.0; N_JOINTS],
        }
    }

    /// The gains a plant model runs with by default: `flow`
    /// [`PidfGains::default`], `smooth` [`PidfGains::smooth`].
    #[must_use]
    pub fn of_model(model: AffettoModel) -> Self {
        match model {
            AffettoModel::Flow => Self::default(),
            AffettoModel::Smooth => Self::smooth(),
        }
    }

    /// Check that every gain is finite and every `i_limit_kpa` is ≥ 0.
    /// (Negative gains are allowed.)
    pub fn validate(&self) -> Result<(), Error> {
        let all_finite = |v: &[f64; N_JOINTS]| v.iter().all(|x| x.is_finite());
        if !all_finite(&self.kp) {
            return Err(invalid("kp", "must be finite"));
        }
        if !all_finite(&self.kd) {
            return Err(invalid("kd", "must be finite"));
        }
        if !all_finite(&self.ki) {
            return Err(invalid("ki", "must be finite"));
        }
        if !all_finite(&self.kf) {
            return Err(invalid("kf", "must be finite"));
        }
        if !all_finite(&self.stiff_kpa) {
            return Err(invalid("stiff_kpa", "must be finite"));
        }
        if !self.i_limit_kpa.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(invalid("i_limit_kpa", "must be finite and >= 0"));
        }
        Ok(())
    }
}

/// Inputs of one control tick. Angles in % of range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidfInput {
    /// Desired angles `q̃` (%).
    pub q_des_pct: [f64; N_JOINTS],
    /// Desired velocities `q̃̇` (% per tick).
    pub qd_des_pct_per_tick: [f64; N_JOINTS],
    /// Measured angles `q` (%).
    pub q_pct: [f64; N_JOINTS],
    /// Measured chamber pressures (kPa, `[a₁, b₁, …, a₆, b₆]`).
    pub pressures_kpa: [f64; N_CHAMBERS],
    /// Feed-forward pressure difference `u_ffwd` per joint (kPa).
    pub u_ffwd_kpa: [f64; N_JOINTS],
}

/// Outputs of one control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidfOutput {
    /// Valve commands (kPa, `[a₁, b₁, …]`), each within `[0, 600]`.
    pub commands_kpa: [f64; N_CHAMBERS],
    /// Effective feedback difference `u_fb = (a − b) − u_ffwd` per joint
    /// after clipping (kPa).
    pub u_fb_kpa: [f64; N_JOINTS],
    /// Per joint: whether `a` or `b` was clipped.
    pub clipped_joints: [bool; N_JOINTS],
    /// Whether any command was clipped.
    pub any_clipped: bool,
}

/// The PIDF controller for the 6 joints.
#[derive(Debug, Clone)]
pub struct Pidf {
    gains: PidfGains,
    q_prev_pct: [f64; N_JOINTS],
    /// Σ (q̃ − q), % · tick.
    sum: [f64; N_JOINTS],
}

impl Pidf {
    /// A controller with `gains`, reset at the measured angles `q_now_pct`
    /// (%); see [`reset`](Self::reset).
    pub fn new(gains: PidfGains, q_now_pct: &[f64; N_JOINTS]) -> Result<Self, Error> {
        gains.validate()?;
        let mut c = Self {
            gains,
            q_prev_pct: [0.0; N_JOINTS],
            sum: [0.0; N_JOINTS],
        };
        c.reset(q_now_pct);
        Ok(c)
    }

    /// The gains in use.
    pub fn gains(&self) -> &PidfGains {
        &self.gains
    }

    /// Replace the gains (state kept; the integral is re-clamped to the new
    /// `i_limit` at the next tick).
    pub fn set_gains(&mut self, gains: PidfGains) -> Result<(), Error> {
        gains.validate()?;
        self.gains = gains;
        Ok(())
    }

    /// Clear the state: Σ = 0 and `q_{k−1} = q_now_pct` (%), so the first
    /// tick's `q̇ = q₁ − q_now` is 0 when it sees the reset position.
    pub fn reset(&mut self, q_now_pct: &[f64; N_JOINTS]) {
        self.q_prev_pct = *q_now_pct;
        self.sum = [0.0; N_JOINTS];
    }

    /// The integrator's sum Σ (q̃ − q) per joint, % · tick.
    #[must_use]
    pub fn integral_sum(&self) -> [f64; N_JOINTS] {
        self.sum
    }

    /// Sets the integrator's sum Σ per joint (% · tick; clamped to
    /// `i_limit` at the next tick as any sum is).
    pub fn set_integral_sum(&mut self, sum: [f64; N_JOINTS]) {
        self.sum = sum;
    }

    /// The integral term `k_I Σ` per joint (kPa).
    pub fn integral_kpa(&self) -> [f64; N_JOINTS] {
        std::array::from_fn(|j| sat(self.gains.ki[j] * self.sum[j]))
    }

    /// One control tick. Does not allocate.
    pub fn step(&mut self, input: &PidfInput) -> PidfOutput {
        let g = &self.gains;
        let mut out = PidfOutput {
            commands_kpa: [0.0; N_CHAMBERS],
            u_fb_kpa: [0.0; N_JOINTS],
            clipped_joints: [false; N_JOINTS],
            any_clipped: false,
        };
        for j in 0..N_JOINTS {
            let q = input.q_pct[j];
            let err = sat(input.q_des_pct[j] - q);
            let qd = sat(q - self.q_prev_pct[j]);
            let derr = sat(input.qd_des_pct_per_tick[j] - qd);
            let d = sat(g.kf[j] * sat(input.pressures_kpa[2 * j] - input.pressures_kpa[2 * j + 1]));
            let ffwd_half = 0.5 * sat(input.u_ffwd_kpa[j]);
            let pd = sat(g.kp[j] * err) + sat(g.kd[j] * derr);
            let stiff = sat(g.stiff_kpa[j]);

            let clamp_sum = |s: f64| -> f64 {
                let ki = g.ki[j];
                if ki == 0.0 {
                    return sat(s);
                }
                let bound = sat(g.i_limit_kpa[j] / ki.abs());
                sat(s).clamp(-bound, bound)
            };
            let raw = |s: f64| -> (f64, f64) {
                let e = pd + sat(g.ki[j] * s);
                (stiff + e - d + ffwd_half, stiff - e + d - ffwd_half)
            };

            let old = clamp_sum(self.sum[j]);
            let new = clamp_sum(self.sum[j] + err);
            let (mut a_raw, mut b_raw) = raw(new);
            let push = g.ki[j] * err;
            let blocked = (push > 0.0 && (a_raw > COMMAND_MAX_KPA || b_raw < 0.0))
                || (push < 0.0 && (a_raw < 0.0 || b_raw > COMMAND_MAX_KPA));
            self.sum[j] = if blocked {
                (a_raw, b_raw) = raw(old);
                old
            } else {
                new
            };

            let a = a_raw.clamp(0.0, COMMAND_MAX_KPA);
            let b = b_raw.clamp(0.0, COMMAND_MAX_KPA);
            let clipped = a != a_raw || b != b_raw;
            out.commands_kpa[2 * j] = a;
            out.commands_kpa[2 * j + 1] = b;
            out.u_fb_kpa[j] = (a - b) - 2.0 * ffwd_half;
            out.clipped_joints[j] = clipped;
            out.any_clipped |= clipped;
            self.q_prev_pct[j] = q;
        }
        out
    }
}

/// [`Pidf`] as a [`FeedbackController`]: q̃ and q in % of range, the
/// reference velocity `q̃̇` in %/s (converted to % per tick with the control
/// period), the pressures from [`Sensed::pressure`], 12 valve commands out.
/// The first tick after [`FeedbackController::reset`] resets the PIDF at the
/// angles it sees (so its `q̇` starts at 0).
#[derive(Debug, Clone)]
pub struct PidfController {
    pidf: Pidf,
    period_s: f64,
    fresh: bool,
    input: PidfInput,
}

impl PidfController {
    /// A controller with `gains` ticking every `period_s` seconds.
    pub fn new(gains: PidfGains, period_s: f64) -> Result<Self, Error> {
        Ok(Self {
            pidf: Pidf::new(gains, &[0.0; N_JOINTS])?,
            period_s,
            fresh: true,
            input: PidfInput {
                q_des_pct: [0.0; N_JOINTS],
                qd_des_pct_per_tick: [0.0; N_JOINTS],
                q_pct: [0.0; N_JOINTS],
                pressures_kpa: [0.0; N_CHAMBERS],
                u_ffwd_kpa: [0.0; N_JOINTS],
            },
        })
    }

    /// The PIDF itself.
    #[must_use]
    pub fn pidf(&self) -> &Pidf {
        &self.pidf
    }

    /// The PIDF itself, to change its state (the station's start integrator).
    pub fn pidf_mut(&mut self) -> &mut Pidf {
        &mut self.pidf
    }
}

impl FeedbackController for PidfController {
    fn dof(&self) -> usize {
        N_JOINTS
    }

    fn actuators(&self) -> usize {
        N_CHAMBERS
    }

    fn reset(&mut self, _hold: &[f64]) {
        self.fresh = true;
    }

    fn command(
        &mut self,
        q_ref: &[f64],
        qd_ref: &[f64],
        sensed: &Sensed,
        u_ffwd: &[f64],
        u_fb: &mut [f64],
        out: &mut [f64],
    ) -> bool {
        let input = &mut self.input;
        input.q_des_pct.copy_from_slice(&q_ref[..N_JOINTS]);
        for (v, &r) in input.qd_des_pct_per_tick.iter_mut().zip(qd_ref) {
            *v = r * self.period_s;
        }
        input.q_pct.copy_from_slice(&sensed.q[..N_JOINTS]);
        input
            .pressures_kpa
            .copy_from_slice(&sensed.pressure[..N_CHAMBERS]);
        input.u_ffwd_kpa.copy_from_slice(&u_ffwd[..N_JOINTS]);
        if self.fresh {
            self.pidf.reset(&input.q_pct);
            self.fresh = false;
        }
        let o = self.pidf.step(input);
        out[..N_CHAMBERS].copy_from_slice(&o.commands_kpa);
        u_fb[..N_JOINTS].copy_from_slice(&o.u_fb_kpa);
        o.any_clipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use serde::de::value::{Error as DeError, MapDeserializer};

    fn input(q_des: f64, q: f64) -> PidfInput {
        PidfInput {
            q_des_pct: [q_des; N_JOINTS],
            qd_des_pct_per_tick: [0.0; N_JOINTS],
            q_pct: [q; N_JOINTS],
            pressures_kpa: [0.0; N_CHAMBERS],
            u_ffwd_kpa: [0.0; N_JOINTS],
        }
    }

    #[test]
    fn zero_error_gives_stiff_plus_minus_d() {
        let gains = PidfGains::smooth();
        let mut c = Pidf::new(gains, &[50.0; N_JOINTS]).expect("valid");
        let mut inp = input(50.0, 50.0);
        for j in 0..N_JOINTS {
            inp.pressures_kpa[2 * j] = 320.0 + 10.0 * j as f64;
            inp.pressures_kpa[2 * j + 1] = 260.0;
        }
        for _ in 0..5 {
            let out = c.step(&inp);
            for j in 0..N_JOINTS {
                let d = 0.25 * (inp.pressures_kpa[2 * j] - 260.0);
                assert_relative_eq!(out.commands_kpa[2 * j], 300.0 - d, epsilon = 1e-12);
                assert_relative_eq!(out.commands_kpa[2 * j + 1], 300.0 + d, epsilon = 1e-12);
                assert_relative_eq!(out.u_fb_kpa[j], -2.0 * d, epsilon = 1e-12);
            }
            assert!(!out.any_clipped);
        }
    }

    #[test]
    fn law_matches_hand_computation() {
        let gains = PidfGains::smooth();
        let mut c = Pidf::new(gains, &[40.0; N_JOINTS]).expect("valid");
        // Tick 1: q = 42 (q̇ = 2), q̃ = 50, q̃̇ = 1, p_a − p_b = 40, u_ffwd = 20.
        let mut inp = input(50.0, 42.0);
        inp.qd_des_pct_per_tick = [1.0; N_JOINTS];
        inp.pressures_kpa = [200.0, 160.0].repeat(N_JOINTS).try_into().expect("12");
        inp.u_ffwd_kpa = [20.0; N_JOINTS];
        let out = c.step(&inp);
        let e = 3.0 * 8.0 + 0.4 * (1.0 - 2.0) + 0.05 * 8.0;
        let d = 0.25 * 40.0;
        assert_relative_eq!(out.commands_kpa[0], 300.0 + e - d + 10.0, epsilon = 1e-12);
        assert_relative_eq!(out.commands_kpa[1], 300.0 - e + d - 10.0, epsilon = 1e-12);
        assert_relative_eq!(out.u_fb_kpa[0], 2.0 * (e - d), epsilon = 1e-12);
        // Tick 2: q = 45 (q̇ = 3), Σ = 8 + 5.
        inp.q_pct = [45.0; N_JOINTS];
        let out = c.step(&inp);
        let e = 3.0 * 5.0 + 0.4 * (1.0 - 3.0) + 0.05 * 13.0;
        assert_relative_eq!(out.commands_kpa[0], 300.0 + e - d + 10.0, epsilon = 1e-12);
        assert_relative_eq!(c.integral_kpa()[0], 0.05 * 13.0, epsilon = 1e-12);
    }

    #[test]
    fn anti_windup_blocks_integration_when_saturated() {
        let gains = PidfGains {
            kp: [20.0; N_JOINTS],
            ..PidfGains::smooth()
        };
        let mut c = Pidf::new(gains, &[0.0; N_JOINTS]).expect("valid");
        // Sustained +50 % error: a = 300 + 1000 → clipped at 600 every tick.
        for _ in 0..10_000 {
            let out = c.step(&input(50.0, 0.0));
            assert!(out.any_clipped);
            assert_eq!(out.commands_kpa[0], 600.0);
            assert_eq!(out.commands_kpa[1], 0.0);
            for i in c.integral_kpa() {
                assert!(i.abs() <= 200.0);
            }
        }
        // Conditional integration kept Σ at zero, so when the error vanishes
        // the commands are back at stiff ± d at once (no wound-up offset).
        assert_eq!(c.integral_kpa(), [0.0; N_JOINTS]);
        let out = c.step(&input(0.0, 0.0));
        assert_eq!(out.commands_kpa[0], 300.0);
        assert_eq!(out.commands_kpa[1], 300.0);
    }

    #[test]
    fn integral_is_clamped_to_i_limit() {
        // Small kp: no clipping, the integral grows 0.5 kPa/tick up to 200.
        let gains = PidfGains {
            kp: [1.0; N_JOINTS],
            ..PidfGains::smooth()
        };
        let mut c = Pidf::new(gains, &[40.0; N_JOINTS]).expect("valid");
        for k in 1..=1000 {
            let out = c.step(&input(50.0, 40.0));
            assert!(!out.any_clipped);
            let expect = (0.05 * 10.0 * k as f64).min(200.0);
            assert_relative_eq!(c.integral_kpa()[0], expect, epsilon = 1e-9);
        }
        // Error reversed: unwinds at once, one step per tick.
        c.step(&input(30.0, 40.0));
        assert_relative_eq!(c.integral_kpa()[0], 199.5, epsilon = 1e-9);
    }

    #[test]
    fn integration_allowed_when_clipping_opposes_the_error() {
        // Feed-forward drives a below 0 and b above 600; a small positive
        // error pushes the other way, so it keeps integrating.
        let mut c = Pidf::new(PidfGains::smooth(), &[50.0; N_JOINTS]).expect("valid");
        let mut inp = input(51.0, 50.0);
        inp.u_ffwd_kpa = [-1000.0; N_JOINTS];
        for _ in 0..10 {
            let out = c.step(&inp);
            assert!(out.any_clipped);
            assert_eq!(out.commands_kpa[0], 0.0);
            assert_eq!(out.commands_kpa[1], 600.0);
            assert_relative_eq!(out.u_fb_kpa[0], -600.0 + 1000.0, epsilon = 1e-12);
        }
        assert_relative_eq!(c.integral_kpa()[0], 0.05 * 10.0, epsilon = 1e-12);
    }

    #[test]
    fn gains_deserialise_and_reject_unknown_fields() {
        let ok = PidfGains::deserialize(MapDeserializer::<_, DeError>::new(
            vec![("kp", vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0])].into_iter(),
        ))
        .expect("known field");
        assert_eq!(ok.kp, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(ok.kd, PidfGains::default().kd);
        let bad = PidfGains::deserialize(MapDeserializer::<_, DeError>::new(
            vec![("k_p", vec![1.0; 6])].into_iter(),
        ));
        assert!(bad.is_err());
        let short = PidfGains::deserialize(MapDeserializer::<_, DeError>::new(
            vec![("kp", vec![1.0; 5])].into_iter(),
        ));
        assert!(short.is_err());
    }

    #[test]
    fn invalid_gains_rejected() {
        let mut g = PidfGains::smooth();
        g.i_limit_kpa[2] = -1.0;
        assert!(Pidf::new(g, &[0.0; N_JOINTS]).is_err());
        let mut g = PidfGains::smooth();
        g.kp[0] = f64::INFINITY;
        assert!(g.validate().is_err());
    }

    /// Any finite f64: moderate values or anything up to ±f64::MAX.
    fn finite() -> impl Strategy<Value = f64> {
        use proptest::num::f64 as pf;
        prop_oneof![
            -1e3..1e3f64,
            pf::NORMAL | pf::SUBNORMAL | pf::ZERO | pf::POSITIVE | pf::NEGATIVE,
        ]
    }

    fn arr<const N: usize>(v: &[f64]) -> [f64; N] {
        std::array::from_fn(|i| v[i])
    }

    fn gains() -> impl Strategy<Value = PidfGains> {
        (
            proptest::collection::vec(finite(), 30),
            proptest::collection::vec(prop_oneof![0.0..1e3f64, 0.0..f64::MAX], 6),
        )
            .prop_map(|(v, lim)| PidfGains {
                kp: arr(&v[0..6]),
                kd: arr(&v[6..12]),
                ki: arr(&v[12..18]),
                kf: arr(&v[18..24]),
                stiff_kpa: arr(&v[24..30]),
                i_limit_kpa: arr(&lim),
            })
    }

    fn inputs() -> impl Strategy<Value = PidfInput> {
        proptest::collection::vec(finite(), 36).prop_map(|v| PidfInput {
            q_des_pct: arr(&v[0..6]),
            qd_des_pct_per_tick: arr(&v[6..12]),
            q_pct: arr(&v[12..18]),
            pressures_kpa: arr(&v[18..30]),
            u_ffwd_kpa: arr(&v[30..36]),
        })
    }

    proptest! {
        #[test]
        fn commands_always_in_range(
            g in gains(),
            q0 in proptest::collection::vec(finite(), 6),
            seq in proptest::collection::vec(inputs(), 1..8),
        ) {
            let mut c = Pidf::new(g, &arr(&q0)).expect("finite gains are valid");
            for inp in &seq {
                let out = c.step(inp);
                for (i, &u) in out.commands_kpa.iter().enumerate() {
                    prop_assert!((0.0..=COMMAND_MAX_KPA).contains(&u), "command {i} = {u}");
                }
                let mut any = false;
                for j in 0..N_JOINTS {
                    let (a, b) = (out.commands_kpa[2 * j], out.commands_kpa[2 * j + 1]);
                    prop_assert!(out.u_fb_kpa[j].is_finite());
                    any |= out.clipped_joints[j];
                    // u_fb + u_ffwd reproduces the commanded difference
                    // whenever u_ffwd is within the saturation level.
                    if inp.u_ffwd_kpa[j].abs() <= 1e6 {
                        let diff = out.u_fb_kpa[j] + inp.u_ffwd_kpa[j];
                        prop_assert!((diff - (a - b)).abs() <= 1e-6, "{diff} vs {}", a - b);
                    }
                    let lim = g.i_limit_kpa[j];
                    let i = c.integral_kpa()[j].abs();
                    prop_assert!(i <= lim * (1.0 + 1e-9) + 1e-9, "integral {i} > {lim}");
                }
                prop_assert_eq!(any, out.any_clipped);
            }
        }
    }
}
