//! The edge's configuration file (`skillmem-edge run --config edge.toml`).
//!
//! ```toml
//! [edge]
//! id = "edge-1"          # name in keys: A–Z a–z 0–9 _ . -
//! skill = "arm2"         # default: the plant's skill
//! pacing = "realtime"    # or "max" (simulated plants, as fast as the CPU allows)
//!
//! [plant]                # default: kind = "arm2" with its defaults
//! kind = "arm2"          # arm2, affetto or affetto-udp (skillmem_robots::kind)
//! derivative = "measurement"   # arm2: D on the drive's velocity; "error": on q̃̇ − q̇_a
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
//! `[plant]` holds the settings of its `kind`, each robot's own type
//! (`skillmem_robots::robot::arm2::config`, `…::affetto::config`: the
//! simulated arm's `model`, `control_hz`, `seed`, `start_integrator`,
//! `friction_scale` and `[plant.pidf]`; the robot's
//! `[plant.arm]` and `[plant.udp]`); deploy/ has one file per plant.
//!
//! Parsed into [`RawEdgeConfig`] (mirrors the file, unknown fields rejected),
//! then validated into [`EdgeConfig`]; errors name the file and the field.

use std::path::Path;

use serde::Deserialize;
use skillmem_shared::config::{field_error, parse_toml, read_error};
use skillmem_shared::msg::NodeId;
use skillmem_transport::ZenohConfig;

use crate::rt::pacing::Pacing;

pub use skillmem_robots::kind::{PlantConfig, PlantKind};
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

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEdgeConfig {
    /// `[edge]`.
    pub edge: RawEdge,
    /// `[realtime]`.
    #[serde(default)]
    pub realtime: RealtimeConfig,
    /// `[plant]`: its `kind` and that plant's settings (absent: arm2's
    /// defaults); read by [`PlantConfig::deserialize_kind`] once the kind
    /// is known, so that errors name the field.
    #[serde(default)]
    pub plant: Option<toml::Table>,
    /// `[zenoh]`.
    pub zenoh: ZenohConfig,
}

fn default_priority() -> u8 {
    80
}
fn default_true() -> bool {
    true
}

/// `[plant]` as written: its `kind`, then the rest as that plant's settings.
fn plant_config(table: Option<toml::Table>, path: &str) -> Result<PlantConfig, ConfigError> {
    let Some(mut table) = table else {
        return Ok(PlantConfig::default());
    };
    let kind = match table.remove("kind") {
        None => {
            return Err(field_error(
                path,
                "plant.kind",
                format!("missing ({})", PlantKind::names()),
            ))
        }
        Some(toml::Value::String(name)) => name
            .parse::<PlantKind>()
            .map_err(|e| field_error(path, "plant.kind", e.to_string()))?,
        Some(other) => {
            return Err(field_error(
                path,
                "plant.kind",
                format!("a plant's name (a string), not a {}", other.type_str()),
            ))
        }
    };
    PlantConfig::deserialize_kind(kind, toml::Value::Table(table.clone())).map_err(|e| {
        // The error of a value does not name its key: the first key that
        // fails on its own (every setting has a default) is the one.
        let key = table.iter().find_map(|(k, v)| {
            let one = toml::Table::from_iter([(k.clone(), v.clone())]);
            PlantConfig::deserialize_kind(kind, toml::Value::Table(one))
                .is_err()
                .then(|| k.clone())
        });
        let field = key.map_or_else(|| "plant".to_string(), |k| format!("plant.{k}"));
        field_error(path, field, format!("{} (kind = \"{kind}\")", e.message()))
    })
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
    /// The plant and its settings (validated).
    pub plant: PlantConfig,
    /// Pacing.
    pub pacing: Pacing,
    /// Real-time scheduling requests.
    pub realtime: RealtimeConfig,
    /// zenoh.
    pub zenoh: ZenohConfig,
}

impl EdgeConfig {
    /// Validates a parsed file; `path` names it in errors.
    pub fn validate(raw: RawEdgeConfig, path: &str) -> Result<Self, ConfigError> {
        let id =
            NodeId::new(&raw.edge.id).map_err(|e| field_error(path, "edge.id", e.to_string()))?;
        let plant = plant_config(raw.plant, path)?;
        let kind = plant.kind();
        let skill = raw.edge.skill.as_deref().unwrap_or(kind.default_skill());
        let skill =
            NodeId::new(skill).map_err(|e| field_error(path, "edge.skill", e.to_string()))?;
        let pacing = raw.edge.pacing.unwrap_or(if kind.is_hardware() {
            Pacing::Realtime
        } else {
            Pacing::Max
        });
        check_pacing(kind, pacing).map_err(|m| field_error(path, "edge.pacing", m))?;
        plant
            .validate()
            .map_err(|e| field_error(path, format!("plant.{}", e.field), e.message))?;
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
            plant,
            pacing,
            realtime: raw.realtime,
            zenoh: raw.zenoh,
        })
    }

    /// Parses and validates TOML text.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, ConfigError> {
        let raw = parse_toml(text, path).map_err(|e| match e {
            // The layout before the [plant] table: say what replaced it.
            ConfigError::Parse { path, message } if message.contains("unknown field `plant`") => {
                ConfigError::Parse {
                    path,
                    message: format!(
                        "{message}\nthe plant is a table of its own: [plant] kind = \"arm2\" (deploy/edge-sim.toml)"
                    ),
                }
            }
            other => other,
        })?;
        Self::validate(raw, path)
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
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto\"\n[plant.pidf]\nkp = [3, 3, nan, 3, 3, 3]\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("NaN gain");
        assert!(e.to_string().contains("plant.pidf"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto\"\ncontrol_hz = 0\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("rate");
        assert!(e.to_string().contains("plant.control_hz"), "{e}");
        // The robot's arm model is checked the same, the field under `arm`.
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto-udp\"\n[plant.arm]\ncontrol_hz = 5\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("rate");
        assert!(e.to_string().contains("plant.arm.control_hz"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto-udp\"\n[plant.udp]\nsensor_timeout_ms = 0\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("no time-out");
        assert!(e.to_string().contains("plant.udp.sensor_timeout_ms"), "{e}");
        // The simulated arm takes a seed; the robot has none.
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto-udp\"\n[plant.arm]\nseed = 2\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("a robot's seed");
        assert!(e.to_string().contains("plant.arm.seed"), "{e}");
        // A setting of another plant is refused, not ignored.
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"arm2\"\ncontrol_hz = 30\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("arm2 has no rate");
        assert!(e.to_string().contains("control_hz"), "{e}");
        // The old layout (plant = "…" in [edge]) is refused with the field named.
        let e = EdgeConfig::from_toml("[edge]\nid = \"e\"\nplant = \"arm2\"\n[zenoh]\n", "x.toml")
            .expect_err("old layout");
        assert!(e.to_string().contains("plant"), "{e}");
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\npacing = \"max\"\n[plant]\nkind = \"affetto-udp\"\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("max pacing of a robot");
        assert!(e.to_string().contains("edge.pacing"), "{e}");
        let c = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"affetto-udp\"\n[zenoh]\n",
            "x.toml",
        )
        .expect("valid");
        assert_eq!(c.pacing, Pacing::Realtime);
        let e = EdgeConfig::from_toml(
            "[edge]\nid = \"e\"\n[plant]\nkind = \"arm9\"\n[zenoh]\n",
            "x.toml",
        )
        .expect_err("plant");
        assert!(
            e.to_string().contains("arm9") && e.to_string().contains("arm2"),
            "{e}"
        );
    }

    /// An edge file whose `[plant]` is `kind = "affetto"` and `settings`.
    fn affetto(settings: &str) -> Result<EdgeConfig, ConfigError> {
        EdgeConfig::from_toml(
            &format!("[edge]\nid = \"e\"\n[plant]\nkind = \"affetto\"\n{settings}[zenoh]\n"),
            "x.toml",
        )
    }

    #[test]
    fn the_affetto_model_and_its_gains_come_from_the_file() {
        use skillmem_robots::control::pidf::PidfGains;
        use skillmem_robots::plant::affetto::AffettoModel;
        use skillmem_robots::robot::affetto::StartIntegrator;
        let arm = |settings: &str| {
            *affetto(settings)
                .expect("valid")
                .plant
                .affetto_arm()
                .expect("affetto")
        };
        let smooth = arm("model = \"smooth\"\n");
        assert_eq!(smooth.model, AffettoModel::Smooth);
        assert_eq!(smooth.pidf_gains(), PidfGains::smooth());
        let default = arm("");
        assert_eq!(default.model, AffettoModel::Flow);
        assert_eq!(default.pidf_gains(), PidfGains::default());
        assert_eq!(default.seed, None);
        assert_eq!(default.friction_scale, None);
        assert_eq!(arm("seed = 7\n").seed, Some(7));
        assert_eq!(
            arm("start_integrator = \"mean\"\n").start_integrator,
            StartIntegrator::Mean
        );
        assert_eq!(arm("friction_scale = 0.5\n").friction_scale, Some(0.5));
        let refused = |settings: &str, field: &str| {
            let e = affetto(settings).expect_err(settings);
            let text = e.to_string();
            assert!(text.contains(field) && text.contains("x.toml"), "{text}");
            text
        };
        refused("start_integrator = \"reset\"\n", "start_integrator");
        refused("friction_scale = -1.0\n", "plant.friction_scale");
        let e = refused("model = \"stiff\"\n", "model");
        assert!(e.contains("flow"), "{e}");
    }
}
