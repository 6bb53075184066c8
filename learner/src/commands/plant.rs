//! `skillmem-learner experiment plant`
//! ([`skillmem_lab::experiment::plant`]).

use std::path::PathBuf;

use anyhow::Context;
use skillmem_lab::experiment::plant;
use skillmem_robots::kind::PlantKind;

/// How hard a plant is, on its skill's test set: feedback-only MSE,
/// rollout-to-rollout scatter, oscillation, and the skill's delay probe's two readings.
///
/// Writes DIR/plant.csv (shape,duration_s,pidf_mse,repeat_mse) and
/// DIR/plant.md. With --plant affetto-udp it runs on the robot (or
/// `skillmem-edge affetto-sim`) over Affetto's UDP protocol, at the
/// default addresses (robot 127.0.0.1:50010, this side 127.0.0.1:50000),
/// in wall-clock time.
#[derive(clap::Args, Clone, Debug)]
pub struct PlantArgs {
    /// The plant: affetto, affetto-udp or arm2.
    #[arg(long, default_value_t = PlantKind::Affetto)]
    plant: PlantKind,
    #[command(flatten)]
    arm: super::ArmArgs,
    /// Output directory [default: out/plant].
    #[arg(long, default_value = "out/plant")]
    out: PathBuf,
}

impl PlantArgs {
    /// Runs the characterization and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        let super::PlantRunner {
            skill,
            what,
            mut runner,
        } = super::PlantRunner::new(self.plant, self.arm, None)?;
        let tasks = (skill.test_set)().len();
        eprintln!("plant: {what}, {tasks} test tasks × 3 rollouts, then the delay probe");
        let report = plant::run(skill, &what, runner.as_mut(), &|r| {
            eprintln!(
                "  τ = {}: pidf {:.4}, repeat {:.4} ({:.2} %), osc {:.3}",
                skillmem_lab::experiment::task_text(&r.task),
                r.pidf_mse,
                r.repeat_mse,
                100.0 * r.repeat_mse / r.pidf_mse,
                r.osc
            );
        })
        .with_context(|| format!("characterizing {what}"))?;
        let summary = plant::write(skill, &report, &self.out)?;
        println!("{summary}");
        eprintln!("wrote {}", self.out.join("plant.csv").display());
        Ok(())
    }
}
