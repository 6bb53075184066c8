//! `skillmem-learner experiment ilc` ([`skillmem_lab::experiment::ilc`]).

use std::path::PathBuf;

use anyhow::Context;
use skillmem_lab::experiment::ilc;
use skillmem_lab::lifted::LiftedGains;
use skillmem_lab::optimize::IlcLaw;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

/// An ILC update law on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawArg {
    /// The paper's PD-type law (eq. 3).
    Pd,
    /// The lifted θ-space step through an identified impulse response.
    Lifted,
}

impl LawArg {
    /// The law with its default settings.
    #[must_use]
    pub fn law(self) -> IlcLaw {
        match self {
            LawArg::Pd => IlcLaw::PdType,
            LawArg::Lifted => IlcLaw::Lifted(LiftedGains::default()),
        }
    }
}

/// ILC alone on one task from zero feed-forward: the MSE of every rollout.
///
/// Writes DIR/ilc.csv (rollout,mse,ratio_to_first) and DIR/ilc.md (stop
/// reason, delay). Affetto tasks take --duration, arm2 tasks --load.
#[derive(clap::Args, Clone, Debug)]
pub struct IlcArgs {
    /// The plant: arm2, affetto or affetto-udp.
    #[arg(long)]
    plant: PlantKind,
    #[command(flatten)]
    arm: super::ArmArgs,
    /// Shape index #1..#100.
    #[arg(long)]
    shape: usize,
    /// Affetto: the motion's duration T, s (1.6–26.6).
    #[arg(long, conflicts_with = "load")]
    duration: Option<f64>,
    /// arm2: the tip load, kg (0–2).
    #[arg(long)]
    load: Option<f64>,
    /// The update law: pd (the paper's eq. 3) or lifted (a step through the
    /// impulse response fitted on the task's rollouts) [default: the skill's].
    #[arg(long)]
    law: Option<LawArg>,
    /// Scales the skill's ILC gains k_P, k_D [default: 1].
    #[arg(long)]
    ilc_gain_scale: Option<f64>,
    /// k_D = F × k_P (after --ilc-gain-scale) [default: the skill's k_D, 0].
    #[arg(long, value_name = "F")]
    kd_factor: Option<f64>,
    /// The Gaussian window of the error filter, control steps [default: the
    /// skill's, arm2 15, Affetto 20].
    #[arg(long)]
    window: Option<usize>,
    /// A fixed delay, ms, instead of the skill's estimate (arm2: per task;
    /// Affetto: its probe).
    #[arg(long, value_name = "MS")]
    delay_ms: Option<f64>,
    /// The ILC's delay method.
    #[command(flatten)]
    delay: super::DelayArgs,
    /// The DMP's basis functions per DOF, 2–256 (θ has B + 2 per DOF)
    /// [default: the skill's, 20, the paper's].
    #[arg(long, value_name = "B", value_parser = clap::value_parser!(u16).range(2..=256))]
    basis: Option<u16>,
    /// lifted: the fraction of the model's step taken.
    #[arg(long, default_value_t = LiftedGains::default().gain)]
    lifted_gain: f64,
    /// Exactly this many rollouts, the stop rule off [default: the skill's stop rule].
    #[arg(long)]
    rollouts: Option<usize>,
    /// Then play the best θ N more times: DIR/replay.csv and, in ilc.md, how
    /// much of "the best of rollouts 1–10" the plant's scatter alone gives.
    #[arg(long, value_name = "N", default_value_t = 0)]
    replay: usize,
    /// Output directory.
    #[arg(long, default_value = "out/ilc")]
    out: PathBuf,
}

impl IlcArgs {
    /// Runs ILC alone and writes its files.
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::ensure!(
            (1..=100).contains(&self.shape),
            "--shape must be 1..100, not {}",
            self.shape
        );
        let affetto = self.plant.default_skill() == "affetto";
        let super::PlantRunner {
            skill,
            what,
            mut runner,
        } = super::PlantRunner::new(self.plant, self.arm, self.basis.map(usize::from))?;
        let second = if affetto {
            anyhow::ensure!(
                self.load.is_none(),
                "--load is arm2's; Affetto tasks take --duration"
            );
            self.duration
                .context("Affetto tasks need --duration (1.6–26.6 s)")?
        } else {
            anyhow::ensure!(
                self.duration.is_none(),
                "--duration is Affetto's; arm2 tasks take --load"
            );
            self.load.context("arm2 tasks need --load (0–2 kg)")?
        };
        let task = Task(vec![ShapeFamily::shape_of_index(self.shape), second]);
        eprintln!(
            "ilc: {what}, shape #{}, τ = {:?}, {}",
            self.shape,
            task.0,
            self.rollouts
                .map_or("until the stop rule".to_string(), |n| format!(
                    "{n} rollouts"
                ))
        );
        let law = self.law.map(|l| match l {
            LawArg::Pd => IlcLaw::PdType,
            LawArg::Lifted => IlcLaw::Lifted(LiftedGains {
                gain: self.lifted_gain,
                ..LiftedGains::default()
            }),
        });
        let options = ilc::IlcOptions {
            rollouts: self.rollouts,
            law,
            gain_scale: self.ilc_gain_scale,
            kd_factor: self.kd_factor,
            window: self.window,
            fixed_delay_s: self.delay_ms.map(|ms| ms * 1e-3),
            delay_method: self.delay.delay_method,
            basis: self.basis.map(usize::from),
        };
        let outcome = ilc::run(skill, runner.as_mut(), &task, &options)?;
        let replays = ilc::replay_best(runner.as_mut(), &task, &outcome, self.replay)?;
        let summary = ilc::write(skill, &what, &task, &outcome, &replays, &self.out)?;
        println!("{summary}");
        eprintln!("wrote {}", self.out.join("ilc.csv").display());
        Ok(())
    }
}
