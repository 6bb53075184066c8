//! The simulated Affetto's flags (`--plant-seed`, `--start-integrator`)
//! are refused, by name, for a plant they do not apply to, before anything
//! runs.

use std::process::Command;

fn ilc(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_skillmem-learner"))
        .args(["experiment", "ilc", "--shape", "50"])
        .args(args)
        .arg("--out")
        .arg(std::env::temp_dir().join(format!("skillmem-arm-flags-{}", std::process::id())))
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn affetto_flags_are_refused_for_arm2_and_a_bad_rule_by_name() {
    for flag in [["--plant-seed", "2"], ["--start-integrator", "mean"]] {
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
