//! arm2's settings in an edge's configuration (`[plant] kind = "arm2"`).
//!
//! ```toml
//! [plant]
//! kind = "arm2"
//! derivative = "measurement"   # D on the drive's velocity; "error": on q̃̇ − q̇_a
//! ```

use serde::{Deserialize, Serialize};

use super::Arm2Robot;
use crate::control::pid::Derivative;
use crate::kind::ConfigError;

/// What arm2 takes from the configuration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm2Config {
    /// What the PID's D term differentiates: `"measurement"` (the drive's
    /// velocity, the default) or `"error"` (q̃̇ − q̇_a).
    #[serde(default)]
    pub derivative: Derivative,
}

impl TryFrom<&Arm2Config> for Arm2Robot {
    type Error = ConfigError;

    /// The default arm with the configured PID law (nothing to refuse).
    fn try_from(c: &Arm2Config) -> Result<Self, ConfigError> {
        Ok(Arm2Robot {
            derivative: c.derivative,
            ..Arm2Robot::default()
        })
    }
}
