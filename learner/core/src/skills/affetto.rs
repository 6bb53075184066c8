//! The Affetto skill: its learner settings, training tasks and test set
//! (paper §III-B; ARCHITECTURE.md, "Affetto: decisions").
//!
//! τ = (shape s, duration T s); q in % of each joint's range, u_ffwd a
//! desired pressure difference in kPa, MSE in %² (the paper's "MSE in
//! relation to the actuator range"), measured on the joint position the
//! PIDF sees, after the sensor filter.
//!
//! Settings, for the `flow` model of the pneumatics (as hard as the robot,
//! the default plant), each chosen on tuning seeds 1, 2, 3, 4, 7 only
//! (`docs/ilc.md`, `docs/memory.md`):
//!
//! * DMP K = 20 per joint, `k_s = 400` (√k_s·Δ = 0.67 at 30 Hz);
//! * ILC `k_P = 2` kPa/% per joint (0.25 × a base gain of 8 kPa per %; the
//!   paper's factor 0.75 overshoots on `flow`: fig8b, `docs/ilc.md`),
//!   `k_D = 0`, Gaussian window 20 control steps (the paper's), delay
//!   search up to 0.5 s, the delay probed once per skill and taken as the
//!   lag at which the probe's bump and its response correlate best
//!   ([`DelayMethod::ProbeCorrelation`], 333–367 ms; the pulse delay, 267
//!   ms, is the loop's and worse for the ILC: `docs/ilc.md`, "The probe's
//!   two readings");
//! * stop at an absolute MSE of [`AFFETTO_TOLERANCE_PCT2`], after 2
//!   rollouts without 3 % progress, once the best MSE is within 1.5 × the
//!   least best MSE of the 3 nearest consolidated tasks (the floor rule), or
//!   at 50 (the paper's rule, 3 rollouts without 1 %, is `--legacy-stop`);
//! * memory H = 50, λ = [`AFFETTO_RIDGE`] = 0.3 (a strong ridge: each θ* is
//!   the best of rollouts that scatter, and carries their noise; 1 until the
//!   start integrator's running mean, `docs/memory.md`, "The ridge under
//!   mean"), μ = 1, the
//!   duration as two inputs, ln T and 1/T, each onto [−1, 1]
//!   ([`AxisScale::LogReciprocal`]; the paper's linear input is
//!   `--linear-input`): the feed-forward a task needs goes with powers of
//!   1/T, and the 1.6 s test tasks lie where uniform sampling of T leaves
//!   one training task in 30;
//! * the memory's lead [`AFFETTO_LEAD_S`]: θ kept in the reference's time,
//!   each θ* shifted back by the loop's delay before it is learnt and each
//!   prediction forward before it is played ([`Lead`]): the lead is 13 % of
//!   a 1.6 s rollout and 1 % of a 26.6 s one, and a memory that
//!   interpolates θ between durations otherwise blends the two.
//!
//! The `smooth` model's settings are `--model smooth --ilc-gain-scale 3
//! --ridge 1e-4 --legacy-stop --basis 30 --delay-method probe --lead-ms
//! 300`: `k_P = 6` (the paper's factor), λ = 1e-4 and the paper's stop rule
//! (its settings before `flow` became the default, then with no lead,
//! `--lead-ms 0`); K = 30 in place of the paper's 20 (chosen on tuning tasks
//! and seeds: with it the lifted law, `--law lifted --ilc-gain-scale 3`,
//! brings its 1.6 s tasks to ≤ 0.02 × their first MSE within 10 rollouts;
//! on the flow model K = 30 does not help the ILC: `docs/ilc.md`, "The
//! DMP's basis on the smooth model"); the probe's pulse delay as the ILC's
//! (its correlation lag, 400 ms there, is worse for it) and as the memory's
//! lead, 300 ms (`docs/ilc.md`, "The probe's two readings").

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use skillmem_robots::kind::PlantKind;
use skillmem_robots::robot::affetto::{AffettoRobot, MAX_DURATION_S, MIN_DURATION_S};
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

/// Absolute MSE tolerance of the Affetto skill, %².
pub const AFFETTO_TOLERANCE_PCT2: f64 = 0.05;

/// The memory's ridge λ on Affetto (module doc).
pub const AFFETTO_RIDGE: f64 = 0.3;

/// The memory's lead, s: the skill's delay probe on the flow model when
/// the lead was chosen (10 control steps; its correlation lag reads 10–11
/// now; module doc).
pub const AFFETTO_LEAD_S: f64 = 1.0 / 3.0;

/// The ILC's k_P on every joint, kPa per % of range (module doc).
pub const AFFETTO_KP: f64 = 2.0;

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
                kp: vec![AFFETTO_KP; 6],
                kd: vec![0.0; 6],
            },
            window: 20,
            max_delay_s: 0.5,
            fixed_delay_s: None,
            delay_method: DelayMethod::ProbeCorrelation,
            stop: StopRule {
                tolerance_mse: AFFETTO_TOLERANCE_PCT2,
                min_gain: 0.03,
                patience: 2,
                max_rollouts: 50,
                floor_margin: Some(0.5),
            },
            law: IlcLaw::default(),
        },
        memory: MemoryConfig {
            seed,
            ridge: AFFETTO_RIDGE,
            lead: Some(lead(AFFETTO_LEAD_S)),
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
    lead,
};

/// A memory lead of `seconds` on Affetto's rollouts: 30 Hz, the task's
/// duration (axis 1) between two rests.
#[must_use]
pub fn lead(seconds: f64) -> Lead {
    let robot = AffettoRobot::default();
    Lead {
        seconds,
        period_s: robot.params().control_period_s,
        fixed_s: 2.0 * robot.path.rest_duration_s,
        duration_axis: Some(1),
    }
}
