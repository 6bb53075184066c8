//! Commands of the `skillmem-learner` binary that live in their own module:
//! each an `Args` struct (clap) with a `run` method.

pub mod ilc;
pub mod memory;
pub mod plant;

use skillmem_lab::experiment::local;
use skillmem_lab::runner::RolloutRunner;
use skillmem_lab::skills::{self, SkillDef};
use skillmem_robots::kind::{PlantKind, PlantSettings};
use skillmem_robots::plant::affetto::AffettoModel;

/// One in-process runner of `plant`'s skill, with Affetto's `model` (its
/// pneumatics, and its PIDF gains for `affetto-udp` too); also what it is,
/// in words, for reports.
pub struct PlantRunner {
    /// The plant's skill.
    pub skill: &'static SkillDef,
    /// "affetto, flow model" and the like.
    pub what: String,
    /// The runner.
    pub runner: Box<dyn RolloutRunner + Send>,
}

impl PlantRunner {
    /// The runner of `plant` (`model` is refused for a plant other than Affetto's).
    pub fn new(plant: PlantKind, model: Option<AffettoModel>) -> anyhow::Result<Self> {
        let (skill, what, make) = Self::factory(plant, model)?;
        Ok(Self {
            skill,
            what,
            runner: make(),
        })
    }

    /// [`PlantRunner::new`]'s parts, with a factory of runners (one per thread).
    pub fn factory(
        plant: PlantKind,
        model: Option<AffettoModel>,
    ) -> anyhow::Result<(
        &'static SkillDef,
        String,
        Box<local::RunnerFactory<'static>>,
    )> {
        anyhow::ensure!(
            model.is_none() || plant.default_skill() == "affetto",
            "--model is Affetto's (--plant affetto or affetto-udp), not {plant}'s"
        );
        let skill = skills::for_plant(plant)?;
        let model = model.unwrap_or_default();
        let settings = PlantSettings {
            affetto_model: model,
            ..PlantSettings::default()
        };
        let what = match plant {
            PlantKind::Affetto => format!("affetto, {model} model"),
            PlantKind::AffettoUdp => format!("affetto-udp, the {model} model's PIDF gains"),
            other => other.to_string(),
        };
        Ok((
            skill,
            what,
            local::factory(plant, &settings, (skill.spec)(0).dmp),
        ))
    }
}
