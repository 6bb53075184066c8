//! `skillmem-learner experiment memory` ([`skillmem_lab::experiment::memory_cv`]).

use std::path::PathBuf;

use anyhow::Context as _;

use skillmem_lab::experiment::memory_cv::{self, Candidate, DataKey, DurationFeature};
use skillmem_lab::experiment::{fig7::FIG7, fig9::FIG9};
use skillmem_robots::kind::PlantKind;
use skillmem_robots::plant::affetto::AffettoModel;

use super::ilc::LawArg;

/// The memory's representation by cross-validation on converged samples.
///
/// Converges (ILC from zero, the oracle's settings) every training task a
/// bootstrap figure draws for the given seeds, and the test set; caches them
/// in DIR/dataset.json; fits every candidate memory (the grid of --input ×
/// --hidden × --ridge × --weight-scale × --centre × --align × --factor) on each seed and
/// repetition's samples and plays its prediction on the test set. Writes
/// DIR/memory.csv (input,hidden,ridge,weight_scale,centre,align,factor,set,test_mse,
/// oracle_mse,zero_ffwd_mse) and DIR/memory.md (candidates by score). Run it
/// on tuning seeds only.
#[derive(clap::Args, Clone, Debug)]
pub struct MemoryArgs {
    /// The plant: arm2 or affetto.
    #[arg(long)]
    plant: PlantKind,
    /// affetto: the simulated arm's pneumatics, flow or smooth [default: flow].
    #[arg(long)]
    model: Option<AffettoModel>,
    /// Master seeds (tuning seeds: 1, 2, 3, 4, 7).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,7")]
    seeds: Vec<u64>,
    /// Repetitions per seed.
    #[arg(long, default_value_t = 3)]
    reps: usize,
    /// Samples per repetition [default: the figure's, fig7 15, fig9 30].
    #[arg(long)]
    samples: Option<usize>,
    /// The ILC law that converges the samples [default: the skill's].
    #[arg(long)]
    law: Option<LawArg>,
    /// Scales the skill's ILC gains k_P, k_D for the oracle runs [default: 1].
    #[arg(long, default_value_t = 1.0)]
    ilc_gain_scale: f64,
    /// The delay method of the oracle runs, and of --align when no
    /// --align-delay-ms is given.
    #[command(flatten)]
    delay: super::DelayArgs,
    /// The duration's input features to try: linear, log, reciprocal
    /// (Affetto; arm2 has no duration, its inputs stay linear).
    #[arg(long, value_delimiter = ',', default_value = "linear,log,reciprocal")]
    input: Vec<DurationFeature>,
    /// Hidden units H to try.
    #[arg(long, value_delimiter = ',', default_value = "25,50,100,200")]
    hidden: Vec<usize>,
    /// Ridges λ to try.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1e-6,1e-4,1e-3,1e-2,1e-1"
    )]
    ridge: Vec<f64>,
    /// Scales of the input weights and biases to try (the paper's: 1).
    #[arg(long, value_delimiter = ',', default_value = "1,3")]
    weight_scale: Vec<f64>,
    /// Centre θ on the training mean: false (the paper's), true, or both.
    #[arg(long, value_delimiter = ',', default_value = "false,true")]
    centre: Vec<bool>,
    /// Fit θ in the reference's time (each θ* delayed by the delay, each
    /// prediction advanced; `shared/src/dmp/lead.rs`): false, true, or both.
    #[arg(long, value_delimiter = ',', default_value = "false")]
    align: Vec<bool>,
    /// The axes to try as a factor of the memory (θ affine in it: features
    /// [h, ℓ·h], the hidden units seeing the other axes, ℓ the axis in [0, 1]
    /// of its bounds): none (the paper's), load_kg (arm2's default), shape,
    /// duration_s; a skill without that axis runs it as none.
    #[arg(long, value_delimiter = ',', default_value = "none", value_parser = parse_factor)]
    factor: Vec<Option<&'static str>>,
    /// The delay --align shifts by, ms [default: the reading of the skill's
    /// delay probe that --delay-method takes (Affetto's default: the
    /// correlation lag); arm2 has no probe: give it].
    #[arg(long)]
    align_delay_ms: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Output directory [default: out/memory].
    #[arg(long, default_value = "out/memory")]
    out: PathBuf,
}

impl MemoryArgs {
    /// Runs the cross-validation.
    pub fn run(self) -> anyhow::Result<()> {
        let figure = match self.plant {
            PlantKind::Arm2 => &FIG7,
            PlantKind::Affetto => &FIG9,
            other => anyhow::bail!("--plant is arm2 or affetto (in process), not {other}"),
        };
        let (skill, what, runners) =
            super::PlantRunner::factory(self.plant, super::ArmArgs::model(self.model), None)?;
        let threads = self
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
        let law = self.law.map(LawArg::law);
        let mut spec = (skill.spec)(0);
        if let Some(m) = self.delay.delay_method {
            skillmem_lab::experiment::set_delay_method(&mut spec, m)?;
        }
        let key = DataKey {
            skill: skill.name.into(),
            plant: what,
            seeds: self.seeds.clone(),
            reps: self.reps,
            samples: self.samples.unwrap_or(figure.samples),
            law: format!("{:?}", law.unwrap_or(spec.ilc.law)),
            gain_scale: self.ilc_gain_scale,
            gains: format!("{:?}", spec.ilc.gains.scaled(self.ilc_gain_scale)),
            delay_method: spec.ilc.delay_method.to_string(),
        };
        // --align reads the probe only after the samples converged: refuse a
        // method without a probe reading before.
        anyhow::ensure!(
            !self.align.contains(&true)
                || self.align_delay_ms.is_some()
                || spec.ilc.delay_method.probes(),
            "--align true needs --align-delay-ms here: the delay method {} reads no probe",
            spec.ilc.delay_method
        );
        let say = |m: &str| eprintln!("memory: {m}");
        let data = memory_cv::dataset(
            figure,
            key,
            memory_cv::ConvergeWith {
                law,
                delay_method: self.delay.delay_method,
            },
            runners.as_ref(),
            threads,
            &self.out.join("dataset.json"),
            &say,
        )?;
        let mut candidates = Vec::new();
        let inputs = if figure.skill.name == "affetto" {
            self.input.clone()
        } else {
            vec![DurationFeature::Linear]
        };
        for &input in &inputs {
            for &hidden in &self.hidden {
                for &ridge in &self.ridge {
                    for &weight_scale in &self.weight_scale {
                        for &centre in &self.centre {
                            for &align in &self.align {
                                for &factor in &self.factor {
                                    candidates.push(Candidate {
                                        input,
                                        hidden,
                                        ridge,
                                        weight_scale,
                                        centre,
                                        align,
                                        factor,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        say(&format!(
            "{} candidates × {} sets (+ pooled)",
            candidates.len(),
            data.sets.len()
        ));
        let lead = if self.align.contains(&true) {
            let delay_s = match self.align_delay_ms {
                Some(ms) => ms / 1e3,
                None => {
                    let mut runner = runners();
                    skillmem_lab::skill::Skill::measure_probe(&spec, runner.as_mut())?
                        .map(|d| d.seconds)
                        .context("no delay probe (the skill has no probe task, or it found no response peak): give --align-delay-ms")?
                }
            };
            let lead = (skill.lead)(delay_s);
            say(&format!(
                "--align: {} control steps ({:.0} ms)",
                lead.ticks(),
                delay_s * 1e3
            ));
            Some(lead)
        } else {
            None
        };
        let scores = memory_cv::score(
            figure,
            &data,
            &candidates,
            runners.as_ref(),
            lead.as_ref(),
            threads,
            &say,
        )?;
        let replayed = memory_cv::replay_oracle(&data, runners.as_ref(), 3)?;
        let md = memory_cv::write(&data, &scores, replayed, &self.out)?;
        println!("{md}");
        Ok(())
    }
}

/// `--factor`'s values: an axis name the skills have, or none.
fn parse_factor(s: &str) -> Result<Option<&'static str>, String> {
    match s {
        "none" => Ok(None),
        "load_kg" => Ok(Some("load_kg")),
        "shape" => Ok(Some("shape")),
        "duration_s" => Ok(Some("duration_s")),
        _ => Err(format!(
            "`{s}`: a factor is none, load_kg, shape or duration_s"
        )),
    }
}
