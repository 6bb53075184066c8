//! The commands of the `skillmem-learner` binary, one module each: an
//! `Args` struct (clap) with a `run` method; `main.rs` is the tree and the
//! dispatch.

pub mod bench;
mod bench_run;
pub mod bootstrap;
pub mod demo;
pub mod experiment;
pub mod figures;
pub mod ilc;
pub mod memory;
pub mod memory_dir;
pub mod paper;
pub mod plant;
pub mod service;
pub mod view;

use skillmem_lab::experiment::local;
use skillmem_lab::runner::RolloutRunner;
use skillmem_lab::skills::{self, SkillDef};
use skillmem_robots::kind::{PlantConfig, PlantKind};
use skillmem_robots::plant::affetto::AffettoModel;

/// One in-process runner of `plant`'s skill, with Affetto's `model` (its
/// pneumatics, and its PIDF gains for `affetto-udp` too) and the simulated
/// arm's `seed`; also what it is, in words, for reports.
pub struct PlantRunner {
    /// The plant's skill.
    pub skill: &'static SkillDef,
    /// "affetto, flow model" and the like.
    pub what: String,
    /// The runner.
    pub runner: Box<dyn RolloutRunner + Send>,
}

impl PlantRunner {
    /// The runner of `plant` (`model` and `seed` are refused for a plant
    /// other than Affetto's, `seed` for the robot), decoding θ with the
    /// skill's DMP or `basis` functions per DOF.
    pub fn new(
        plant: PlantKind,
        model: Option<AffettoModel>,
        seed: Option<u64>,
        basis: Option<usize>,
    ) -> anyhow::Result<Self> {
        let (skill, what, make) = Self::factory(plant, model, seed, basis)?;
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
        seed: Option<u64>,
        basis: Option<usize>,
    ) -> anyhow::Result<(
        &'static SkillDef,
        String,
        Box<local::RunnerFactory<'static>>,
    )> {
        anyhow::ensure!(
            model.is_none() || plant.default_skill() == "affetto",
            "--model is Affetto's (--plant affetto or affetto-udp), not {plant}'s"
        );
        anyhow::ensure!(
            seed.is_none() || plant == PlantKind::Affetto,
            "--plant-seed seeds the simulated Affetto (--plant affetto), not {plant}"
        );
        let skill = skills::for_plant(plant)?;
        let model = model.unwrap_or_default();
        let mut config = PlantConfig::of(plant);
        if let Some(arm) = config.affetto_arm_mut() {
            arm.model = model;
            arm.seed = seed;
        }
        let what = match (plant, seed) {
            (PlantKind::Affetto, Some(s)) => format!("affetto, {model} model, plant seed {s}"),
            (PlantKind::Affetto, None) => format!("affetto, {model} model"),
            (PlantKind::AffettoUdp, _) => format!("affetto-udp, the {model} model's PIDF gains"),
            (other, _) => other.to_string(),
        };
        Ok((skill, what, local::factory(&config, skill.dmp(basis))?))
    }
}

/// A figure's `--plant`, when given, must be the plant of its skill.
pub fn check_plant(figure: &str, want: PlantKind, given: Option<PlantKind>) -> anyhow::Result<()> {
    match given {
        Some(p) if p != want => anyhow::bail!(
            "{figure} is the {} skill's figure; --plant {p} is not its plant ({want})",
            want.default_skill()
        ),
        _ => Ok(()),
    }
}

/// arm2's `--load`, 0–2 kg.
pub fn check_load(load: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        (0.0..=2.0).contains(&load),
        "--load {load} kg is outside 0–2 kg"
    );
    Ok(())
}

/// A list flag's values, else its default at full or `--quick` size.
pub fn given_or<T: Clone>(given: Vec<T>, quick: bool, full: &[T], small: &[T]) -> Vec<T> {
    match (given.is_empty(), quick) {
        (false, _) => given,
        (true, true) => small.to_vec(),
        (true, false) => full.to_vec(),
    }
}
