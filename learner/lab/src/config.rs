//! The learner's configuration file (`skillmem-learner serve|train --config learner.toml`).
//!
//! ```toml
//! [learner]
//! id = "learner-1"        # name in keys: A–Z a–z 0–9 _ . -
//! skill = "arm2"
//! memory_dir = "/var/lib/skillmem/arm2"   # optional: the durable memory
//!
//! [session]               # used by `train`
//! samples = 8
//! seed = 1
//! min_edges = 1
//! wait_s = 60
//!
//! [zenoh]
//! mode = "peer"
//! listen = ["tcp/127.0.0.1:7447"]
//! ```
//!
//! Unknown fields are rejected; errors name the file and the field or line.

use std::path::Path;

use serde::Deserialize;
use skillmem_shared::config::{field_error, parse_toml, read_error};
use skillmem_shared::msg::NodeId;
use skillmem_transport::ZenohConfig;

pub use skillmem_shared::config::ConfigError as LearnerConfigError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLearner {
    id: String,
    #[serde(default = "default_skill")]
    skill: String,
    #[serde(default)]
    memory_dir: Option<std::path::PathBuf>,
}

/// `[session]`.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionConfig {
    /// Training samples.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Seed of tasks and memory.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Edges to wait for.
    #[serde(default = "default_min_edges")]
    pub min_edges: usize,
    /// How long to wait for them, s.
    #[serde(default = "default_wait")]
    pub wait_s: u64,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            samples: default_samples(),
            seed: default_seed(),
            min_edges: default_min_edges(),
            wait_s: default_wait(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLearnerConfig {
    learner: RawLearner,
    #[serde(default)]
    session: SessionConfig,
    zenoh: ZenohConfig,
}

fn default_skill() -> String {
    "arm2".into()
}
fn default_samples() -> usize {
    8
}
fn default_seed() -> u64 {
    1
}
fn default_min_edges() -> usize {
    1
}
fn default_wait() -> u64 {
    60
}

/// A validated learner configuration.
#[derive(Clone, Debug)]
pub struct LearnerConfig {
    /// Learner name.
    pub id: NodeId,
    /// Skill (one of [`crate::skills::ALL`]).
    pub skill: NodeId,
    /// Training session.
    pub session: SessionConfig,
    /// The durable memory's directory (relative paths: to the working
    /// directory), if any.
    pub memory_dir: Option<std::path::PathBuf>,
    /// zenoh.
    pub zenoh: ZenohConfig,
}

impl LearnerConfig {
    /// Parses and validates TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, LearnerConfigError> {
        let raw: RawLearnerConfig = parse_toml(text, path)?;
        let id = NodeId::new(&raw.learner.id)
            .map_err(|e| field_error(path, "learner.id", e.to_string()))?;
        let skill = NodeId::new(&raw.learner.skill)
            .map_err(|e| field_error(path, "learner.skill", e.to_string()))?;
        if let Err(e) = crate::skills::find(skill.as_str()) {
            return Err(field_error(path, "learner.skill", e.to_string()));
        }
        if raw.session.min_edges == 0 {
            return Err(field_error(path, "session.min_edges", "must be at least 1"));
        }
        if raw
            .learner
            .memory_dir
            .as_ref()
            .is_some_and(|d| d.as_os_str().is_empty())
        {
            return Err(field_error(path, "learner.memory_dir", "is empty"));
        }
        Ok(Self {
            id,
            skill,
            session: raw.session,
            memory_dir: raw.learner.memory_dir,
            zenoh: raw.zenoh,
        })
    }

    /// Reads, parses and validates a file.
    pub fn load(path: &Path) -> Result<Self, LearnerConfigError> {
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
            cut in 0usize..90,
            junk in "[\\[\\]=\"a-z0-9 \n._]{0,12}",
        ) {
            if let Err(e) = LearnerConfig::from_toml(&text, "fuzz.toml") {
                prop_assert!(e.to_string().contains("fuzz.toml"), "{}", e);
            }
            let good = "[learner]\nid = \"l\"\nmemory_dir = \"m\"\n[session]\nsamples = 3\n[zenoh]\n";
            let damaged = format!("{}{junk}{}", &good[..cut.min(good.len())], &good[cut.min(good.len())..]);
            if let Err(e) = LearnerConfig::from_toml(&damaged, "fuzz.toml") {
                prop_assert!(e.to_string().contains("fuzz.toml"), "{}", e);
            }
        }
    }

    #[test]
    fn rejects_unknown_fields_and_bad_values_naming_them() {
        let e = LearnerConfig::from_toml("[learner]\nid = \"l\"\nfoo = 1\n[zenoh]\n", "l.toml")
            .expect_err("unknown");
        assert!(e.to_string().contains("foo"), "{e}");
        let e =
            LearnerConfig::from_toml("[learner]\nid = \"l\"\nskill = \"x\"\n[zenoh]\n", "l.toml")
                .expect_err("skill");
        assert!(e.to_string().contains("learner.skill"), "{e}");
        let ok =
            LearnerConfig::from_toml("[learner]\nid = \"l\"\n[zenoh]\n", "l.toml").expect("valid");
        assert_eq!(ok.session.samples, 8);
    }
}
