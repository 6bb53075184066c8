//! Affetto's settings in an edge's configuration: the simulated arm
//! (`[plant] kind = "affetto"`) and the robot over its UDP protocol
//! (`kind = "affetto-udp"`).
//!
//! ```toml
//! [plant]
//! kind = "affetto"
//! model = "flow"         # or "smooth": the simulated pneumatics and their PIDF gains
//! control_hz = 30        # the PIDF's rate (Affetto's library: 30 Hz)
//! seed = 1               # the simulated noise and delays (simulation only)
//! start_integrator = "mean"   # or "carry": what the PIDF's integrator starts a rollout with
//! friction_scale = 1     # the flow model's Coulomb and static friction × this (simulation only)
//! [plant.pidf]           # per joint (6 values each); absent: the model's gains
//! kp = [3, 3, 3, 3, 3, 3]
//! ```
//!
//! ```toml
//! [plant]
//! kind = "affetto-udp"
//! [plant.arm]            # the arm model the edge controls: as kind = "affetto"'s
//! control_hz = 30
//! [plant.udp]            # where the robot is (skillmem_robots::plant::affetto::udp)
//! robot = "127.0.0.1:50010"
//! listen = "127.0.0.1:50000"
//! sensor_timeout_ms = 200
//! ```

use serde::{Deserialize, Serialize};

use super::{AffettoHardware, AffettoRobot, StartIntegrator};
use crate::control::pidf::PidfGains;
use crate::kind::ConfigError;
use crate::plant::affetto::udp::UdpSettings;
use crate::plant::affetto::{AffettoModel, AffettoParams};

/// The simulated arm's settings, and the arm model of an `affetto-udp` edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AffettoConfig {
    /// `"flow"` (the default) or `"smooth"`: the simulated arm's pneumatics,
    /// and whose default PIDF gains the edge runs.
    #[serde(default)]
    pub model: AffettoModel,
    /// The PIDF's rate, Hz (Affetto's library: 30).
    #[serde(default = "default_control_hz")]
    pub control_hz: f64,
    /// The PIDF's gains; absent: the model's ([`PidfGains::of_model`]:
    /// `flow` [`PidfGains::default`], `smooth` [`PidfGains::smooth`]).
    #[serde(default)]
    pub pidf: Option<PidfGains>,
    /// The seed of the simulated arm's noise and delays; absent: 1. Two
    /// seeds are two draws of the same arm (two simulated edges that share a
    /// memory, or how far a result scatters). Refused for the robot
    /// (`affetto-udp`), which has none.
    #[serde(default)]
    pub seed: Option<u64>,
    /// What the PIDF's integrator starts each rollout with: `"mean"` (the
    /// running mean of where homing left it, the default) or `"carry"` (as
    /// homing left it; `start_integrator` module doc).
    #[serde(default)]
    pub start_integrator: StartIntegrator,
    /// The simulated `flow` arm's Coulomb and static seal friction times
    /// this factor (≥ 0; absent: 1, the sourced values of
    /// `plant::affetto::friction`): a study of what stiction costs the
    /// learning (`docs/ilc.md`). Refused for the `smooth` model, whose
    /// friction is its own, and for the robot (`affetto-udp`).
    #[serde(default)]
    pub friction_scale: Option<f64>,
}

fn default_control_hz() -> f64 {
    30.0
}

/// The simulated arm's seed when none is given.
pub const DEFAULT_SEED: u64 = 1;

impl Default for AffettoConfig {
    fn default() -> Self {
        Self {
            model: AffettoModel::default(),
            control_hz: default_control_hz(),
            pidf: None,
            seed: None,
            start_integrator: StartIntegrator::default(),
            friction_scale: None,
        }
    }
}

impl AffettoConfig {
    /// The PIDF gains in force: the given ones, else the model's defaults.
    #[must_use]
    pub fn pidf_gains(&self) -> PidfGains {
        self.pidf.unwrap_or_else(|| PidfGains::of_model(self.model))
    }
}

impl TryFrom<&AffettoConfig> for AffettoRobot {
    type Error = ConfigError;

    /// The arm model with these gains and this rate; an error names the field.
    fn try_from(c: &AffettoConfig) -> Result<Self, ConfigError> {
        // The skill's DMP (k_s = 400) decodes stably while √k_s·Δ < 1, i.e.
        // above 20 Hz.
        if !(c.control_hz.is_finite() && (20.0..=1000.0).contains(&c.control_hz)) {
            return Err(ConfigError::new(
                "control_hz",
                format!(
                    "{} is not in 20–1000 (below 20 Hz the skill's DMP decode is unstable)",
                    c.control_hz
                ),
            ));
        }
        let params = AffettoParams::of_model(c.model);
        let friction = match c.friction_scale {
            None => params.friction,
            Some(_) if c.model != AffettoModel::Flow => {
                return Err(ConfigError::new(
                    "friction_scale",
                    format!(
                        "scales the flow model's seal friction; the {} model's is its own",
                        c.model
                    ),
                ))
            }
            Some(f) if f.is_finite() && f >= 0.0 => params.friction.scaled(f),
            Some(f) => {
                return Err(ConfigError::new(
                    "friction_scale",
                    format!("{f} is not a finite factor ≥ 0"),
                ))
            }
        };
        let pidf = |e: &dyn std::fmt::Display| ConfigError::new("pidf", e.to_string());
        let gains = c.pidf_gains();
        gains.validate().map_err(|e| pidf(&e))?;
        let mut robot = AffettoRobot::new(
            AffettoParams {
                control_period_s: 1.0 / c.control_hz,
                seed: c.seed.unwrap_or(DEFAULT_SEED),
                friction,
                ..params
            },
            gains,
        )
        .map_err(|e| pidf(&e))?;
        robot.homing.integrator = c.start_integrator;
        Ok(robot)
    }
}

/// Affetto over its UDP protocol: the arm model the edge controls, and
/// where the robot is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AffettoUdpConfig {
    /// The arm model: gains, rate, whose defaults (`model`).
    #[serde(default)]
    pub arm: AffettoConfig,
    /// The robot's and this controller's addresses, the sensor time-out.
    #[serde(default)]
    pub udp: UdpSettings,
}

impl TryFrom<&AffettoUdpConfig> for AffettoHardware {
    type Error = ConfigError;

    /// The robot behind UDP; an error names the field (under `arm.`).
    fn try_from(c: &AffettoUdpConfig) -> Result<Self, ConfigError> {
        if c.arm.seed.is_some() {
            return Err(ConfigError::new(
                "arm.seed",
                "seeds the simulated arm's noise; the robot has none".into(),
            ));
        }
        if c.arm.friction_scale.is_some() {
            return Err(ConfigError::new(
                "arm.friction_scale",
                "scales the simulated arm's friction; the robot's is its own".into(),
            ));
        }
        if c.udp.sensor_timeout_ms == 0 {
            return Err(ConfigError::new(
                "udp.sensor_timeout_ms",
                "must be at least 1 ms (0 would fault on every tick)".into(),
            ));
        }
        Ok(AffettoHardware {
            model: AffettoRobot::try_from(&c.arm).map_err(|e| e.under("arm"))?,
            udp: c.udp,
        })
    }
}
