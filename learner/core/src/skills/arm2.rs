//! The arm2 skill: its learner settings, training tasks and test set.
//!
//! Settings (tuned on this model with the former PID law and
//! rechecked with the brief's on seeds 1 and 7 — see `ARCHITECTURE.md`):
//! DMP K = 20, `k_s = 400` (√k_s·Δ = 0.4; halves the converged error of
//! `k_s = 100`, whose decode low-passes what 20 basis functions can carry);
//! ILC `k_P = [40, 20]` N·m/rad (0.5 × the feedback `k_P`) and `k_D = 0`: with
//! the input → output delay as the shift, the derivative term's extra lead
//! (≈ k_D/k_P steps) overshoots it and cost up to 20× on the heavy
//! figure-eight; Gaussian window 15 control steps (300 ms), delay search up
//! to 0.5 s; stop at an absolute MSE tolerance ([`ARM2_TOLERANCE_RAD2`]),
//! within 25 % of the least MSE ILC reached on the task's 3 nearest
//! consolidated tasks (the floor rule, [`crate::floor`]), after 2 rollouts
//! without 10 % progress, or at 50 (before issue 15: 3 rollouts without 1 %,
//! no floor rule — `--legacy-stop`; the floor rule and 2 × 3 % chosen on
//! fig7 seeds 1, 2, 3, 4, 7 with the memory of then, ~1.2 rollouts fewer
//! per late task, n = 10 unchanged, converged MSEs within 3 %; 10 % chosen
//! on the same seeds once the memory was affine in the load: 0.3–0.6
//! rollouts fewer per late task for 2–4 % at n = 10, `docs/ilc.md`); skill
//! memory H = 50, λ = 1e-3, μ = 1, the shape the hidden units' only input
//! and the load a factor
//! ([`AxisScale::Factor`]): `θ = a(s) + ℓ·b(s)`, ℓ the load in [0, 1] of its
//! range, since the arm's inverse dynamics are linear in its tip mass
//! (chosen by `experiment memory` on the tuning seeds: 1.56 × the oracle
//! at 10 converged samples against 2.04–2.07 × for every memory with the
//! load as an input, `docs/memory.md`; the paper's memory, the load an
//! input, is `--linear-input`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{DmpConfig, Lead};
use skillmem_shared::task::{AxisScale, Task};

use super::SkillDef;
use crate::delay::DelayMethod;
use crate::ilc::IlcGains;
use crate::optimize::{IlcConfig, IlcLaw};
use crate::skill::SkillSpec;
use crate::skill_memory::MemoryConfig;
use crate::stop::StopRule;

/// Absolute MSE tolerance of the arm2 skill, rad².
pub const ARM2_TOLERANCE_RAD2: f64 = 1e-5;

/// arm2 measures its delay per task (no probe).
const PROBE: Option<Task> = None;

/// The arm2 skill's learner settings, with the memory seeded by `seed`.
#[must_use]
pub fn arm2_spec(seed: u64) -> SkillSpec {
    let kp = vec![40.0, 20.0];
    let kd = vec![0.0, 0.0];
    SkillSpec {
        name: "arm2".into(),
        dof: 2,
        // θ affine in the load (module doc).
        space: Arm2Robot::task_space()
            .with_scale("load_kg", AxisScale::Factor)
            .unwrap_or_else(|e| unreachable!("arm2 has a load axis: {e}")),
        dmp: DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        },
        ilc: IlcConfig {
            gains: IlcGains { kp, kd },
            window: 15,
            max_delay_s: 0.5,
            fixed_delay_s: None,
            delay_method: DelayMethod::CrossCorrelation,
            stop: StopRule {
                tolerance_mse: ARM2_TOLERANCE_RAD2,
                min_gain: 0.1,
                patience: 2,
                max_rollouts: 50,
                floor_margin: Some(0.25),
            },
            law: IlcLaw::default(),
        },
        memory: MemoryConfig {
            seed,
            ..MemoryConfig::default()
        },
        probe_task: PROBE,
    }
}

/// A random training task: shape #i with i uniform in 1..=100, load uniform
/// in [0, 2] kg (drawn in that order).
pub fn sample(rng: &mut ChaCha8Rng) -> Task {
    let index = rng.random_range(1..=100usize);
    let load = rng.random_range(0.0..=2.0);
    Task(vec![ShapeFamily::shape_of_index(index), load])
}

/// The fixed test set: shapes #1, #25, #50, #75, #100 × loads 0, 1, 2 kg.
#[must_use]
pub fn test_set() -> Vec<Task> {
    let mut tasks = Vec::new();
    for index in [1, 25, 50, 75, 100] {
        for load in [0.0, 1.0, 2.0] {
            tasks.push(Task(vec![ShapeFamily::shape_of_index(index), load]));
        }
    }
    tasks
}

/// The arm2 skill.
pub const ARM2: SkillDef = SkillDef {
    name: "arm2",
    plant: PlantKind::Arm2,
    spec: arm2_spec,
    sample,
    test_set,
    mse_unit: "rad²",
    test_set_text: "shapes #1, #25, #50, #75, #100 × loads 0, 1, 2 kg (15 tasks)",
    lead,
};

/// A memory lead of `seconds` on arm2's rollouts: their fixed length at the
/// control period (arm2's tasks have no duration axis).
#[must_use]
pub fn lead(seconds: f64) -> Lead {
    let robot = Arm2Robot::default();
    let period_s = robot.control_period_s();
    Lead {
        seconds,
        period_s,
        fixed_s: robot.control_samples() as f64 * period_s,
        duration_axis: None,
    }
}
