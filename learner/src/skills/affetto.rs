//! The Affetto skill: its learner settings, training tasks and test set
//! (paper §III-B; ARCHITECTURE.md, "Affetto: decisions").
//!
//! τ = (shape s, duration T s); q in % of each joint's range, u_ffwd a
//! desired pressure difference in kPa, MSE in %² (the paper's "MSE in
//! relation to the actuator range"), measured on the joint position the
//! PIDF sees, after the sensor filter.
//!
//! Settings: DMP K = 20 per joint, `k_s = 400` (√k_s·Δ = 0.67 at 30 Hz);
//! ILC `k_P = 6` kPa/% per joint (0.75 × a base gain of 8 kPa per %, the
//! paper's factor), `k_D = 0`, Gaussian window 20 control steps (the
//! paper's), delay search up to 0.5 s; stop at an absolute MSE of
//! [`AFFETTO_TOLERANCE_PCT2`], after 3 rollouts without 1 % progress, or
//! at 50; memory H = 50, λ = 1e-4, μ = 1, the duration as two inputs,
//! ln T and 1/T, each onto [−1, 1] ([`AxisScale::LogReciprocal`]; the
//! paper's linear input is `--linear-input`, the previous log input
//! `--duration-input log --ridge 1e-3`): the feed-forward a task needs goes
//! with powers of 1/T, and the 1.6 s test tasks lie where uniform sampling
//! of T leaves one training task in 30. Chosen by `experiment memory` and
//! fig9 on tuning seeds 1, 2, 3, 4, 7 only (`docs/memory.md`).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::affetto::{AffettoRobot, MAX_DURATION_S, MIN_DURATION_S};
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::DmpConfig;
use skillmem_shared::task::{AxisScale, Task};

use super::SkillDef;
use crate::delay::DelayMethod;
use crate::ilc::IlcGains;
use crate::optimize::{IlcConfig, IlcLaw};
use crate::skill::SkillSpec;
use crate::skill_memory::MemoryConfig;
use crate::stop::StopRule;

/// Absolute MSE tolerance of the Affetto skill, %².
pub const AFFETTO_TOLERANCE_PCT2: f64 = 0.05;

/// The memory's ridge λ on Affetto (module doc).
pub const AFFETTO_RIDGE: f64 = 1e-4;

/// The Affetto skill's learner settings, with the memory seeded by `seed`.
#[must_use]
pub fn affetto_spec(seed: u64) -> SkillSpec {
    SkillSpec {
        name: "affetto".into(),
        dof: 6,
        // The duration as ln T and 1/T (module doc).
        space: AffettoRobot::task_space()
            .with_scale("duration_s", AxisScale::LogReciprocal)
            .unwrap_or_else(|e| unreachable!("the duration is positive: {e}")),
        dmp: DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        },
        ilc: IlcConfig {
            gains: IlcGains {
                kp: vec![6.0; 6],
                kd: vec![0.0; 6],
            },
            window: 20,
            max_delay_s: 0.5,
            fixed_delay_s: None,
            delay_method: DelayMethod::Probe,
            stop: StopRule {
                tolerance_mse: AFFETTO_TOLERANCE_PCT2,
                min_gain: 0.01,
                patience: 3,
                max_rollouts: 50,
                floor_margin: None,
            },
            law: IlcLaw::default(),
        },
        memory: MemoryConfig {
            seed,
            ridge: AFFETTO_RIDGE,
            ..MemoryConfig::default()
        },
        // The delay probe's task: shape #50 at the shortest duration (a bump
        // of one basis function is then ≈ 0.13 s wide).
        probe_task: Some(Task(vec![ShapeFamily::shape_of_index(50), MIN_DURATION_S])),
    }
}

/// A random training task: shape #i with i uniform in 1..=100, duration
/// uniform in [1.6, 26.6] s (drawn in that order).
pub fn sample(rng: &mut ChaCha8Rng) -> Task {
    let index = rng.random_range(1..=100usize);
    let duration = rng.random_range(MIN_DURATION_S..=MAX_DURATION_S);
    Task(vec![ShapeFamily::shape_of_index(index), duration])
}

/// The fixed test set: shapes #1, #50, #100 × durations 1.6, 8, 20 s.
#[must_use]
pub fn test_set() -> Vec<Task> {
    let mut tasks = Vec::new();
    for index in [1, 50, 100] {
        for duration in [MIN_DURATION_S, 8.0, 20.0] {
            tasks.push(Task(vec![ShapeFamily::shape_of_index(index), duration]));
        }
    }
    tasks
}

/// The Affetto skill.
pub const AFFETTO: SkillDef = SkillDef {
    name: "affetto",
    plant: PlantKind::Affetto,
    spec: affetto_spec,
    sample,
    test_set,
    mse_unit: "%²",
    test_set_text: "shapes #1, #50, #100 × durations 1.6, 8, 20 s (9 tasks)",
};
