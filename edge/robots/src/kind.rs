//! The plants an edge can drive: the registry.
//!
//! [`PlantKind`] is a plant's name (`--plant arm2` on a command line, `kind
//! = "arm2"` in an edge's `[plant]` table; an unknown name is an error that
//! lists the known ones); [`PlantConfig`] is its settings, one variant per
//! plant holding the configuration type of its robot module
//! (`robot/<name>/config.rs`), turned into the validated robot with
//! `TryFrom`. Adding a robot is its module plus one line or arm in each of
//! this file's registries (ARCHITECTURE.md, "Adding a robot").

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::robot::affetto::config::{AffettoConfig, AffettoUdpConfig};
use crate::robot::affetto::{AffettoHardware, AffettoRobot};
use crate::robot::arm2::config::Arm2Config;
use crate::robot::arm2::Arm2Robot;
use crate::robot::Robot;

/// A plant's settings as an edge's configuration gives them (`[plant]`,
/// tagged by `kind`): one variant per plant, each its robot module's
/// configuration type. [`PlantConfig::visit`] builds the validated robot
/// (`TryFrom`) or names the field that is wrong; nothing falls back to a
/// default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantConfig {
    /// `kind = "arm2"`.
    Arm2(Arm2Config),
    /// `kind = "affetto"`.
    Affetto(AffettoConfig),
    /// `kind = "affetto-udp"`.
    AffettoUdp(AffettoUdpConfig),
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self::of(PlantKind::Arm2)
    }
}

impl PlantConfig {
    /// The settings a plant of `kind` has when none are given.
    #[must_use]
    pub fn of(kind: PlantKind) -> Self {
        match kind {
            PlantKind::Arm2 => Self::Arm2(Arm2Config::default()),
            PlantKind::Affetto => Self::Affetto(AffettoConfig::default()),
            PlantKind::AffettoUdp => Self::AffettoUdp(AffettoUdpConfig::default()),
        }
    }

    /// The settings of a plant of `kind` from `d` (the `[plant]` table
    /// without its `kind`): each kind's own type, so that an error names
    /// the field it is in.
    pub fn deserialize_kind<'de, D: serde::Deserializer<'de>>(
        kind: PlantKind,
        d: D,
    ) -> Result<Self, D::Error> {
        Ok(match kind {
            PlantKind::Arm2 => Self::Arm2(Arm2Config::deserialize(d)?),
            PlantKind::Affetto => Self::Affetto(AffettoConfig::deserialize(d)?),
            PlantKind::AffettoUdp => Self::AffettoUdp(AffettoUdpConfig::deserialize(d)?),
        })
    }

    /// Which plant these are the settings of.
    #[must_use]
    pub fn kind(&self) -> PlantKind {
        match self {
            Self::Arm2(_) => PlantKind::Arm2,
            Self::Affetto(_) => PlantKind::Affetto,
            Self::AffettoUdp(_) => PlantKind::AffettoUdp,
        }
    }

    /// Calls `visitor` with the robot these settings make, or says which
    /// field is wrong.
    pub fn visit<V: RobotVisitor>(&self, visitor: V) -> Result<V::Output, ConfigError> {
        Ok(match self {
            Self::Arm2(c) => visitor.visit(Arm2Robot::try_from(c)?),
            Self::Affetto(c) => visitor.visit(AffettoRobot::try_from(c)?),
            Self::AffettoUdp(c) => visitor.visit(AffettoHardware::try_from(c)?),
        })
    }

    /// Checks the settings without building anything to keep.
    pub fn validate(&self) -> Result<(), ConfigError> {
        struct Check;
        impl RobotVisitor for Check {
            type Output = ();
            fn visit<R: Robot>(self, _: R) {}
        }
        self.visit(Check)
    }

    /// The Affetto arm's settings (`affetto`, and `affetto-udp`'s `arm`).
    #[must_use]
    pub fn affetto_arm(&self) -> Option<&AffettoConfig> {
        match self {
            Self::Affetto(c) => Some(c),
            Self::AffettoUdp(c) => Some(&c.arm),
            _ => None,
        }
    }

    /// [`PlantConfig::affetto_arm`], to change.
    pub fn affetto_arm_mut(&mut self) -> Option<&mut AffettoConfig> {
        match self {
            Self::Affetto(c) => Some(c),
            Self::AffettoUdp(c) => Some(&mut c.arm),
            _ => None,
        }
    }
}

/// A plant setting that cannot be used, with the field it is in (relative
/// to the `[plant]` table).
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("{field}: {message}")]
pub struct ConfigError {
    /// The field, e.g. `control_hz` or `arm.pidf`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl ConfigError {
    /// An error in `field`.
    #[must_use]
    pub fn new(field: &str, message: String) -> Self {
        Self {
            field: field.to_string(),
            message,
        }
    }

    /// The same error, its field inside the table `table`.
    #[must_use]
    pub fn under(self, table: &str) -> Self {
        Self {
            field: format!("{table}.{}", self.field),
            message: self.message,
        }
    }
}

/// Code generic over the robot, called with the robot model of a
/// [`PlantConfig`] ([`PlantConfig::visit`]): how a process that is generic over
/// [`Robot`] starts from a name in its configuration.
pub trait RobotVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the robot model.
    fn visit<R: Robot>(self, robot: R) -> Self::Output;
}

/// A plant an edge can drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// The simulated compliant 2-DOF arm ([`crate::plant::arm2`]).
    Arm2,
    /// The simulated 6-DOF pneumatic arm of Affetto ([`crate::plant::affetto`]).
    Affetto,
    /// Affetto (or `skillmem-edge affetto-sim`) over its UDP protocol.
    AffettoUdp,
}

impl PlantKind {
    /// Every kind, in the order help texts list them.
    pub const ALL: [Self; 3] = [Self::Arm2, Self::Affetto, Self::AffettoUdp];

    /// Every kind's name, comma-separated (for messages and help).
    #[must_use]
    pub fn names() -> String {
        Self::ALL
            .iter()
            .map(|k| k.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The name used in configurations and on command lines.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Arm2 => "arm2",
            Self::Affetto => "affetto",
            Self::AffettoUdp => "affetto-udp",
        }
    }

    /// True for a plant that is a real robot (or its stand-in) behind a
    /// network: it must be paced by the wall clock.
    #[must_use]
    pub fn is_hardware(self) -> bool {
        matches!(self, Self::AffettoUdp)
    }

    /// The skill this plant serves by default.
    #[must_use]
    pub fn default_skill(self) -> &'static str {
        match self {
            Self::Arm2 => "arm2",
            Self::Affetto | Self::AffettoUdp => "affetto",
        }
    }
}

impl fmt::Display for PlantKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown plant name.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("unknown plant {0:?} (known: {known})", known = known())]
pub struct UnknownPlant(pub String);

fn known() -> String {
    PlantKind::names()
}

impl FromStr for PlantKind {
    type Err = UnknownPlant;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PlantKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownPlant(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_are_listed() {
        for k in PlantKind::ALL {
            assert_eq!(k.name().parse::<PlantKind>(), Ok(k));
        }
        let e = "no-such-plant".parse::<PlantKind>().expect_err("unknown");
        assert!(e.to_string().contains("arm2"), "{e}");
    }
}
