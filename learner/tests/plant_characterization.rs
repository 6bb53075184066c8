//! `experiment plant` on both Affetto models (issue 15): the `smooth` model
//! is nearly repeatable (two identical rollouts differ by < 1 % of the
//! PIDF-only MSE), the `flow` model is not (≥ 1 % on every test task), and
//! neither adds much of its own to the error above the motion's 8th
//! harmonic (< 0.8 % RMS; the PIDF limit cycle of k_F = 1 on the flow model
//! put the second difference of q at 2.5× the noise's). The limit-cycle
//! check at rest is `edge/robots/tests/affetto_flow.rs`.

use skillmem_lab::experiment::{local, plant};
use skillmem_lab::skills::affetto::AFFETTO;
use skillmem_robots::kind::PlantConfig;
use skillmem_robots::plant::affetto::AffettoModel;
use skillmem_robots::robot::affetto::config::AffettoConfig;

fn characterize(model: AffettoModel) -> plant::PlantReport {
    let plant = PlantConfig::Affetto(AffettoConfig {
        model,
        ..AffettoConfig::default()
    });
    let make = local::factory(&plant, (AFFETTO.spec)(0).dmp).expect("valid");
    let mut runner = make();
    plant::run(&AFFETTO, model.name(), runner.as_mut(), &|_| {}).expect("runs")
}

#[test]
fn the_flow_model_scatters_as_a_robot_does_and_the_smooth_one_does_not() {
    let flow = characterize(AffettoModel::Flow);
    let smooth = characterize(AffettoModel::Smooth);
    let (lo, _) = flow.repeat_ratio_range();
    let (_, hi) = smooth.repeat_ratio_range();
    eprintln!(
        "repeat / pidf: flow ≥ {lo:.4}, smooth ≤ {hi:.4}; osc flow {:.3}, smooth {:.3}; probe {:?} / {:?}",
        flow.max_osc(),
        smooth.max_osc(),
        flow.probe_delay_s,
        smooth.probe_delay_s
    );
    assert_eq!(flow.rows.len(), 9);
    assert!(lo >= 0.01, "flow: repeat_mse only {lo} of pidf_mse");
    assert!(hi < 0.01, "smooth: repeat_mse {hi} of pidf_mse");
    for report in [&flow, &smooth] {
        assert!(
            report.max_osc() < 0.8,
            "{}: osc {}",
            report.plant,
            report.max_osc()
        );
        for r in &report.rows {
            assert!(r.pidf_mse.is_finite() && r.pidf_mse < 60.0, "{r:?}");
        }
    }
    // Both models' pulse probes read the loop's delay inside issue 15's
    // window; the flow model's ILC delay, the probe's correlation lag, is
    // longer (docs/plant.md).
    let d = smooth.probe_delay_s.expect("the probe finds a peak");
    assert!((0.12..=0.32).contains(&d), "smooth: probe {d} s");
    let d = flow.probe_delay_s.expect("the probe finds a peak");
    assert!((0.12..=0.32).contains(&d), "flow: probe {d} s");
    let d = flow.correlation_delay_s.expect("a correlation lag");
    assert!((0.3..=0.4).contains(&d), "flow: correlation lag {d} s");
    let dir = std::env::temp_dir().join(format!("skillmem-plant-{}", std::process::id()));
    let md = plant::write(&AFFETTO, &flow, &dir).expect("writes");
    let csv = std::fs::read_to_string(dir.join("plant.csv")).expect("csv");
    assert!(
        csv.starts_with("shape,duration_s,pidf_mse,repeat_mse\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 10);
    assert!(md.contains("Delay probe"), "{md}");
    let _ = std::fs::remove_dir_all(dir);
}
