//! The learning core's acceptance figures (issue "learning core", Done when).
//!
//! * fig7 (3 repetitions × 15 samples, held-out seeds 11, 14, 17, 20, 23):
//!   `test_mse` at n = 0 equals `zero_ffwd_mse` within 1 %; n = 10 ≤ 0.02 ×
//!   zero and ≤ 1.5 × the oracle on 4 of 5 seeds; rollouts over n = 11..15
//!   ≤ 0.5 × over n = 1..3 and ≤ 2.5.
//! * ILC alone on shape #50 at 1 kg reaches ≤ 0.01 × its zero-feed-forward MSE.
//! * PID alone (D on the drive's velocity) misses #50 at 1 kg by ≥ 28 mm RMS.
//! * fig9 and ILC alone on Affetto (issue 8).

use skillmem_lab::delay::DelayMethod;
use skillmem_lab::experiment::bootstrap::{self, BootstrapConfig};
use skillmem_lab::experiment::fig7::FIG7;
use skillmem_lab::experiment::fig9::FIG9;
use skillmem_lab::experiment::local::LocalRunner;
use skillmem_lab::skill::Skill;
use skillmem_lab::skills::affetto::affetto_spec;
use skillmem_lab::skills::arm2::arm2_spec;
use skillmem_robots::robot::affetto::AffettoRobot;
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::task::Task;

/// fig7 on seeds never used to choose a setting (the delay method, gains,
/// window, tolerance, stop rule and the memory's load factor were chosen on
/// seeds 1–4 and 7), five that share no repetition (`learner/core/src/seeds.rs`),
/// with the brief's PID law: on every seed n = 10 ≤ 0.02 × zero and ≤ 2 ×
/// the oracle run to convergence, n = 15 ≤ 1.1 × it, rollouts n = 11..15 ≤
/// 0.5 × n = 1..3 (issue 9) and ≤ 2.5 (issue 15); issue 15's n = 10 ≤ 1.5 ×
/// the oracle on 4 of the 5 (measured: n = 10 at 1.74, 1.11, 1.05, 1.21,
/// 1.12 ×; late 2.40, 2.13, 2.00, 2.20, 2.47; `docs/ilc.md`, "arm2's stall
/// rule with the memory affine in the load").
#[test]
fn fig7_shows_the_bootstrapping_effect_on_held_out_seeds() {
    let mut near_oracle = 0;
    for seed in [11, 14, 17, 20, 23] {
        let config = BootstrapConfig::new(3, 15, seed);
        let result = bootstrap::run(&FIG7, &config, 2, &|_| {}).expect("experiment runs");
        let means = bootstrap::means(&result);
        let zero = result.zero_ffwd_mse;
        assert!(
            (means[0].0 / zero - 1.0).abs() < 0.01,
            "seed {seed}, n = 0: {} vs {zero}",
            means[0].0
        );
        assert!(
            means[10].0 <= 0.02 * zero,
            "seed {seed}, n = 10: {:.4} × zero",
            means[10].0 / zero
        );
        let oracle = result.oracle_mse();
        assert!(
            means[10].0 <= 2.0 * oracle && means[15].0 <= 1.1 * oracle,
            "seed {seed}, n = 10 / 15: {:.3} / {:.3} × the oracle",
            means[10].0 / oracle,
            means[15].0 / oracle
        );
        let early = bootstrap::mean_rollouts(&result, 1, 3);
        let late = bootstrap::mean_rollouts(&result, 11, 15);
        assert!(
            late <= 0.5 * early && late <= 2.5,
            "seed {seed}: rollouts {late} (n = 11..15) vs {early} (n = 1..3)"
        );
        assert!(means[15].0 < means[1].0);
        near_oracle += usize::from(means[10].0 <= 1.5 * oracle);
    }
    assert!(
        near_oracle >= 4,
        "n = 10 ≤ 1.5 × the oracle on {near_oracle} of 5 seeds"
    );
}

#[test]
fn ilc_alone_on_shape_50_at_1_kg_reaches_a_hundredth_of_the_error() {
    let spec = arm2_spec(0);
    let mut runner = LocalRunner::new(Arm2Robot::default(), spec.dmp.clone());
    let mut skill = Skill::new(spec).expect("valid spec");
    let task = Task(vec![ShapeFamily::shape_of_index(50), 1.0]);
    let out = skill.optimize(&mut runner, &task).expect("runs");
    let ratio = out.best_mse() / out.mse[0];
    eprintln!(
        "ILC alone, shape #50 at 1 kg: {ratio:.5} × zero-ffwd after {} rollouts ({:?}, delay {} ms)",
        out.rollouts(),
        out.reason,
        out.delay.seconds * 1e3
    );
    assert!(ratio <= 0.01, "{ratio} after {} rollouts", out.rollouts());
}

/// With D on the drive's velocity (the default), PID alone is the paper's
/// disturbed regime: ≥ 28 mm RMS on #50 at 1 kg (issue 9; 6.7 mm at 0 kg
/// with the q̃̇ term in the D).
#[test]
fn pid_alone_misses_shape_50_by_28_mm_at_1_kg() {
    let robot = Arm2Robot::default();
    let r = robot
        .execute(
            &Task(vec![ShapeFamily::shape_of_index(50), 1.0]),
            &robot.zero_ffwd(),
        )
        .expect("runs");
    let tip = robot.tip_rms_error(&r);
    assert!(tip >= 0.028, "tip RMS {tip} m");
}

/// Issue 8's figures, on the flow model (the default): fig9 at 2
/// repetitions × 20 samples on the held-out seed 11.
#[test]
fn fig9_shows_the_bootstrapping_effect_on_affetto() {
    let config = BootstrapConfig::new(2, 20, 11);
    let result = bootstrap::run(&FIG9, &config, 2, &|_| {}).expect("experiment runs");
    let means = bootstrap::means(&result);
    let zero = result.zero_ffwd_mse;
    let oracle = result.oracle_mse();
    let early = bootstrap::mean_rollouts(&result, 1, 3);
    let late = bootstrap::mean_rollouts(&result, 16, 20);
    eprintln!(
        "fig9 seed 11, 2 x 20: n = 20 at {:.4} x zero = {:.3} x the oracle ({:.4} x zero); rollouts {early:.2} -> {late:.2}",
        means[20].0 / zero,
        means[20].0 / oracle,
        oracle / zero
    );
    assert!(
        (means[0].0 / zero - 1.0).abs() < 0.01,
        "n = 0: {} vs {zero}",
        means[0].0
    );
    assert!(
        means[20].0 <= FIG9_N20_ZERO * zero && means[20].0 <= FIG9_N20_ORACLE * oracle,
        "n = 20: {:.4} x zero, {:.3} x the oracle",
        means[20].0 / zero,
        means[20].0 / oracle
    );
    assert!(
        late <= 0.5 * early,
        "rollouts {late} (n = 16..20) vs {early} (n = 1..3)"
    );
    // The oracle: ILC alone on each of the 9 test tasks, far below zero
    // feed-forward and below what the memory gives after 20 samples.
    assert_eq!(result.oracle.len(), 9);
    assert!(
        oracle < 0.3 * zero && oracle < means[20].0,
        "oracle {oracle} vs zero {zero}"
    );
    // Every task used the skill's probed delay, the same for all (no collapse).
    let delays: Vec<f64> = result
        .reps
        .iter()
        .flat_map(|r| r.tasks.iter().map(|t| t.delay.seconds))
        .collect();
    assert!(
        delays.iter().all(|d| (d - delays[0]).abs() < 1e-12),
        "{delays:?}"
    );
    // … and it is the probe's correlation lag, 333–367 ms on every plant
    // seed tried (`docs/ilc.md`, "The probe's two readings").
    assert!((0.3..=0.4).contains(&delays[0]), "delay {} s", delays[0]);
}

/// fig9's n = 20 bound against zero feed-forward: 0.312 measured (0.328
/// with the probe's pulse delay as the ILC's, 0.324 with the memory's ridge
/// at 1 too, 0.44 with `start_integrator = "carry"`, 0.64 without the
/// memory's lead).
const FIG9_N20_ZERO: f64 = 0.45;
/// fig9's n = 20 bound against the oracle: 1.82 measured, against the
/// oracle of three runs per task, 0.171 × zero (1.38 against the one-run
/// oracle of before, 0.226 × zero, which one unlucky run raised; 2.06
/// against 0.159 with the probe's pulse delay; issue 15's bound for n = 30
/// is 3 ×).
const FIG9_N20_ORACLE: f64 = 2.75;

/// ILC alone on the paper's tuning task (#50, T = 5 s) with the skill's
/// settings: on the flow model (the default) to ≤ 0.35 × the PIDF-only MSE
/// (0.199 measured, the stall rule stopping after 12 rollouts; with the
/// probe's pulse delay as the ILC's 0.312 after 7, and 20 rollouts reached
/// 0.11; with `start_integrator = "carry"` 0.235 after 12), and on
/// the smooth model with its settings before flow (k_P × 3, the paper's
/// stop rule) and its recipe's delay (the probe's pulse,
/// `DelayMethod::Probe`) to ≤ 0.05 ×.
#[test]
fn ilc_alone_on_a_5_s_affetto_task_reduces_the_pidf_error_on_either_model() {
    use skillmem_lab::experiment::bootstrap::{LEGACY_MIN_GAIN, LEGACY_PATIENCE};
    use skillmem_robots::plant::affetto::AffettoModel;
    for (model, gain, bound) in [
        (AffettoModel::Flow, 1.0, 0.35),
        (AffettoModel::Smooth, 3.0, 0.05),
    ] {
        let mut spec = affetto_spec(0);
        spec.ilc.gains = spec.ilc.gains.scaled(gain);
        if model == AffettoModel::Smooth {
            spec.ilc.stop.patience = LEGACY_PATIENCE;
            spec.ilc.stop.min_gain = LEGACY_MIN_GAIN;
            spec.ilc.delay_method = DelayMethod::Probe;
        }
        let mut runner = LocalRunner::new(AffettoRobot::of_model(model), spec.dmp.clone());
        let mut skill = Skill::new(spec).expect("valid spec");
        let task = Task(vec![ShapeFamily::shape_of_index(50), 5.0]);
        let out = skill.optimize(&mut runner, &task).expect("runs");
        let ratio = out.best_mse() / out.mse[0];
        eprintln!(
            "ILC alone, Affetto ({model}) shape #50, T = 5 s: {ratio:.4} × PIDF-only after {} rollouts ({:?}, delay {} ms)",
            out.rollouts(),
            out.reason,
            out.delay.seconds * 1e3
        );
        assert!(
            ratio <= bound,
            "{model}: {ratio} after {} rollouts",
            out.rollouts()
        );
    }
}

/// Issue 9's fig6: each optimised signal is best near its own shape, and one
/// far from its shape can be worse than zero feed-forward.
#[test]
fn fig6_each_optimised_signal_is_best_near_its_own_shape() {
    let result = skillmem_lab::experiment::fig6::run(1.0, &Default::default()).expect("runs");
    let mut worse_anywhere = false;
    for (index, _, mses) in &result.optimized {
        let best = mses
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map_or(0, |(i, _)| i + 1);
        assert!(
            best.abs_diff(*index) <= 5,
            "θ* of #{index} is best on #{best}"
        );
        assert!(mses[index - 1] < 0.05 * result.zero[index - 1]);
        worse_anywhere |= mses.iter().zip(&result.zero).any(|(m, z)| m > z);
    }
    assert!(
        worse_anywhere,
        "no optimised signal was worse than zero anywhere"
    );
}

/// Issue 9's fig5: PID alone misses #50 at 1 kg by ≥ 28 mm (the zero rows),
/// and PS(τ) after 10 samples tracks every panel's shape better than that.
#[test]
fn fig5_zero_rows_miss_by_28_mm_and_ten_samples_fix_them() {
    let panels = skillmem_lab::experiment::fig5::run(Arm2Robot::default(), 1.0, 11).expect("runs");
    let rms = |shape: usize, samples: usize, kind: &str| {
        panels
            .iter()
            .find(|p| p.shape == shape && p.samples == samples && p.kind == kind)
            .map(|p| p.rms_m)
            .expect("panel")
    };
    assert!(rms(50, 0, "zero") >= 0.028, "{}", rms(50, 0, "zero"));
    for shape in [1, 50, 100] {
        assert!(
            rms(shape, 10, "learned") < 0.25 * rms(shape, 0, "zero"),
            "#{shape}: {} vs {}",
            rms(shape, 10, "learned"),
            rms(shape, 0, "zero")
        );
    }
}

/// Issue 9's fig8ck on the flow model: after 20 samples PS(τ) brings
/// Affetto's hand closer to the path on every shown shape than zero
/// feed-forward (0.3 × on the smooth model; on flow ≤ 0.7 ×: 0.27–0.50
/// measured, `docs/figures/fig8ck.png`).
#[test]
fn fig8ck_twenty_samples_bring_the_hand_to_the_path() {
    let panels = skillmem_lab::experiment::fig8ck::run(5.0, 11).expect("runs");
    for shape in [1, 50, 100] {
        let rms = |samples: usize, kind: &str| {
            panels
                .iter()
                .find(|p| p.shape == shape && p.samples == samples && p.kind == kind)
                .map(|p| p.rms_m)
                .expect("panel")
        };
        eprintln!(
            "fig8ck #{shape}: {:.3} × zero",
            rms(20, "learned") / rms(0, "zero")
        );
        assert!(
            rms(20, "learned") < 0.7 * rms(0, "zero"),
            "#{shape}: {} vs {}",
            rms(20, "learned"),
            rms(0, "zero")
        );
    }
}

/// Issue 15's ILC figure on the smooth model: the lifted law with the
/// smooth model's settings (`--law lifted --ilc-gain-scale 3 --basis 30
/// --delay-method probe`,
/// K = 30 chosen on the tuning tasks #25 and #75; docs/ilc.md, "The DMP's
/// basis on the smooth model") brings Affetto's 1.6 s test tasks #1, #50
/// and #100 to ≤ 0.02 × their first (zero feed-forward) MSE within 10
/// rollouts (measured 0.0026, 0.0048, 0.0090; with the probe's bump of
/// half the height 0.0034, 0.0106, 0.0106, and 0.0073, 0.0099, 0.0133 with
/// `start_integrator = "carry"`). With the paper's K = 20 and the skill's
/// gains it does so on #1 and #50 (0.0040, 0.0132; #100 stays at 0.03–0.05).
#[test]
fn the_lifted_law_brings_the_short_affetto_tasks_down_within_ten_rollouts() {
    use skillmem_lab::experiment::{ilc, local};
    use skillmem_lab::lifted::LiftedGains;
    use skillmem_lab::optimize::IlcLaw;
    use skillmem_lab::skills::affetto::AFFETTO;
    use skillmem_robots::kind::PlantConfig;
    use skillmem_robots::robot::affetto::config::AffettoConfig;
    let smooth = PlantConfig::Affetto(AffettoConfig {
        model: skillmem_robots::plant::affetto::AffettoModel::Smooth,
        ..AffettoConfig::default()
    });
    // (K, gain scale, shapes): the smooth model's settings, then the paper's K.
    let cases: [(usize, f64, &[usize]); 2] = [(30, 3.0, &[1, 50, 100]), (20, 1.0, &[1, 50])];
    for (basis, gain_scale, shapes) in cases {
        let dmp = AFFETTO.dmp(Some(basis));
        for &shape in shapes {
            let make = local::factory(&smooth, dmp.clone()).expect("valid");
            let mut runner = make();
            let task = Task(vec![ShapeFamily::shape_of_index(shape), 1.6]);
            let out = ilc::run(
                &AFFETTO,
                runner.as_mut(),
                &task,
                &ilc::IlcOptions {
                    rollouts: Some(10),
                    law: Some(IlcLaw::Lifted(LiftedGains::default())),
                    gain_scale: Some(gain_scale),
                    basis: Some(basis),
                    delay_method: Some(DelayMethod::Probe),
                    ..ilc::IlcOptions::default()
                },
            )
            .expect("runs");
            let ratio = out.best_mse() / out.mse[0];
            eprintln!(
                "lifted ILC, K = {basis}, gains × {gain_scale}, #{shape} at 1.6 s: {ratio:.4} × first in 10 rollouts"
            );
            assert_eq!(out.rollouts(), 10);
            assert!(ratio <= 0.02, "K = {basis}, #{shape}: {ratio}");
        }
    }
}

/// The skill's delay probe on a fresh plant: on the flow model its pulse
/// response peaks inside issue 15's window of 120–320 ms (267 ms on every
/// plant seed tried; 0 ms before the probe's warm-up rollout, when the
/// plant's first rollout after rest was compared with the next ones) and
/// its correlation lag, the skill's ILC delay, is longer (333–367 ms); on
/// the smooth model the pulse peaks at 300 ms.
#[test]
fn the_delay_probe_reads_the_pulse_response_on_a_fresh_plant_of_either_model() {
    use skillmem_robots::plant::affetto::AffettoModel;
    let spec = affetto_spec(0);
    for (model, pulse) in [
        (AffettoModel::Flow, 0.12..=0.32),
        (AffettoModel::Smooth, 0.25..=0.35),
    ] {
        let mut runner = LocalRunner::new(AffettoRobot::of_model(model), spec.dmp.clone());
        let reading = Skill::probe_readings(&spec, &mut runner).expect("runs");
        let d = reading.pulse.expect("a response peak");
        assert!(pulse.contains(&d.seconds), "{model}: pulse {} s", d.seconds);
        if model == AffettoModel::Flow {
            let c = reading.correlation.expect("a positive correlation");
            assert!(
                (0.3..=0.4).contains(&c.seconds),
                "correlation {} s",
                c.seconds
            );
            assert_eq!(reading.for_method(spec.ilc.delay_method), Some(c));
        }
    }
}

/// The floor rule on arm2: after three consolidations of one task, the same
/// task starts from PS(τ) within 25 % of what ILC reached there and stops
/// after its first rollout, on the floor rule.
#[test]
fn a_task_that_starts_at_its_neighbours_floor_stops_after_one_rollout() {
    use skillmem_lab::stop::StopReason;
    let spec = arm2_spec(3);
    assert_eq!(spec.ilc.stop.floor_margin, Some(0.25));
    let mut runner = LocalRunner::new(Arm2Robot::default(), spec.dmp.clone());
    let mut skill = Skill::new(spec).expect("valid spec");
    let task = Task(vec![ShapeFamily::shape_of_index(50), 1.0]);
    let mut reports = Vec::new();
    for _ in 0..4 {
        reports.push(skill.train(&mut runner, &task).expect("runs"));
    }
    assert!(reports[0].rollouts > 3, "{:?}", reports[0]);
    let last = &reports[3];
    assert_eq!(
        (last.reason, last.rollouts),
        (StopReason::Floor, 1),
        "{reports:?}"
    );
}
