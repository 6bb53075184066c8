//! The skills this learner knows: per skill, its settings ([`SkillSpec`]), how
//! a random training task is drawn, its fixed test set and the unit of its MSE.
//!
//! The service (`serve`, `train`), the demo and the experiments look a skill
//! up by name ([`find`]). A skill names the plant that serves it
//! ([`SkillDef::plant`]), which the in-process experiments use to pick the
//! robot model; the plant names its skill back (`PlantKind::default_skill`,
//! checked below). Robot-specific commands (the paper's figures, arm2's
//! `--derivative`, Affetto's `--model`) name their robot themselves.

pub mod affetto;
pub mod arm2;

use rand_chacha::ChaCha8Rng;
use skillmem_robots::kind::PlantKind;
use skillmem_shared::dmp::{DmpConfig, Lead};
use skillmem_shared::task::Task;
use thiserror::Error;

use crate::skill::SkillSpec;

/// A skill the learner knows.
#[derive(Clone, Copy, Debug)]
pub struct SkillDef {
    /// Name in keys and configurations.
    pub name: &'static str,
    /// The plant that serves it.
    pub plant: PlantKind,
    /// Its settings, with the memory seeded by the argument.
    pub spec: fn(u64) -> SkillSpec,
    /// Draws a random training task.
    pub sample: fn(&mut ChaCha8Rng) -> Task,
    /// The fixed test set of the bootstrapping experiment.
    pub test_set: fn() -> Vec<Task>,
    /// Unit of its tracking MSE.
    pub mse_unit: &'static str,
    /// The test set in words, for reports.
    pub test_set_text: &'static str,
    /// A memory lead of the argument's seconds on this skill's rollouts
    /// ([`skillmem_shared::dmp::Lead`]: their control period and length).
    pub lead: fn(f64) -> Lead,
}

impl SkillDef {
    /// The skill's DMP, with `basis` functions per DOF when set (`--basis`):
    /// the one its θ is encoded with and its runners must decode with.
    #[must_use]
    pub fn dmp(&self, basis: Option<usize>) -> DmpConfig {
        let mut dmp = (self.spec)(0).dmp;
        if let Some(k) = basis {
            dmp.basis = k;
        }
        dmp
    }
}

/// Every skill this build knows.
pub const ALL: [SkillDef; 2] = [arm2::ARM2, affetto::AFFETTO];

/// A skill name this build does not know.
#[derive(Debug, Error, PartialEq, Eq)]
#[error("{0:?} is not a skill this build knows ({known})", known = names())]
pub struct UnknownSkill(pub String);

fn names() -> String {
    ALL.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}

/// The skill called `name`.
pub fn find(name: &str) -> Result<&'static SkillDef, UnknownSkill> {
    ALL.iter()
        .find(|s| s.name == name)
        .ok_or_else(|| UnknownSkill(name.to_string()))
}

/// The skill a plant serves.
pub fn for_plant(plant: PlantKind) -> Result<&'static SkillDef, UnknownSkill> {
    find(plant.default_skill())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A skill's plant serves it by default, and every plant's skill exists.
    #[test]
    fn skills_and_plants_name_each_other() {
        for skill in ALL {
            assert_eq!(skill.plant.default_skill(), skill.name, "{}", skill.name);
            assert_eq!((skill.spec)(0).name, skill.name);
        }
        for plant in PlantKind::ALL {
            assert!(for_plant(plant).is_ok(), "{plant}");
        }
    }
}
