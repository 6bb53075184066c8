//! The simulated Affetto's flags (`--plant-seed`, `--start-integrator`,
//! `--friction-scale`) and a probing `--delay-method` are refused, by name,
//! for a plant they do not apply to, before anything runs; so is an oracle
//! of no runs.

use std::process::Command;

/// `skillmem-learner experiment <args> --out <temp>/skillmem-arm-flags-<tag>-<pid>`:
/// whether it succeeded, its stderr and the output directory.
fn experiment(tag: &str, args: &[&str]) -> (bool, String, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("skillmem-arm-flags-{tag}-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_skillmem-learner"))
        .arg("experiment")
        .args(args)
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        dir,
    )
}

fn ilc(args: &[&str]) -> (bool, String) {
    let (ok, err, _) = experiment("ilc", &[&["ilc", "--shape", "50"], args].concat());
    (ok, err)
}

#[test]
fn affetto_flags_are_refused_for_arm2_and_a_bad_rule_by_name() {
    for flag in [
        ["--plant-seed", "2"],
        ["--start-integrator", "mean"],
        ["--friction-scale", "0.5"],
    ] {
        let (ok, err) = ilc(&["--plant", "arm2", "--load", "1", flag[0], flag[1]]);
        assert!(!ok, "{flag:?} on arm2 ran");
        assert!(err.contains(flag[0]), "{err}");
    }
    let (ok, err) = ilc(&[
        "--plant",
        "affetto",
        "--duration",
        "1.6",
        "--start-integrator",
        "reset",
    ]);
    assert!(!ok);
    assert!(err.contains("carry, mean"), "{err}");
}

#[test]
fn the_friction_scale_is_refused_for_the_smooth_model_the_robot_and_a_negative_factor() {
    let affetto = ["--plant", "affetto", "--duration", "1.6", "--rollouts", "1"];
    let (ok, err) = ilc(&[
        &affetto[..],
        &["--model", "smooth", "--friction-scale", "0.5"],
    ]
    .concat());
    assert!(!ok, "ran on the smooth model");
    assert!(
        err.contains("--friction-scale") && err.contains("smooth"),
        "{err}"
    );
    let (ok, err) = ilc(&[&affetto[..], &["--friction-scale=-1"]].concat());
    assert!(!ok, "ran with friction × −1");
    assert!(err.contains("--friction-scale"), "{err}");
    let (ok, err) = ilc(&[
        "--plant",
        "affetto-udp",
        "--duration",
        "1.6",
        "--friction-scale",
        "1",
    ]);
    assert!(!ok, "ran on the robot");
    assert!(err.contains("--friction-scale"), "{err}");
}

/// A probing delay method needs a probe task: arm2 has none, so
/// `--delay-method probe` is refused by name there, on `experiment ilc` and
/// on fig7, before anything runs; an unknown method names the known ones.
#[test]
fn a_probing_delay_method_is_refused_for_arm2_and_an_unknown_one_by_name() {
    for method in ["probe", "probe-correlation"] {
        let (ok, err) = ilc(&["--plant", "arm2", "--load", "1", "--delay-method", method]);
        assert!(!ok, "--delay-method {method} on arm2 ran");
        assert!(
            err.contains("--delay-method") && err.contains("no probe task"),
            "{err}"
        );
    }
    let (ok, err, _) = experiment("7", &["fig7", "--quick", "--delay-method", "probe"]);
    assert!(!ok, "fig7 ran with a probe");
    assert!(err.contains("no probe task"), "{err}");
    // … and on the memory's cross-validation, before it converges a sample.
    let (ok, err, dir) = experiment(
        "mem",
        &["memory", "--plant", "arm2", "--delay-method", "probe"],
    );
    assert!(!ok, "experiment memory ran with a probe");
    assert!(
        err.contains("--delay-method") && err.contains("no probe task"),
        "{err}"
    );
    assert!(!dir.join("dataset.json").exists(), "a dataset was made");
    // --align needs a probe reading or a delay: arm2 gives neither.
    let (ok, err, dir) = experiment("mem", &["memory", "--plant", "arm2", "--align", "true"]);
    assert!(!ok, "experiment memory aligned without a delay");
    assert!(
        err.contains("--align-delay-ms") && err.contains("cross-correlation"),
        "{err}"
    );
    assert!(!dir.join("dataset.json").exists(), "a dataset was made");
    let (ok, err) = ilc(&[
        "--plant",
        "affetto",
        "--duration",
        "1.6",
        "--delay-method",
        "pulse",
    ]);
    assert!(!ok);
    assert!(err.contains("probe-correlation"), "{err}");
    // A fixed delay measures nothing: with a method too, both are named.
    let (ok, err) = ilc(&[
        "--plant",
        "affetto",
        "--duration",
        "1.6",
        "--delay-ms",
        "300",
        "--delay-method",
        "probe",
    ]);
    assert!(!ok, "ran with both");
    assert!(
        err.contains("--delay-method") && err.contains("--delay-ms"),
        "{err}"
    );
    // fig8b runs its grid on one probed delay.
    let (ok, err, _) = experiment(
        "8b",
        &["fig8b", "--quick", "--delay-method", "cross-correlation"],
    );
    assert!(!ok, "fig8b ran without a probe");
    assert!(err.contains("--delay-method cross-correlation"), "{err}");
}

/// An oracle needs a run per test task: `--oracle-runs 0` is refused by
/// name before anything runs.
#[test]
fn an_oracle_of_no_runs_is_refused_by_name() {
    let (ok, err, _) = experiment("or", &["fig7", "--quick", "--oracle-runs", "0"]);
    assert!(!ok, "fig7 ran with no oracle run");
    assert!(err.contains("--oracle-runs"), "{err}");
}
