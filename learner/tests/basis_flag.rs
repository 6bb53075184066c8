//! `--basis B` reaches both sides of a run from the command line: the skill
//! that encodes θ and the runner that decodes it. A θ of another size is
//! refused by the rollout's builder, so a flag forwarded to one side only
//! fails the run; and a basis outside 2–256 is refused by name.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner"))
}

/// `experiment ilc` on arm2's shape #50 at 1 kg with `args`, writing to `out`.
fn ilc_on_arm2(args: &[&str], out: &Path) -> Output {
    Command::new(exe())
        .args([
            "experiment",
            "ilc",
            "--plant",
            "arm2",
            "--shape",
            "50",
            "--load",
            "1",
        ])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("runs")
}

#[test]
fn experiment_ilc_runs_with_another_basis_and_refuses_a_bad_one() {
    let out = std::env::temp_dir().join(format!("skillmem-basis-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let run = ilc_on_arm2(&["--rollouts", "3", "--basis", "8"], &out);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("ilc.csv")).expect("ilc.csv");
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    let bad = ilc_on_arm2(&["--basis", "1"], &out);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--basis"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}
