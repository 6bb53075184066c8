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
use skillmem_robots::robot::affetto::StartIntegrator;

/// One in-process runner of `plant`'s skill, with the simulated Affetto's
/// settings ([`ArmArgs`]); also what it is, in words, for reports.
pub struct PlantRunner {
    /// The plant's skill.
    pub skill: &'static SkillDef,
    /// "affetto, flow model" and the like.
    pub what: String,
    /// The runner.
    pub runner: Box<dyn RolloutRunner + Send>,
}

/// The ILC's delay method, for the commands that run ILC.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct DelayArgs {
    /// Which delay the ILC uses: probe (Affetto: where its delay probe's
    /// deconvolved pulse response peaks, the loop's delay; the smooth
    /// model's setting), probe-correlation (Affetto: the lag at which the
    /// probe's bump and its response correlate best) or cross-correlation
    /// (measured between each task's first two rollouts) [default: the
    /// skill's, Affetto probe-correlation, arm2 cross-correlation].
    #[arg(long, value_name = "METHOD")]
    pub delay_method: Option<skillmem_lab::delay::DelayMethod>,
}

impl DelayArgs {
    /// Refuses a method the skill cannot use (a probe without a probe task).
    pub fn check(&self, spec: &skillmem_lab::skill::SkillSpec) -> anyhow::Result<()> {
        match self.delay_method {
            Some(m) => skillmem_lab::experiment::set_delay_method(&mut spec.clone(), m),
            None => Ok(()),
        }
    }
}

/// The simulated Affetto's settings a command may change, each refused for
/// a plant it does not apply to.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct ArmArgs {
    /// affetto: the simulated arm's pneumatics and its PIDF gains, flow or
    /// smooth; affetto-udp: whose PIDF gains the edge runs [default: flow].
    #[arg(long)]
    pub model: Option<AffettoModel>,
    /// affetto: the seed of the simulated arm's noise and delays, e.g. to
    /// see how far a run scatters from draw to draw [default: 1].
    #[arg(long, value_name = "S")]
    pub plant_seed: Option<u64>,
    /// affetto, affetto-udp: what the PIDF's integrator starts each rollout
    /// with, mean (the running mean of where homing left it: a more
    /// repeatable start) or carry (as homing left it, the paper's
    /// controller) [default: mean].
    #[arg(long, value_name = "RULE")]
    pub start_integrator: Option<StartIntegrator>,
    /// affetto, flow model: the simulated arm's Coulomb and static seal
    /// friction times F (0: no Coulomb or static friction; the viscous
    /// stays), to see what stiction costs the learning [default: 1, the
    /// sourced friction].
    #[arg(long, value_name = "F")]
    pub friction_scale: Option<f64>,
}

impl ArmArgs {
    /// Only `model`.
    #[must_use]
    pub fn model(model: Option<AffettoModel>) -> Self {
        Self {
            model,
            ..Self::default()
        }
    }

    /// True when any setting is given.
    #[must_use]
    pub fn any(&self) -> bool {
        self.model.is_some()
            || self.plant_seed.is_some()
            || self.start_integrator.is_some()
            || self.friction_scale.is_some()
    }

    /// Refuses a setting `plant` does not have.
    pub fn check(&self, plant: PlantKind) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.model.is_none() || plant.default_skill() == "affetto",
            "--model is Affetto's (--plant affetto or affetto-udp), not {plant}'s"
        );
        anyhow::ensure!(
            self.plant_seed.is_none() || plant == PlantKind::Affetto,
            "--plant-seed seeds the simulated Affetto (--plant affetto), not {plant}"
        );
        anyhow::ensure!(
            self.start_integrator.is_none() || plant.default_skill() == "affetto",
            "--start-integrator is Affetto's (--plant affetto or affetto-udp), not {plant}'s"
        );
        anyhow::ensure!(
            self.friction_scale.is_none() || plant == PlantKind::Affetto,
            "--friction-scale scales the simulated Affetto's friction (--plant affetto), not {plant}'s"
        );
        if let Some(f) = self.friction_scale {
            // The arm's own validation decides (the model, the factor's range).
            let mut config = PlantConfig::of(plant);
            self.apply(&mut config);
            config
                .validate()
                .map_err(|e| anyhow::anyhow!("--friction-scale {f}: {}", e.message))?;
        }
        Ok(())
    }

    /// Applies the settings to `config` (after [`ArmArgs::check`]).
    pub fn apply(&self, config: &mut PlantConfig) {
        if let Some(arm) = config.affetto_arm_mut() {
            arm.model = self.model.unwrap_or_default();
            arm.seed = self.plant_seed;
            if let Some(rule) = self.start_integrator {
                arm.start_integrator = rule;
            }
            arm.friction_scale = self.friction_scale;
        }
    }

    /// "affetto, flow model, plant seed 2" and the like.
    #[must_use]
    pub fn describe(&self, plant: PlantKind) -> String {
        let model = self.model.unwrap_or_default();
        match plant {
            PlantKind::Affetto => {
                let mut what = format!("affetto, {model} model");
                if let Some(s) = self.plant_seed {
                    what.push_str(&format!(", plant seed {s}"));
                }
                if let Some(r) = self.start_integrator {
                    what.push_str(&format!(", start integrator {r}"));
                }
                if let Some(f) = self.friction_scale {
                    what.push_str(&format!(", friction × {f}"));
                }
                what
            }
            PlantKind::AffettoUdp => {
                let mut what = format!("affetto-udp, the {model} model's PIDF gains");
                if let Some(r) = self.start_integrator {
                    what.push_str(&format!(", start integrator {r}"));
                }
                what
            }
            other => other.to_string(),
        }
    }
}

impl PlantRunner {
    /// The runner of `plant` with `arm`'s settings ([`ArmArgs::check`]),
    /// decoding θ with the skill's DMP or `basis` functions per DOF.
    pub fn new(plant: PlantKind, arm: ArmArgs, basis: Option<usize>) -> anyhow::Result<Self> {
        let (skill, what, make) = Self::factory(plant, arm, basis)?;
        Ok(Self {
            skill,
            what,
            runner: make(),
        })
    }

    /// [`PlantRunner::new`]'s parts, with a factory of runners (one per thread).
    pub fn factory(
        plant: PlantKind,
        arm: ArmArgs,
        basis: Option<usize>,
    ) -> anyhow::Result<(
        &'static SkillDef,
        String,
        Box<local::RunnerFactory<'static>>,
    )> {
        arm.check(plant)?;
        let skill = skills::for_plant(plant)?;
        let mut config = PlantConfig::of(plant);
        arm.apply(&mut config);
        Ok((
            skill,
            arm.describe(plant),
            local::factory(&config, skill.dmp(basis))?,
        ))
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
