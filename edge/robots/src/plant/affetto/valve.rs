//! Valve command path, chamber pressure dynamics, piston torque, friction and
//! joint-limit torques.
//!
//! # Command path (per chamber)
//!
//! 1. **Quantisation.** A command `u` in kPa is clipped to `[0, 600]` and
//!    quantised to 8 bits, rounding to nearest:
//!    `code = round(255 · clip(u, 0, 600) / 600)`, `u_q = 600 · code / 255`
//!    (resolution 600/255 ≈ 2.353 kPa). A NaN command is taken as 0 kPa
//!    (exhaust). [`Chambers::set_codes`] takes the 0–255 wire codes directly.
//! 2. **Transport delay.** A ring buffer of whole physics steps. With a delay
//!    of `n` steps, the command set before the `k`-th call of
//!    [`Chambers::step`] is the chamber's target `p*` in the `(k+n)`-th call
//!    (`n = 0`: in the same call). The line holds at least
//!    [`PneumaticParams::max_delay_s`] (default 150 ms) of steps.
//! 3. **Pressure lag.** First order, slower when exhausting, discretised
//!    exactly for a step `h` (s):
//!    `Δp = (p* − p) · (1 − exp(−h/τ))`, `τ = τ_fill` if `p* > p` else
//!    `τ_exhaust` (defaults 60 ms and 100 ms).
//! 4. **Rate limit.** `|Δp| ≤ r_max · h` (default `r_max` = 4000 kPa/s), then
//!    `p ← p + Δp`.
//!
//! # Torques (N·m), all "acting on the joint", to be summed
//!
//! * Piston: `τ_j = r_j · A_j · (p_a − p_b) · 1000` with `A_j = π d_j² / 4`
//!   (bore `d` in m, moment arm `r` in m, p in kPa → ×1000 Pa/kPa).
//!   Defaults: joints 1–3 `d` = 25 mm, `r` = 30 mm; joints 4–6 `d` = 20 mm,
//!   `r` = 20 mm.
//! * Friction: `τ_f = −(b · q̇ + F_c · tanh(q̇ / v_s))` (`b` in N·m·s/rad,
//!   `F_c` in N·m, `v_s` in rad/s).
//! * Joint limits: beyond the lower limit `q_lo`,
//!   `τ_l = max(0, k·(q_lo − q) − c·q̇)`; beyond the upper limit `q_hi`,
//!   `τ_l = min(0, −k·(q − q_hi) − c·q̇)`; zero inside. The damping acts only
//!   while the joint is beyond the limit, and the one-sided clamp keeps the
//!   limit from pulling a joint that leaves it (defaults `k` = 50 N·m/rad,
//!   `c` = 1 N·m·s/rad).
//!
//! # Transport delay per rollout
//!
//! `delay = delay_base_s + U[0, 1) · delay_jitter_s` (defaults 40 ms + 0–33 ms),
//! rounded to whole physics steps ([`PneumaticParams::draw_delay_steps`]).

use super::common::{invalid, Error, JointLimits, N_CHAMBERS, N_JOINTS};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Full scale of the valve command and of the quantiser (kPa).
pub const P_MAX_KPA: f64 = 600.0;
/// Largest 8-bit valve code (↔ [`P_MAX_KPA`]).
pub const CODE_MAX: u8 = 255;

/// Quantise a command in kPa to the 8-bit valve code: clip to `[0, 600]`,
/// `round(255 · u / 600)`. NaN maps to 0.
pub fn quantise_kpa(u_kpa: f64) -> u8 {
    if u_kpa.is_nan() {
        return 0;
    }
    let code = (u_kpa.clamp(0.0, P_MAX_KPA) / P_MAX_KPA * f64::from(CODE_MAX)).round();
    // `code` is an integer in [0, 255], so the cast is exact.
    code as u8
}

/// Pressure in kPa that an 8-bit valve code stands for: `600 · code / 255`.
pub fn code_to_kpa(code: u8) -> f64 {
    f64::from(code) * P_MAX_KPA / f64::from(CODE_MAX)
}

/// Clip and quantise a command in kPa: `code_to_kpa(quantise_kpa(u))`.
pub fn quantised_kpa(u_kpa: f64) -> f64 {
    code_to_kpa(quantise_kpa(u_kpa))
}

/// Parameters of the pneumatic actuation. Units are in the field names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PneumaticParams {
    /// Time constant of the pressure lag while filling, `p* > p` (s).
    /// Default 0.060.
    pub tau_fill_s: f64,
    /// Time constant of the pressure lag while exhausting, `p* ≤ p` (s).
    /// Default 0.100.
    pub tau_exhaust_s: f64,
    /// Maximum pressure rate `r_max` (kPa/s). Default 4000.
    pub rate_limit_kpa_per_s: f64,
    /// Capacity of the transport delay line (s); must cover
    /// `delay_base_s + delay_jitter_s`. Default 0.150.
    pub max_delay_s: f64,
    /// Fixed part of the transport delay (s). Default 0.040.
    pub delay_base_s: f64,
    /// Span of the per-rollout uniform random part of the delay (s).
    /// Default 0.033.
    pub delay_jitter_s: f64,
    /// Piston bore (diameter) per joint (m). Default 0.025 (joints 1–3),
    /// 0.020 (joints 4–6).
    pub bore_m: [f64; N_JOINTS],
    /// Moment arm of the piston force per joint (m). Default 0.030
    /// (joints 1–3), 0.020 (joints 4–6).
    pub moment_arm_m: [f64; N_JOINTS],
    /// Viscous friction coefficient `b` per joint (N·m·s/rad).
    /// Default [0.05, 0.05, 0.04, 0.02, 0.03, 0.01].
    pub viscous_nms_per_rad: [f64; N_JOINTS],
    /// Coulomb friction level `F_c` per joint (N·m).
    /// Default [0.05, 0.05, 0.04, 0.02, 0.03, 0.01].
    pub coulomb_nm: [f64; N_JOINTS],
    /// Velocity scale `v_s` of the tanh-smoothed Coulomb friction (rad/s).
    /// Default 0.05.
    pub coulomb_vel_scale_rad_per_s: f64,
    /// Joint-limit spring stiffness `k` (N·m/rad). Default 50.
    pub limit_stiffness_nm_per_rad: f64,
    /// Joint-limit damping `c` (N·m·s/rad). Default 1.
    pub limit_damping_nms_per_rad: f64,
    /// Polytropic index `n` of the air in the chambers (1.0 isothermal …
    /// 1.4 adiabatic); 0 turns the compression term off. Default 1.2.
    pub polytropic_index: f64,
    /// Effective chamber length `L` per joint (m): chamber volume / piston
    /// area at mid-stroke, dead volume included. Default 0.05 m.
    pub chamber_length_m: [f64; N_JOINTS],
}

impl Default for PneumaticParams {
    fn default() -> Self {
        Self {
            tau_fill_s: 0.060,
            tau_exhaust_s: 0.100,
            rate_limit_kpa_per_s: 4000.0,
            max_delay_s: 0.150,
            delay_base_s: 0.040,
            delay_jitter_s: 0.033,
            bore_m: [0.025, 0.025, 0.025, 0.020, 0.020, 0.020],
            moment_arm_m: [0.030, 0.030, 0.030, 0.020, 0.020, 0.020],
            viscous_nms_per_rad: [3.5, 2.0, 1.0, 0.6, 0.6, 0.5],
            coulomb_nm: [0.05, 0.05, 0.04, 0.02, 0.03, 0.01],
            coulomb_vel_scale_rad_per_s: 0.05,
            limit_stiffness_nm_per_rad: 50.0,
            limit_damping_nms_per_rad: 1.0,
            polytropic_index: 1.2,
            chamber_length_m: [0.05; N_JOINTS],
        }
    }
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn non_negative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl PneumaticParams {
    /// Check every parameter: time constants, rate, bores, moment arms and
    /// `v_s` strictly positive; friction, limit gains and delays
    /// non-negative; `delay_base_s + delay_jitter_s ≤ max_delay_s`.
    pub fn validate(&self) -> Result<(), Error> {
        if !positive(self.tau_fill_s) {
            return Err(invalid("tau_fill_s", "must be finite and > 0"));
        }
        if !positive(self.tau_exhaust_s) {
            return Err(invalid("tau_exhaust_s", "must be finite and > 0"));
        }
        if !positive(self.rate_limit_kpa_per_s) {
            return Err(invalid("rate_limit_kpa_per_s", "must be finite and > 0"));
        }
        if !positive(self.max_delay_s) {
            return Err(invalid("max_delay_s", "must be finite and > 0"));
        }
        if !non_negative(self.delay_base_s) {
            return Err(invalid("delay_base_s", "must be finite and >= 0"));
        }
        if !non_negative(self.delay_jitter_s) {
            return Err(invalid("delay_jitter_s", "must be finite and >= 0"));
        }
        if self.delay_base_s + self.delay_jitter_s > self.max_delay_s {
            return Err(invalid(
                "max_delay_s",
                "must cover delay_base_s + delay_jitter_s",
            ));
        }
        if !self.bore_m.iter().all(|&x| positive(x)) {
            return Err(invalid("bore_m", "must be finite and > 0"));
        }
        if !self.moment_arm_m.iter().all(|&x| positive(x)) {
            return Err(invalid("moment_arm_m", "must be finite and > 0"));
        }
        if !self.viscous_nms_per_rad.iter().all(|&x| non_negative(x)) {
            return Err(invalid("viscous_nms_per_rad", "must be finite and >= 0"));
        }
        if !self.coulomb_nm.iter().all(|&x| non_negative(x)) {
            return Err(invalid("coulomb_nm", "must be finite and >= 0"));
        }
        if !positive(self.coulomb_vel_scale_rad_per_s) {
            return Err(invalid(
                "coulomb_vel_scale_rad_per_s",
                "must be finite and > 0",
            ));
        }
        if !non_negative(self.limit_stiffness_nm_per_rad) {
            return Err(invalid(
                "limit_stiffness_nm_per_rad",
                "must be finite and >= 0",
            ));
        }
        if !non_negative(self.limit_damping_nms_per_rad) {
            return Err(invalid(
                "limit_damping_nms_per_rad",
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }

    /// Piston area `A_j = π d_j² / 4` of joint `j` (m²). Panics if `j >= 6`.
    pub fn piston_area_m2(&self, j: usize) -> f64 {
        std::f64::consts::PI * self.bore_m[j] * self.bore_m[j] / 4.0
    }

    /// Piston torque per joint (N·m) from chamber pressures (kPa,
    /// `[a₁, b₁, …, a₆, b₆]`): `τ_j = r_j · A_j · (p_a − p_b) · 1000`.
    pub fn torque(&self, pressures_kpa: &[f64; N_CHAMBERS]) -> [f64; N_JOINTS] {
        let mut tau = [0.0; N_JOINTS];
        for (j, t) in tau.iter_mut().enumerate() {
            let dp_pa = (pressures_kpa[2 * j] - pressures_kpa[2 * j + 1]) * 1000.0;
            *t = self.moment_arm_m[j] * self.piston_area_m2(j) * dp_pa;
        }
        tau
    }

    /// Friction torque acting on each joint (N·m) at joint velocities `qd`
    /// (rad/s): `τ_f = −(b · q̇ + F_c · tanh(q̇ / v_s))`. Opposes the motion.
    pub fn friction(&self, qd_rad_per_s: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
        let mut tau = [0.0; N_JOINTS];
        for (j, t) in tau.iter_mut().enumerate() {
            let v = qd_rad_per_s[j];
            *t = -(self.viscous_nms_per_rad[j] * v
                + self.coulomb_nm[j] * (v / self.coulomb_vel_scale_rad_per_s).tanh());
        }
        tau
    }

    /// The Coulomb part of [`PneumaticParams::friction`] alone (N·m):
    /// `−F_c · tanh(q̇ / v_s)`; opposes the motion.
    pub fn coulomb_friction(&self, qd_rad_per_s: &[f64; N_JOINTS]) -> [f64; N_JOINTS] {
        std::array::from_fn(|j| {
            -self.coulomb_nm[j] * (qd_rad_per_s[j] / self.coulomb_vel_scale_rad_per_s).tanh()
        })
    }

    /// Joint-limit torque acting on each joint (N·m) at angles `q` (rad) and
    /// velocities `qd` (rad/s): a one-sided spring-damper beyond each limit,
    /// pushing back inside (see the module doc); zero within the limits.
    pub fn limit_torque(
        &self,
        q_rad: &[f64; N_JOINTS],
        qd_rad_per_s: &[f64; N_JOINTS],
        limits: &JointLimits,
    ) -> [f64; N_JOINTS] {
        let k = self.limit_stiffness_nm_per_rad;
        let c = self.limit_damping_nms_per_rad;
        let mut tau = [0.0; N_JOINTS];
        for (j, t) in tau.iter_mut().enumerate() {
            let (q, qd) = (q_rad[j], qd_rad_per_s[j]);
            let (lo, hi) = (limits.lower_rad()[j], limits.upper_rad()[j]);
            *t = if q < lo {
                (k * (lo - q) - c * qd).max(0.0)
            } else if q > hi {
                (-k * (q - hi) - c * qd).min(0.0)
            } else {
                0.0
            };
        }
        tau
    }

    /// Draw a per-rollout transport delay (s):
    /// `delay_base_s + U[0, 1) · delay_jitter_s`.
    pub fn draw_delay_s<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        self.delay_base_s + rng.random::<f64>() * self.delay_jitter_s
    }

    /// Draw a per-rollout transport delay and round it to whole physics
    /// steps of `h_s` seconds (for [`Chambers::set_delay_steps`]).
    pub fn draw_delay_steps<R: Rng + ?Sized>(&self, h_s: f64, rng: &mut R) -> usize {
        let steps = (self.draw_delay_s(rng) / h_s).round();
        if steps.is_finite() && steps > 0.0 {
            steps as usize
        } else {
            0
        }
    }
}

/// The 12 chambers of the arm: quantised commands, transport delay line,
/// pressure lag and rate limit (see the module doc).
#[derive(Debug, Clone)]
pub struct Chambers {
    params: PneumaticParams,
    /// Latest quantised command per chamber (kPa).
    command_kpa: [f64; N_CHAMBERS],
    /// Chamber pressures (kPa).
    pressure_kpa: [f64; N_CHAMBERS],
    /// Delayed commands used as targets by the latest step (kPa).
    target_kpa: [f64; N_CHAMBERS],
    /// Ring buffer of past commands, `capacity + 1` slots.
    line: Vec<[f64; N_CHAMBERS]>,
    /// Slot holding the command pushed by the latest step.
    head: usize,
    delay_steps: usize,
}

impl Chambers {
    /// Chambers for physics steps of nominal size `h_s` (s), which sizes the
    /// delay line to `ceil(max_delay_s / h_s)` steps. All pressures, targets
    /// and commands start at 0 kPa; the delay starts at 0 steps.
    pub fn new(params: PneumaticParams, h_s: f64) -> Result<Self, Error> {
        params.validate()?;
        if !positive(h_s) {
            return Err(invalid("h_s", "must be finite and > 0"));
        }
        let capacity = (params.max_delay_s / h_s - 1e-9).ceil();
        if !(capacity.is_finite() && capacity < 1e7) {
            return Err(invalid("h_s", "too small for max_delay_s"));
        }
        let capacity = capacity.max(0.0) as usize;
        Ok(Self {
            params,
            command_kpa: [0.0; N_CHAMBERS],
            pressure_kpa: [0.0; N_CHAMBERS],
            target_kpa: [0.0; N_CHAMBERS],
            line: vec![[0.0; N_CHAMBERS]; capacity + 1],
            head: 0,
            delay_steps: 0,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &PneumaticParams {
        &self.params
    }

    /// Set the 12 valve commands (kPa, `[a₁, b₁, …]`, before quantisation);
    /// each is clipped to `[0, 600]` and quantised to 8 bits.
    pub fn set_command(&mut self, command_kpa: &[f64; N_CHAMBERS]) {
        for (c, &u) in self.command_kpa.iter_mut().zip(command_kpa) {
            *c = quantised_kpa(u);
        }
    }

    /// Set the 12 valve commands as 8-bit wire codes (0–255 ↔ 0–600 kPa).
    pub fn set_codes(&mut self, codes: &[u8; N_CHAMBERS]) {
        for (c, &code) in self.command_kpa.iter_mut().zip(codes) {
            *c = code_to_kpa(code);
        }
    }

    /// Latest (quantised) commands (kPa), before the delay.
    pub fn commands_kpa(&self) -> &[f64; N_CHAMBERS] {
        &self.command_kpa
    }

    /// Delayed commands that the latest [`step`](Self::step) used as the
    /// pressure targets `p*` (kPa).
    pub fn targets_kpa(&self) -> &[f64; N_CHAMBERS] {
        &self.target_kpa
    }

    /// Chamber pressures (kPa, `[a₁, b₁, …]`).
    pub fn pressures(&self) -> &[f64; N_CHAMBERS] {
        &self.pressure_kpa
    }

    /// Piston torques per joint (N·m) at the current pressures.
    pub fn torques(&self) -> [f64; N_JOINTS] {
        self.params.torque(&self.pressure_kpa)
    }

    /// Largest transport delay the line holds (physics steps).
    pub fn delay_capacity_steps(&self) -> usize {
        self.line.len() - 1
    }

    /// Current transport delay (physics steps).
    pub fn delay_steps(&self) -> usize {
        self.delay_steps
    }

    /// Set the transport delay in whole physics steps. Fails, leaving the
    /// delay unchanged, if `n` exceeds [`delay_capacity_steps`](Self::delay_capacity_steps).
    pub fn set_delay_steps(&mut self, n: usize) -> Result<(), Error> {
        let capacity = self.delay_capacity_steps();
        if n > capacity {
            return Err(Error::DelayTooLong {
                requested: n,
                capacity,
            });
        }
        self.delay_steps = n;
        Ok(())
    }

    /// Set every pressure, target, command and delay-line slot to
    /// `pressure_kpa` (clipped to `[0, 600]`, not quantised; NaN → 0), so the
    /// chambers rest at that pressure until the next command arrives.
    /// The delay setting is kept.
    pub fn reset(&mut self, pressure_kpa: f64) {
        let p = if pressure_kpa.is_nan() {
            0.0
        } else {
            pressure_kpa.clamp(0.0, P_MAX_KPA)
        };
        self.command_kpa = [p; N_CHAMBERS];
        self.pressure_kpa = [p; N_CHAMBERS];
        self.target_kpa = [p; N_CHAMBERS];
        for slot in &mut self.line {
            *slot = [p; N_CHAMBERS];
        }
        self.head = 0;
    }

    /// Advance one physics step of `h_s` seconds: push the current command
    /// into the delay line, take the command from `delay_steps` steps ago as
    /// the target, and move each pressure towards it by the exact first-order
    /// lag, rate limited to `r_max · h_s`. Does nothing if `h_s` is not
    /// finite and positive. Does not allocate.
    pub fn step(&mut self, h_s: f64) {
        if !positive(h_s) {
            return;
        }
        let len = self.line.len();
        self.head = (self.head + 1) % len;
        self.line[self.head] = self.command_kpa;
        let read = (self.head + len - self.delay_steps) % len;
        self.target_kpa = self.line[read];

        let k_fill = 1.0 - (-h_s / self.params.tau_fill_s).exp();
        let k_exhaust = 1.0 - (-h_s / self.params.tau_exhaust_s).exp();
        let dp_max = self.params.rate_limit_kpa_per_s * h_s;
        for (p, &target) in self.pressure_kpa.iter_mut().zip(&self.target_kpa) {
            let k = if target > *p { k_fill } else { k_exhaust };
            let dp = ((target - *p) * k).clamp(-dp_max, dp_max);
            *p += dp;
        }
    }

    /// The chambers' response to the piston's motion over one step of `h_s`
    /// (s) at joint velocities `qd` (rad/s): the air is compressed or
    /// expanded polytropically, `dp = −n (p + p_atm) dV / V` with
    /// `dV / V = ± r q̇ h / L` (+ for chamber a, whose volume grows with q).
    /// This is what gives co-contraction (`stiff`) its stiffness. Pressures
    /// stay within [−p_atm, 2 × 600] kPa.
    pub fn compress(&mut self, qd_rad_per_s: &[f64; N_JOINTS], h_s: f64) {
        let n = self.params.polytropic_index;
        if !positive(n) || !positive(h_s) {
            return;
        }
        for (j, &qd) in qd_rad_per_s.iter().enumerate() {
            let strain = self.params.moment_arm_m[j] * qd * h_s / self.params.chamber_length_m[j];
            if !strain.is_finite() {
                continue;
            }
            let (a, b) = (2 * j, 2 * j + 1);
            for (i, sign) in [(a, -1.0), (b, 1.0)] {
                let p = self.pressure_kpa[i];
                let next = p + sign * n * (p + ATMOSPHERE_KPA) * strain;
                self.pressure_kpa[i] = next.clamp(-ATMOSPHERE_KPA, 2.0 * SUPPLY_MAX_KPA);
            }
        }
    }
}

/// Atmospheric pressure, kPa (gauge pressures are relative to it).
pub const ATMOSPHERE_KPA: f64 = 101.325;
/// Highest valve command, kPa.
const SUPPLY_MAX_KPA: f64 = 600.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::affetto::common::SimRng;
    use approx::assert_relative_eq;
    use rand::SeedableRng;

    const H: f64 = 1e-3;

    fn chambers() -> Chambers {
        Chambers::new(PneumaticParams::default(), H).expect("default params are valid")
    }

    #[test]
    fn default_params_are_valid() {
        assert!(PneumaticParams::default().validate().is_ok());
        let p = PneumaticParams {
            max_delay_s: 0.05,
            ..PneumaticParams::default()
        };
        assert!(p.validate().is_err(), "capacity must cover 40 + 33 ms");
        let p = PneumaticParams {
            tau_fill_s: 0.0,
            ..PneumaticParams::default()
        };
        assert!(p.validate().is_err());
    }

    #[test]
    fn quantisation_round_trip_and_clipping() {
        for code in 0..=CODE_MAX {
            assert_eq!(quantise_kpa(code_to_kpa(code)), code);
        }
        assert_eq!(quantise_kpa(-5.0), 0);
        assert_eq!(quantise_kpa(1e9), 255);
        assert_eq!(quantise_kpa(f64::NAN), 0);
        assert_eq!(quantise_kpa(f64::INFINITY), 255);
        assert_eq!(quantise_kpa(600.0), 255);
        assert_eq!(quantise_kpa(300.0), 128); // 127.5 rounds half away from 0
        let lsb = P_MAX_KPA / 255.0;
        // Round to nearest: just below / above half an LSB.
        assert_eq!(quantise_kpa(0.49 * lsb), 0);
        assert_eq!(quantise_kpa(0.51 * lsb), 1);
        // Quantisation error never exceeds half an LSB inside the range.
        for i in 0..=6000 {
            let u = i as f64 * 0.1;
            assert!((quantised_kpa(u) - u).abs() <= 0.5 * lsb + 1e-12);
        }
        let mut ch = chambers();
        let mut cmd = [0.0; N_CHAMBERS];
        cmd[0] = -100.0;
        cmd[1] = 700.0;
        cmd[2] = 100.0;
        ch.set_command(&cmd);
        assert_eq!(ch.commands_kpa()[0], 0.0);
        assert_eq!(ch.commands_kpa()[1], 600.0);
        assert_relative_eq!(ch.commands_kpa()[2], code_to_kpa(43), epsilon = 1e-12);
        let mut codes = [0u8; N_CHAMBERS];
        codes[5] = 255;
        codes[6] = 85;
        ch.set_codes(&codes);
        assert_eq!(ch.commands_kpa()[5], 600.0);
        assert_relative_eq!(ch.commands_kpa()[6], 200.0, epsilon = 1e-12);
    }

    #[test]
    fn delay_capacity_covers_150_ms() {
        let ch = chambers();
        assert!(ch.delay_capacity_steps() >= 150);
        let mut ch = ch;
        assert!(ch.set_delay_steps(150).is_ok());
        assert_eq!(
            ch.set_delay_steps(151),
            Err(Error::DelayTooLong {
                requested: 151,
                capacity: 150
            })
        );
        assert_eq!(ch.delay_steps(), 150);
    }

    #[test]
    fn delay_line_delays_by_exactly_n_steps() {
        for n in [0usize, 1, 7, 40, 73, 150] {
            let mut ch = chambers();
            ch.set_delay_steps(n).expect("within capacity");
            ch.reset(0.0);
            // A one-step pulse of 200 kPa on chamber 3 at step 0.
            for k in 0..(n + 5) {
                let mut cmd = [0.0; N_CHAMBERS];
                if k == 0 {
                    cmd[3] = 200.0;
                }
                ch.set_command(&cmd);
                ch.step(H);
                let expect = if k == n { 200.0 } else { 0.0 };
                assert_eq!(ch.targets_kpa()[3], expect, "n = {n}, step {k}");
                // The pressure stays at rest until the pulse arrives.
                if k < n {
                    assert_eq!(ch.pressures()[3], 0.0, "n = {n}, step {k}");
                } else {
                    assert!(ch.pressures()[3] > 0.0, "n = {n}, step {k}");
                }
                assert_eq!(ch.pressures()[2], 0.0);
            }
        }
    }

    /// Index of the first step at which the pressure has covered 63.2 % of
    /// a step from `p0` to `p1` (delay 0).
    fn steps_to_63_percent(p0: f64, p1: f64) -> usize {
        let mut ch = chambers();
        ch.reset(p0);
        ch.set_command(&[p1; N_CHAMBERS]);
        let level = p0 + (p1 - p0) * (1.0 - (-1.0f64).exp());
        for k in 1..10_000 {
            ch.step(H);
            let p = ch.pressures()[0];
            let reached = if p1 > p0 {
                p >= level - 1e-9
            } else {
                p <= level + 1e-9
            };
            if reached {
                return k;
            }
        }
        usize::MAX
    }

    #[test]
    fn lag_reaches_63_percent_after_tau() {
        let params = PneumaticParams::default();
        // Steps small enough that the rate limit never binds
        // (200 kPa / 60 ms = 3333 kPa/s < 4000 kPa/s).
        let fill = steps_to_63_percent(100.0, 300.0);
        let exhaust = steps_to_63_percent(400.0, 200.0);
        let tau_fill_steps = (params.tau_fill_s / H).round() as usize;
        let tau_exhaust_steps = (params.tau_exhaust_s / H).round() as usize;
        assert!(fill.abs_diff(tau_fill_steps) <= 1, "fill: {fill} steps");
        assert!(
            exhaust.abs_diff(tau_exhaust_steps) <= 1,
            "exhaust: {exhaust} steps"
        );
    }

    #[test]
    fn exact_discretisation_is_step_size_independent() {
        // Without the rate limit binding, 60 steps of 1 ms and 6 of 10 ms
        // land on the same pressure (the discretisation is exact).
        let mut a = chambers();
        let mut b = Chambers::new(PneumaticParams::default(), 1e-2).expect("valid");
        for ch in [&mut a, &mut b] {
            ch.reset(100.0);
            ch.set_command(&[200.0; N_CHAMBERS]);
        }
        for _ in 0..60 {
            a.step(1e-3);
        }
        for _ in 0..6 {
            b.step(1e-2);
        }
        assert_relative_eq!(a.pressures()[0], b.pressures()[0], epsilon = 1e-9);
        assert_relative_eq!(
            a.pressures()[0],
            100.0 + 100.0 * (1.0 - (-1.0f64).exp()),
            epsilon = 1e-9
        );
    }

    #[test]
    fn rate_limit_holds() {
        let params = PneumaticParams::default();
        let dp_max = params.rate_limit_kpa_per_s * H;
        let mut ch = chambers();
        ch.reset(0.0);
        let mut cmd = [0.0; N_CHAMBERS];
        for (i, c) in cmd.iter_mut().enumerate() {
            *c = if i % 2 == 0 { 600.0 } else { 0.0 };
        }
        ch.set_command(&cmd);
        let mut prev = *ch.pressures();
        let mut bound_hit = false;
        for k in 0..2000 {
            if k == 1000 {
                // Full reversal: a chambers exhaust, b chambers fill.
                for c in &mut cmd {
                    *c = 600.0 - *c;
                }
                ch.set_command(&cmd);
            }
            ch.step(H);
            for (p, q) in ch.pressures().iter().zip(&prev) {
                let dp = p - q;
                assert!(dp.abs() <= dp_max + 1e-9, "step {k}: dp {dp}");
                bound_hit |= (dp.abs() - dp_max).abs() < 1e-9;
                assert!((0.0..=600.0).contains(p));
            }
            prev = *ch.pressures();
        }
        assert!(bound_hit, "the rate limit never bound");
        // First step from 0 towards 600 kPa is exactly r_max·h.
        let mut ch = chambers();
        ch.set_command(&[600.0; N_CHAMBERS]);
        ch.step(H);
        assert_relative_eq!(ch.pressures()[0], dp_max, epsilon = 1e-12);
    }

    #[test]
    fn torque_matches_piston_formula() {
        let params = PneumaticParams::default();
        let mut p = [0.0; N_CHAMBERS];
        p[0] = 400.0;
        p[1] = 100.0; // joint 1: +300 kPa
        p[10] = 50.0;
        p[11] = 250.0; // joint 6: −200 kPa
        let tau = params.torque(&p);
        let a1 = std::f64::consts::PI * 0.025f64.powi(2) / 4.0;
        let a6 = std::f64::consts::PI * 0.020f64.powi(2) / 4.0;
        assert_relative_eq!(tau[0], 0.030 * a1 * 300e3, epsilon = 1e-12);
        assert_relative_eq!(tau[5], -0.020 * a6 * 200e3, epsilon = 1e-12);
        assert_relative_eq!(tau[0], 4.417864669110646, epsilon = 1e-9);
        for t in &tau[1..5] {
            assert_eq!(*t, 0.0);
        }
    }

    #[test]
    fn friction_opposes_motion() {
        let params = PneumaticParams::default();
        let f = params.friction(&[1.0, -1.0, 0.0, 0.05, 10.0, -0.01]);
        let (b, c) = (params.viscous_nms_per_rad, params.coulomb_nm);
        // b·q̇ + F_c·tanh(q̇/v_s)
        assert_relative_eq!(f[0], -(b[0] + c[0] * (20.0f64).tanh()), epsilon = 1e-12);
        assert_relative_eq!(f[1], b[1] + c[1] * (20.0f64).tanh(), epsilon = 1e-12);
        assert_eq!(f[2], 0.0);
        assert_relative_eq!(f[3], -(b[3] * 0.05 + c[3] * 1.0f64.tanh()), epsilon = 1e-12);
        let coulomb = params.coulomb_friction(&[1.0, -1.0, 0.0, 0.05, 10.0, -0.01]);
        assert_relative_eq!(coulomb[0], -c[0] * (20.0f64).tanh(), epsilon = 1e-12);
        assert!(f[4] < 0.0 && f[5] > 0.0);
    }

    #[test]
    fn limit_torque_pushes_back_inside() {
        let params = PneumaticParams::default();
        let lim = JointLimits::new([-1.0; N_JOINTS], [1.0; N_JOINTS]).expect("valid");
        let q = [-1.1, 1.2, 0.0, -1.0, 1.1, 1.1];
        let qd = [0.0, 0.0, 5.0, -3.0, -10.0, 2.0];
        let t = params.limit_torque(&q, &qd, &lim);
        assert_relative_eq!(t[0], 50.0 * 0.1, epsilon = 1e-9);
        assert_relative_eq!(t[1], -50.0 * 0.2, epsilon = 1e-9);
        assert_eq!(t[2], 0.0); // inside: no torque whatever the speed
        assert_eq!(t[3], 0.0); // exactly at the limit
                               // Leaving the upper limit fast: damping would pull outwards, clamped to 0.
        assert_eq!(t[4], 0.0);
        // Entering the upper limit: spring + damping.
        assert_relative_eq!(t[5], -(50.0 * 0.1 + 2.0), epsilon = 1e-9);
    }

    #[test]
    fn delay_draw_is_within_range() {
        let params = PneumaticParams::default();
        let mut rng = SimRng::seed_from_u64(1);
        let mut lo = usize::MAX;
        let mut hi = 0;
        for _ in 0..2000 {
            let n = params.draw_delay_steps(H, &mut rng);
            lo = lo.min(n);
            hi = hi.max(n);
        }
        assert!((40..=73).contains(&lo) && (40..=73).contains(&hi));
        assert!(lo <= 41 && hi >= 72, "range {lo}..{hi} not covered");
        let ch = chambers();
        assert!(hi <= ch.delay_capacity_steps());
    }

    #[test]
    fn reset_rests_at_pressure() {
        let mut ch = chambers();
        ch.set_delay_steps(60).expect("within capacity");
        ch.reset(250.0);
        for _ in 0..200 {
            ch.step(H);
        }
        for p in ch.pressures() {
            assert_eq!(*p, 250.0);
        }
        ch.reset(-3.0);
        assert!(ch.pressures().iter().all(|&p| p == 0.0));
    }
}
