//! The edge's configuration file (`skillmem-edge run --config edge.toml`).
//!
//! ```toml
//! [edge]
//! id = "edge-1"          # name in keys: A–Z a–z 0–9 _ . -
//! plant = "arm2"         # the simulated compliant 2-DOF arm (skillmem_robots::kind)
//! skill = "arm2"         # default: the plant's skill
//! pacing = "realtime"    # or "max" (simulated plants, as fast as the CPU allows)
//!
//! [affetto_udp]          # only used with plant = "affetto-udp"
//! robot = "127.0.0.1:50010"    # the robot listens for command packets here
//! listen = "127.0.0.1:50000"   # sensor packets arrive here
//! sensor_timeout_ms = 200      # silence → valves vented, rollout failed
//!
//! [arm2]                 # plant = "arm2"
//! derivative = "measurement"   # D on the drive's velocity; "error": on q̃̇ − q̇_a
//!
//! [affetto]              # plant = "affetto" or "affetto-udp"
//! control_hz = 30        # the PIDF's rate
//! model = "flow"         # "flow" (the default) or "smooth": the simulated arm's pneumatics
//!                        # (plant = "affetto"), and whose PIDF gains the edge uses (both)
//!
//! [pidf]                 # Affetto's PIDF, per joint (6 values each). No [pidf]: the
//!                        # model's gains (flow: as below; smooth: kp 3, kd 0.4,
//!                        # ki 0.05, kf 0.25, stiff 300); fields left out of a
//!                        # [pidf] take the flow model's, as below:
//! kp = [3, 3, 3, 3, 3, 3]                # kPa per %
//! kd = [0.6, 0.6, 0.6, 0.6, 0.6, 0.6]    # kPa per %/tick (affctrllib's 0.02 per %/s at 30 Hz)
//! ki = [0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
//! kf = [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]
//! stiff_kpa = [400, 400, 400, 400, 400, 400]
//! i_limit_kpa = [200, 200, 200, 200, 200, 200]
//!
//! [realtime]             # only used with pacing = "realtime"
//! priority = 80          # SCHED_FIFO priority, 1–99
//! lock_memory = true     # mlockall
//!
//! [zenoh]
//! mode = "peer"
//! listen = ["tcp/127.0.0.1:7451"]
//! connect = ["tcp/127.0.0.1:7447"]
//! ```
//!
//! Parsed into [`RawEdgeConfig`] (mirrors the file, unknown fields rejected),
//! then validated into [`EdgeConfig`]; errors name the file and the field.

use std::path::Path;

use serde::Deserialize;
use skillmem_shared::config::{field_error, parse_toml, read_error};
use skillmem_shared::msg::NodeId;
use skillmem_transport::ZenohConfig;

use crate::rt::pacing::Pacing;

use skillmem_robots::control::pid::Derivative;
use skillmem_robots::control::pidf::PidfGains;
pub use skillmem_robots::kind::{PlantKind, PlantSettings};
use skillmem_robots::plant::affetto::udp::UdpSettings;
use skillmem_robots::plant::affetto::AffettoModel;
pub use skillmem_shared::config::ConfigError;

/// `[edge]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEdge {
    /// Edge name.
    pub id: String,
    /// Skill name (default: the plant's).
    #[serde(default)]
    pub skill: Option<String>,
    /// Plant.
    #[serde(default = "default_plant")]
    pub plant: PlantKind,
    /// Pacing (default: realtime for a robot behind a network, else max).
    #[serde(default)]
    pub pacing: Option<Pacing>,
}

/// `[realtime]` as written.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeConfig {
    /// SCHED_FIFO priority 1–99.
    #[serde(default = "default_priority")]
    pub priority: u8,
    /// mlockall.
    #[serde(default = "default_true")]
    pub lock_memory: bool,
}

impl Default for RealtimeConfig {
    fn default() -> Self {
        Self {
            priority: default_priority(),
            lock_memory: true,
        }
    }
}

/// `[arm2]` as written.
#[derive(Clone, Copy, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm2Section {
    /// What the PID's D term differentiates: `"measurement"` (the drive's
    /// velocity, the default) or `"error"` (q̃̇ − q̇_a).
    #[serde(default)]
    pub derivative: Derivative,
}

/// `[affetto]` as written.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AffettoSection {
    /// The PIDF's rate, Hz.
    #[serde(default = "default_control_hz")]
    pub control_hz: f64,
    /// `"flow"` (the default) or `"smooth"`: the simulated arm's pneumatics
    /// (`plant = "affetto"`), and whose default PIDF gains the edge runs
    /// (`affetto` and `affetto-udp`).
    #[serde(default)]
    pub model: AffettoModel,
}

impl Default for AffettoSection {
    fn default() -> Self {
        Self {
            control_hz: default_control_hz(),
            model: AffettoModel::default(),
        }
    }
}

fn default_control_hz() -> f64 {
    30.0
}

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEdgeConfig {
    /// `[edge]`.
    pub edge: RawEdge,
    /// `[realtime]`.
    #[serde(default)]
    pub realtime: RealtimeConfig,
    /// `[affetto_udp]`.
    #[serde(default)]
    pub affetto_udp: UdpSettings,
    /// `[affetto]`.
    #[serde(default)]
    pub affetto: AffettoSection,
    /// `[pidf]`; absent: the model's default gains.
    #[serde(default)]
    pub pidf: Option<PidfGains>,
    /// `[arm2]`.
    #[serde(default)]
    pub arm2: Arm2Section,
    /// `[zenoh]`.
    pub zenoh: ZenohConfig,
}

fn default_plant() -> PlantKind {
    PlantKind::Arm2
}
fn default_priority() -> u8 {
    80
}
fn default_true() -> bool {
    true
}

/// A robot behind a network is paced by the wall clock: `max` pacing would
/// send it commands back to back.
pub fn check_pacing(plant: PlantKind, pacing: Pacing) -> Result<(), String> {
    if plant.is_hardware() && pacing == Pacing::Max {
        Err(format!(
            "plant {plant} is a robot: pacing must be \"realtime\" (\"max\" would send it commands back to back)"
        ))
    } else {
        Ok(())
    }
}

/// A validated edge configuration.
#[derive(Clone, Debug)]
pub struct EdgeConfig {
    /// Edge name.
    pub id: NodeId,
    /// Skill name.
    pub skill: NodeId,
    /// Plant.
    pub plant: PlantKind,
    /// Pacing.
    pub pacing: Pacing,
    /// Real-time scheduling requests.
    pub realtime: RealtimeConfig,
    /// What the plant needs beyond its name (the robot's UDP addresses).
    pub plant_settings: PlantSettings,
    /// zenoh.
    pub zenoh: ZenohConfig,
}

impl EdgeConfig {
    /// Validates a parsed file; `path` names it in errors.
    pub fn validate(raw: RawEdgeConfig, path: &str) -> Result<Self, ConfigError> {
        let id =
            NodeId::new(&raw.edge.id).map_err(|e| field_error(path, "edge.id", e.to_string()))?;
        let skill = raw
            .edge
            .skill
            .as_deref()
            .unwrap_or(raw.edge.plant.default_skill());
        let skill =
            NodeId::new(skill).map_err(|e| field_error(path, "edge.skill", e.to_string()))?;
        let pacing = raw.edge.pacing.unwrap_or(if raw.edge.plant.is_hardware() {
            Pacing::Realtime
        } else {
            Pacing::Max
        });
        check_pacing(raw.edge.plant, pacing).map_err(|m| field_error(path, "edge.pacing", m))?;
        let plant_settings = PlantSettings {
            affetto_udp: raw.affetto_udp,
            affetto_model: raw.affetto.model,
            pidf: raw.pidf,
            control_hz: raw.affetto.control_hz,
            derivative: raw.arm2.derivative,
        };
        if let Err(e) = plant_settings.affetto() {
            let field = match e.field {
                "control_hz" => "affetto.control_hz",
                other => other,
            };
            return Err(field_error(path, field, e.message));
        }
        if !(1..=99).contains(&raw.realtime.priority) {
            return Err(field_error(
                path,
                "realtime.priority",
                format!("{} is not in 1–99", raw.realtime.priority),
            ));
        }
        Ok(Self {
            id,
            skill,
            plant: raw.edge.plant,
            pacing,
            realtime: raw.realtime,
            plant_settings,
            zenoh: raw.zenoh,
        })
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, ConfigError> {
        Self::validate(parse_toml(text, path)?, path)
    }

    /// Reads, parses and validates a file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| read_error(&shown, e))?;
        Self::from_toml(&text, &shown)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Any text, and any damage to a valid file: a configuration or an
        /// error that names the file, never a panic.
        #[test]
        fn any_text_is_a_config_or_an_error_naming_the_file(
            text in "\\PC{0,200}",
            cut in 0usize..120,
            junk in "[\\[\\]=\"a-z0-9 \n.]{0,12}",
        ) {
            if let Err(e) = EdgeConfig::from_toml(&text, "fuzz.toml") {
                prop_assert!(e.to_string().contains("fuzz.toml"), "{}", e);
            }
            let good = "[edge]\nid = \"e1\"\npacing = \"max\"\n[zenoh]\nlisten = [\"tcp/127.0.0.1:7451\"]\n";
            let damaged = format!("{}{junk}{}", &good[..cut.min(good.len())], &good[cut.min(good.len())..]);
            if let Err(e) = EdgeConfig::from_toml(&damaged, "fuzz.toml") {
                prop_assert!(e.to_string().contains("fuzz.toml"), "{}", e);
            }
        }
    }

    #[test]
    fn errors_name_the_field_or_the_line() {
        let ok = "[edge]\nid = \"e1\"\n[zenoh]\nlisten = [\"tcp/127.0.0.1:7451\"]\n";
        let c = EdgeConfig::from_toml(ok, "edge.toml").expect("valid");
        assert_eq!((c.id.as_str(), c.pacing), ("e1", Pacing::Max));
        let e = EdgeConfig::from_toml("[edge]\nid = \"a/b\"\n[zenoh]\n", "edge.toml")
            .expect_err("bad id");
        assert!(e.to_string().contains("edge.id"), "{e}");
        let e = EdgeConfig::from_toml("[edge]\nid = \"e\"\nspeed = 3\n[zenoh]\n", "edge.toml")
            .expect_err("unknown");
        assert!(
            e.to_string().contains("speed") && e.to_string().contains("line"),
            "{e}"
        );
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[realtime]\npriority = 0\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("prio");
        assert!(e.to_string().contains("realtime.priority"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto\"\n[pidf]\nkp = [3, 3, nan, 3, 3, 3]\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("NaN gain");
        assert!(e.to_string().contains("pidf"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto\"\n[affetto]\ncontrol_hz = 0\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("rate");
        assert!(e.to_string().contains("affetto.control_hz"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto-udp\"\npacing = \"max\"\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("max pacing of a robot");
        assert!(e.to_string().contains("edge.pacing"), "{e}");
        let c = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto-udp\"\n[zenoh]\n",
            "x.toml",
        )
        .expect("valid");
        assert_eq!(c.pacing, Pacing::Realtime);
        let e = EdgeConfig::from_toml("[edge]\nid = \"e\"\nplant = \"arm9\"\n[zenoh]\n", "x.toml")
            .expect_err("plant");
        assert!(
            e.to_string().contains("arm9") && e.to_string().contains("arm2"),
            "{e}"
        );
    }

    #[test]
    fn the_affetto_model_and_its_gains_come_from_the_file() {
        use skillmem_robots::control::pidf::PidfGains;
        let c = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto\"\n[affetto]\nmodel = \"smooth\"\n[zenoh]\n",
            "x.toml",
        )
        .expect("valid");
        assert_eq!(c.plant_settings.affetto_model, AffettoModel::Smooth);
        assert_eq!(c.plant_settings.pidf_gains(), PidfGains::smooth());
        let c = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto\"\n[zenoh]\n",
            "x.toml",
        )
        .expect("valid");
        assert_eq!(c.plant_settings.affetto_model, AffettoModel::Flow);
        assert_eq!(c.plant_settings.pidf_gains(), PidfGains::default());
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\nplant = \"affetto\"\n[affetto]\nmodel = \"stiff\"\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("unknown model");
        assert!(
            e.to_string().contains("model") && e.to_string().contains("flow"),
            "{e}"
        );
    }
}
