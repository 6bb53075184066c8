//! PID with anti-windup and an output limit, for the compliant arm.
//!
//! Per DOF i, with `e = q̃ − q` on the link-side angle and the D term on the
//! actuated joint's own velocity (feedback on the link side is non-collocated:
//! a plain PID on `q_a + q_p` with stiff gains limit-cycles; ARCHITECTURE.md,
//! "Decisions where the brief left room"):
//!
//! ```text
//! u_i = sat( k_P e + k_I ∫e dt − k_D q̇_a + u_ffwd,  ±u_max )          (Derivative::Measurement, the default)
//! u_i = sat( k_P e + k_I ∫e dt + k_D (q̃̇ − q̇_a) + u_ffwd,  ±u_max )   (Derivative::Error)
//! ```
//!
//! The default is the brief's law: the D term damps the drive's measured
//! velocity only. With the error's rate instead, the reference velocity acts
//! as a velocity feed-forward inside the feedback: PID alone then tracks
//! several times better, and most of the problem the paper studies
//! disappears (`ARCHITECTURE.md` has the measurement).
//!
//! Anti-windup: the integrator does not integrate while the output is
//! saturated in the direction the error pushes (conditional integration),
//! and `|k_I ∫e|` never exceeds `u_max`; a NaN input commands 0 N·m and is
//! not integrated (`edge/robots/tests/actuator_limits.rs`). Units for arm2: rad in, N·m out;
//! defaults `k_P = 80 / 40 N·m/rad`, `k_I = 50 / 25 N·m/(rad·s)`,
//! `k_D = 10 / 5 N·m·s/rad`, `u_max = 60 N·m`, run at 1 kHz.

use serde::{Deserialize, Serialize};

use super::FeedbackController;
use crate::plant::Sensed;

/// Gains and limit of one DOF.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain (arm2: N·m/rad).
    pub kp: f64,
    /// Integral gain (arm2: N·m/(rad·s)).
    pub ki: f64,
    /// Derivative gain on the damped velocity (arm2: N·m·s/rad).
    pub kd: f64,
    /// Output limit, symmetric (arm2: N·m).
    pub limit: f64,
}

impl PidGains {
    /// The arm2 defaults for the shoulder and the elbow.
    #[must_use]
    pub fn arm2_default() -> [PidGains; 2] {
        [
            PidGains {
                kp: 80.0,
                ki: 50.0,
                kd: 10.0,
                limit: 60.0,
            },
            PidGains {
                kp: 40.0,
                ki: 25.0,
                kd: 5.0,
                limit: 60.0,
            },
        ]
    }
}

/// What the D term differentiates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Derivative {
    /// `−k_D q̇_a`: the drive's measured velocity only (ARCHITECTURE.md, "Decisions where the brief left room").
    #[default]
    Measurement,
    /// `k_D (q̃̇ − q̇_a)`: the error's rate; the reference velocity then acts
    /// as a velocity feed-forward inside the feedback.
    Error,
}

/// A multi-DOF PID stepped every `period_s`.
#[derive(Clone, Debug)]
pub struct Pid {
    gains: Vec<PidGains>,
    period_s: f64,
    integral: Vec<f64>,
    derivative: Derivative,
}

impl Pid {
    /// A PID for `gains.len()` DOF stepped every `period_s` seconds.
    #[must_use]
    pub fn new(gains: Vec<PidGains>, period_s: f64) -> Self {
        Self::with_derivative(gains, period_s, Derivative::default())
    }

    /// The same with the D term on `derivative`.
    #[must_use]
    pub fn with_derivative(gains: Vec<PidGains>, period_s: f64, derivative: Derivative) -> Self {
        let n = gains.len();
        Self {
            gains,
            period_s,
            integral: vec![0.0; n],
            derivative,
        }
    }

    /// The gains.
    #[must_use]
    pub fn gains(&self) -> &[PidGains] {
        &self.gains
    }
}

impl FeedbackController for Pid {
    fn dof(&self) -> usize {
        self.gains.len()
    }

    fn reset(&mut self, hold: &[f64]) {
        for ((i, g), h) in self.integral.iter_mut().zip(&self.gains).zip(hold) {
            *i = if g.ki > 0.0 {
                h.clamp(-g.limit, g.limit) / g.ki
            } else {
                0.0
            };
        }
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
        let mut saturated = false;
        for j in 0..self.gains.len() {
            let g = self.gains[j];
            let e = q_ref[j] - sensed.q[j];
            let rate = match self.derivative {
                Derivative::Measurement => -sensed.dq[j],
                Derivative::Error => qd_ref[j] - sensed.dq[j],
            };
            let raw = g.kp * e + g.ki * self.integral[j] + g.kd * rate + u_ffwd[j];
            // A NaN anywhere upstream (a sensor, a feed-forward) commands no
            // torque rather than NaN; the clamp bounds everything else.
            let u = if raw.is_nan() {
                0.0
            } else {
                raw.clamp(-g.limit, g.limit)
            };
            let sat = u != raw;
            saturated |= sat;
            // Integrate unless saturated with the error pushing further out
            // (and never a non-finite error: the integral stays usable).
            if e.is_finite() && (!sat || (raw > g.limit) != (e > 0.0)) {
                self.integral[j] += e * self.period_s;
                if g.ki > 0.0 {
                    let bound = g.limit / g.ki;
                    self.integral[j] = self.integral[j].clamp(-bound, bound);
                }
            }
            out[j] = u;
            u_fb[j] = u - u_ffwd[j];
        }
        saturated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturates_and_does_not_wind_up() {
        let g = PidGains {
            kp: 10.0,
            ki: 100.0,
            kd: 0.0,
            limit: 5.0,
        };
        let mut pid = Pid::new(vec![g], 0.001);
        let sensed = Sensed::new(1);
        let (mut out, mut fb) = ([0.0], [0.0]);
        for _ in 0..10_000 {
            assert!(pid.command(&[1.0], &[0.0], &sensed, &[0.0], &mut fb, &mut out));
            assert_eq!(out[0], 5.0);
        }
        // The integrator did not grow past the limit: the error reversing
        // brings the output off saturation at once.
        pid.command(&[-1.0], &[0.0], &sensed, &[0.0], &mut fb, &mut out);
        assert!(out[0] < 5.0, "wound up: {}", out[0]);
    }

    #[test]
    fn the_d_term_damps_the_drive_or_the_error_rate() {
        let g = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 2.0,
            limit: 100.0,
        };
        let mut sensed = Sensed::new(1);
        sensed.dq[0] = 0.5;
        let (mut out, mut fb) = ([0.0], [0.0]);
        let mut m = Pid::new(vec![g], 0.001);
        m.command(&[0.0], &[3.0], &sensed, &[0.0], &mut fb, &mut out);
        assert_eq!(out[0], -1.0, "measurement: −k_D q̇_a, q̃̇ ignored");
        let mut e = Pid::with_derivative(vec![g], 0.001, Derivative::Error);
        e.command(&[0.0], &[3.0], &sensed, &[0.0], &mut fb, &mut out);
        assert_eq!(out[0], 5.0, "error: k_D (q̃̇ − q̇_a)");
    }

    #[test]
    fn preload_gives_the_holding_command_at_zero_error() {
        let mut pid = Pid::new(PidGains::arm2_default().to_vec(), 0.001);
        pid.reset(&[12.0, -3.0]);
        let sensed = Sensed::new(2);
        let (mut out, mut fb) = ([0.0; 2], [0.0; 2]);
        pid.command(
            &[0.0, 0.0],
            &[0.0, 0.0],
            &sensed,
            &[1.0, 1.0],
            &mut fb,
            &mut out,
        );
        assert!((out[0] - 13.0).abs() < 1e-12 && (out[1] + 2.0).abs() < 1e-12);
        assert!((fb[0] - 12.0).abs() < 1e-12 && (fb[1] + 3.0).abs() < 1e-12);
    }
}
