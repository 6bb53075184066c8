//! The learner's configuration file (`skillmem-learner serve|train --config learner.toml`).
//!
//! One skill:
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
//! Several skills in one learner process (deploy/learner-multi.toml): a
//! `[[skill]]` table each, with its own memory directory and session; the
//! learner's `skill`, `memory_dir` and `[session]` are then not given.
//!
//! ```toml
//! [learner]
//! id = "learner-1"
//!
//! [[skill]]
//! name = "arm2"
//! memory_dir = "memory/arm2"
//! [skill.session]
//! samples = 8
//!
//! [[skill]]
//! name = "affetto"
//! memory_dir = "memory/affetto"
//! ```
//!
//! Unknown fields are rejected; errors name the file and the field or line
//! (`skill[1].name`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use skillmem_shared::config::{field_error, parse_toml, read_error};
use skillmem_shared::msg::NodeId;
use skillmem_transport::ZenohConfig;

pub use skillmem_shared::config::ConfigError as LearnerConfigError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLearner {
    id: String,
    #[serde(default)]
    skill: Option<String>,
    #[serde(default)]
    memory_dir: Option<PathBuf>,
}

/// `[[skill]]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSkill {
    name: String,
    #[serde(default)]
    memory_dir: Option<PathBuf>,
    #[serde(default)]
    session: SessionConfig,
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
    session: Option<SessionConfig>,
    #[serde(default)]
    skill: Vec<RawSkill>,
    zenoh: ZenohConfig,
}

/// The skill a file without one serves.
pub const DEFAULT_SKILL: &str = "arm2";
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

/// One skill a learner serves: its memory and its training session.
#[derive(Clone, Debug)]
pub struct SkillConfig {
    /// Skill (one of [`crate::skills::ALL`]).
    pub skill: NodeId,
    /// The durable memory's directory (relative paths: to the working
    /// directory), if any.
    pub memory_dir: Option<PathBuf>,
    /// Training session.
    pub session: SessionConfig,
}

/// A validated learner configuration.
#[derive(Clone, Debug)]
pub struct LearnerConfig {
    /// Learner name.
    pub id: NodeId,
    /// The skills it serves, at least one, each once, each with a memory
    /// directory of its own.
    pub skills: Vec<SkillConfig>,
    /// zenoh.
    pub zenoh: ZenohConfig,
}

impl LearnerConfig {
    /// Parses and validates TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Self, LearnerConfigError> {
        let raw: RawLearnerConfig = parse_toml(text, path)?;
        let id = NodeId::new(&raw.learner.id)
            .map_err(|e| field_error(path, "learner.id", e.to_string()))?;
        let skills = if raw.skill.is_empty() {
            vec![(
                "learner".to_string(),
                RawSkill {
                    name: raw.learner.skill.unwrap_or_else(|| DEFAULT_SKILL.into()),
                    memory_dir: raw.learner.memory_dir,
                    session: raw.session.unwrap_or_default(),
                },
            )]
        } else {
            for (given, field) in [
                (raw.learner.skill.is_some(), "learner.skill"),
                (raw.learner.memory_dir.is_some(), "learner.memory_dir"),
                (raw.session.is_some(), "session"),
            ] {
                if given {
                    return Err(field_error(
                        path,
                        field,
                        "with [[skill]] tables each skill gives its own (name, memory_dir, [skill.session])",
                    ));
                }
            }
            raw.skill
                .into_iter()
                .enumerate()
                .map(|(i, s)| (format!("skill[{i}]"), s))
                .collect()
        };
        let mut out: Vec<SkillConfig> = Vec::new();
        for (at, s) in skills {
            let name_field = if at == "learner" {
                "learner.skill".to_string()
            } else {
                format!("{at}.name")
            };
            let skill =
                NodeId::new(&s.name).map_err(|e| field_error(path, &*name_field, e.to_string()))?;
            if let Err(e) = crate::skills::find(skill.as_str()) {
                return Err(field_error(path, name_field, e.to_string()));
            }
            let session_field = if at == "learner" {
                "session".to_string()
            } else {
                format!("{at}.session")
            };
            if s.session.min_edges == 0 {
                return Err(field_error(
                    path,
                    format!("{session_field}.min_edges"),
                    "must be at least 1",
                ));
            }
            let dir_field = if at == "learner" {
                "learner.memory_dir".to_string()
            } else {
                format!("{at}.memory_dir")
            };
            if s.memory_dir
                .as_ref()
                .is_some_and(|d| d.as_os_str().is_empty())
            {
                return Err(field_error(path, dir_field, "is empty"));
            }
            if out.iter().any(|o| o.skill == skill) {
                return Err(field_error(
                    path,
                    name_field,
                    format!("{skill} is served twice"),
                ));
            }
            if let Some(d) = &s.memory_dir {
                if out.iter().any(|o| o.memory_dir.as_ref() == Some(d)) {
                    return Err(field_error(
                        path,
                        dir_field,
                        format!("{} is another skill's memory directory", d.display()),
                    ));
                }
            }
            out.push(SkillConfig {
                skill,
                memory_dir: s.memory_dir,
                session: s.session,
            });
        }
        Ok(Self {
            id,
            skills: out,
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
        assert_eq!(ok.skills.len(), 1);
        assert_eq!(ok.skills[0].session.samples, 8);
        assert_eq!(ok.skills[0].skill.as_str(), DEFAULT_SKILL);
    }

    #[test]
    fn several_skills_each_with_its_memory_and_session() {
        let two = "[learner]\nid = \"l\"\n[[skill]]\nname = \"arm2\"\nmemory_dir = \"m/a\"\n[skill.session]\nsamples = 3\n[[skill]]\nname = \"affetto\"\nmemory_dir = \"m/b\"\n[zenoh]\n";
        let c = LearnerConfig::from_toml(two, "l.toml").expect("valid");
        let names: Vec<&str> = c.skills.iter().map(|s| s.skill.as_str()).collect();
        assert_eq!(names, ["arm2", "affetto"]);
        assert_eq!(
            (c.skills[0].session.samples, c.skills[1].session.samples),
            (3, 8)
        );
        let err = |text: &str| {
            LearnerConfig::from_toml(text, "l.toml")
                .expect_err("refused")
                .to_string()
        };
        let e = err(&two.replace("\"affetto\"", "\"arm2\""));
        assert!(e.contains("skill[1].name") && e.contains("twice"), "{e}");
        let e = err(&two.replace("m/b", "m/a"));
        assert!(e.contains("skill[1].memory_dir"), "{e}");
        let e = err(&two.replace("\"affetto\"", "\"no-such-skill\""));
        assert!(e.contains("skill[1].name"), "{e}");
        let e = err(&two.replace("id = \"l\"\n", "id = \"l\"\nskill = \"arm2\"\n"));
        assert!(e.contains("learner.skill"), "{e}");
        let e = err(&two.replace("samples = 3", "min_edges = 0"));
        assert!(e.contains("skill[0].session.min_edges"), "{e}");
    }
}
