//! `experiment plant`: how hard a plant is, on its skill's test set.
//!
//! Per test task τ, three rollouts with zero feed-forward back to back; the
//! first brings the arm and the feedback controller's integrator to where
//! that task leaves them, and the other two, `q¹` and `q²`, start alike:
//!
//! ```text
//! pidf_mse   = (MSE(q̃ − q¹) + MSE(q̃ − q²)) / 2              feedback alone
//! repeat_mse = MSE(q¹ − q²) / 2                               what two identical rollouts differ by
//! osc        = RMS(e − G e),  e = q̃ − q¹                      error content above f_c = 8 / L
//! ```
//!
//! `L` is the rollout's length in seconds (rests included) and `G` a
//! zero-phase Gaussian of `σ = 1/(2π f_c)`: a closed path of `L` seconds has
//! little content above its 8th harmonic, so `osc` is what the loop adds of
//! its own — a limit cycle at 0.4 Hz shows on a 20 s task, one at 3 Hz on
//! every task.
//!
//! all means over the joints and the control samples, in the skill's unit.
//! `repeat_mse` is the floor no feed-forward can go below on that task: it
//! is the rollout-to-rollout scatter of the plant (noise, delay jitter,
//! stiction, hysteresis), the same measurement on the robot and on a
//! simulator. `osc` shows a feedback limit cycle: on a stable loop it is
//! the filtered sensor noise plus the motion's own fast content.
//!
//! The skill's delay probe ([`Skill::probe_readings`]) gives the loop's
//! delay (where the deconvolved pulse response peaks) and the lag at which
//! its bump and the response correlate best (Affetto's ILC delay by
//! default, `--delay-method probe-correlation`; `probe` takes the pulse
//! delay). The same command with `--plant affetto-udp` runs on the robot
//! (or `affetto-sim`) over its UDP link, which is how a lab compares the
//! simulator with its robot.
//!
//! Outputs in `--out`: `plant.csv` (`shape,duration_s,pidf_mse,repeat_mse`;
//! the task's first axis and its second, whatever they are) and `plant.md`.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context;
use skillmem_shared::dmp::Theta;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use super::task_text;
use crate::filter::GaussianFilter;
use crate::runner::RolloutRunner;
use crate::skill::Skill;
use crate::skills::SkillDef;

/// Harmonics of the rollout's length below the oscillation measure's cut-off.
const OSC_HARMONICS: f64 = 8.0;

/// One test task's figures.
#[derive(Clone, Debug)]
pub struct TaskRow {
    /// The task.
    pub task: Task,
    /// Mean MSE of the two feedback-only rollouts.
    pub pidf_mse: f64,
    /// Half the MSE between them.
    pub repeat_mse: f64,
    /// RMS of the error above 8 / (rollout length), in the skill's joint unit.
    pub osc: f64,
}

/// The whole characterization.
#[derive(Clone, Debug)]
pub struct PlantReport {
    /// What was measured, for the summary (e.g. "affetto, flow model").
    pub plant: String,
    /// Per test task.
    pub rows: Vec<TaskRow>,
    /// The probe's pulse delay, s: the loop's (None: the skill has no
    /// probe, or it found no peak).
    pub probe_delay_s: Option<f64>,
    /// The probe's correlation lag, s (None: no probe, or no positive
    /// correlation).
    pub correlation_delay_s: Option<f64>,
}

impl PlantReport {
    /// `repeat_mse / pidf_mse`, smallest and largest over the tasks.
    #[must_use]
    pub fn repeat_ratio_range(&self) -> (f64, f64) {
        self.rows
            .iter()
            .map(|r| r.repeat_mse / r.pidf_mse)
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
    }

    /// Largest `osc` over the tasks.
    #[must_use]
    pub fn max_osc(&self) -> f64 {
        self.rows.iter().map(|r| r.osc).fold(0.0, f64::max)
    }
}

fn mean_sq_diff(a: &RolloutRecord, b: &RolloutRecord) -> f64 {
    let (x, y) = (a.q.as_slice(), b.q.as_slice());
    let n = x.len().min(y.len()).max(1);
    x.iter().zip(y).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / n as f64
}

fn oscillation(r: &RolloutRecord) -> f64 {
    let (dof, n) = (r.q.channels(), r.q.len());
    let dt = r.q.period_s();
    let cutoff_hz = OSC_HARMONICS / (n as f64 * dt).max(f64::MIN_POSITIVE);
    let sigma_steps = 1.0 / (std::f64::consts::TAU * cutoff_hz * dt);
    // GaussianFilter's σ is window / 5.
    let filter = GaussianFilter::new(((5.0 * sigma_steps).round() as usize).max(2));
    let mut e = vec![0.0; n];
    let mut smooth = vec![0.0; n];
    let mut sum = 0.0;
    for j in 0..dof {
        for (t, v) in e.iter_mut().enumerate() {
            *v = r.q_ref.at(j, t) - r.q.at(j, t);
        }
        filter.apply(&e, &mut smooth);
        sum += e
            .iter()
            .zip(&smooth)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>();
    }
    (sum / (dof * n).max(1) as f64).sqrt()
}

/// Runs the characterization of `skill`'s plant through `runner`;
/// `progress` is called after each task.
pub fn run(
    skill: &SkillDef,
    plant: &str,
    runner: &mut dyn RolloutRunner,
    progress: &dyn Fn(&TaskRow),
) -> anyhow::Result<PlantReport> {
    let spec = (skill.spec)(0);
    let zero = Theta::zeros(spec.dof, spec.dmp.params_per_dof());
    let tasks = (skill.test_set)();
    anyhow::ensure!(!tasks.is_empty(), "the skill has no test set");
    let mut rows = Vec::with_capacity(tasks.len());
    for task in tasks {
        runner
            .rollout(&task, &zero)
            .with_context(|| format!("lead-in rollout of {}", task_text(&task)))?;
        let a = runner.rollout(&task, &zero)?;
        let b = runner.rollout(&task, &zero)?;
        let row = TaskRow {
            pidf_mse: 0.5 * (a.mse() + b.mse()),
            repeat_mse: 0.5 * mean_sq_diff(&a, &b),
            osc: oscillation(&a),
            task,
        };
        progress(&row);
        rows.push(row);
    }
    let reading = Skill::probe_readings(&spec, runner)?;
    Ok(PlantReport {
        plant: plant.to_string(),
        rows,
        probe_delay_s: reading.pulse.map(|d| d.seconds),
        correlation_delay_s: reading.correlation.map(|d| d.seconds),
    })
}

/// Writes `plant.csv` and `plant.md` into `dir`; returns the markdown.
pub fn write(skill: &SkillDef, report: &PlantReport, dir: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut csv = String::from("shape,duration_s,pidf_mse,repeat_mse\n");
    for r in &report.rows {
        let axis = |i: usize| r.task.0.get(i).copied().unwrap_or(f64::NAN);
        writeln!(
            csv,
            "{},{},{:e},{:e}",
            axis(0),
            axis(1),
            r.pidf_mse,
            r.repeat_mse
        )?;
    }
    let path = dir.join("plant.csv");
    std::fs::write(&path, csv).with_context(|| format!("cannot write {}", path.display()))?;
    let unit = skill.mse_unit;
    let mut s = String::new();
    writeln!(s, "# Plant characterization — {}\n", report.plant)?;
    writeln!(
        s,
        "Test set: {}. Per task three rollouts with zero feed-forward (feedback alone); the last two are compared; MSE in {unit}. `repeat` is half the MSE between them (the plant's rollout-to-rollout scatter, the floor of any feed-forward), `osc` the RMS of the tracking error above 8 / (rollout length) (a limit cycle shows here; on a stable loop it is the filtered sensor noise and the motion's own fast content).\n",
        skill.test_set_text
    )?;
    writeln!(s, "| τ | pidf_mse | repeat_mse | repeat / pidf | osc |")?;
    writeln!(s, "|---|---|---|---|---|")?;
    for r in &report.rows {
        writeln!(
            s,
            "| {} | {:.4} | {:.4} | {:.2} % | {:.3} |",
            task_text(&r.task),
            r.pidf_mse,
            r.repeat_mse,
            100.0 * r.repeat_mse / r.pidf_mse,
            r.osc
        )?;
    }
    let (lo, hi) = report.repeat_ratio_range();
    writeln!(
        s,
        "\nrepeat_mse / pidf_mse: {:.2}–{:.2} %; largest osc {:.3}.",
        100.0 * lo,
        100.0 * hi,
        report.max_osc()
    )?;
    match report.probe_delay_s {
        Some(d) => writeln!(
            s,
            "Delay probe (the skill's pulse probe): {:.0} ms, where the deconvolved pulse response peaks (the loop's delay).",
            d * 1e3
        )?,
        None => writeln!(s, "Delay probe: none (no probe task, or no response peak).")?,
    }
    if let Some(d) = report.correlation_delay_s {
        writeln!(
            s,
            "The probe's correlation lag (bump against response): {:.0} ms, the ILC's delay with the default `--delay-method probe-correlation` (`probe`, the smooth model's recipe, takes the pulse delay).",
            d * 1e3
        )?;
    }
    let path = dir.join("plant.md");
    std::fs::write(&path, &s).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(s)
}
