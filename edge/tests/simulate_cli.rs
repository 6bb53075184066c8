//! `skillmem-edge simulate` as a user runs it: files in, files out, exit codes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_skillmem-edge"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skillmem-sim-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn run(dir: &Path, input: &str) -> (i32, String, Option<String>) {
    let (inp, out) = (dir.join("in.csv"), dir.join("out.csv"));
    let _ = std::fs::remove_file(&out);
    std::fs::write(&inp, input).expect("write input");
    let o = bin()
        .args(["simulate", "--plant", "arm2", "--load", "1.5", "--torques"])
        .arg(&inp)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run skillmem-edge");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        std::fs::read_to_string(&out).ok(),
    )
}

#[test]
fn writes_one_state_row_per_input_row() {
    let dir = temp_dir("ok");
    let mut input = String::from("t,tau1,tau2\n");
    for i in 0..1000 {
        input += &format!("{:.3},{},{}\n", i as f64 * 0.001, 10.0, -1.0);
    }
    let (code, stderr, out) = run(&dir, &input);
    assert_eq!(code, 0, "{stderr}");
    let out = out.expect("output written");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "t,q_a1,q_p1,q_a2,q_p2");
    assert_eq!(lines.len(), 1001);
    assert!(lines[1].starts_with("0.001000,"), "{}", lines[1]);
    assert!(lines[1000].starts_with("1.000000,"), "{}", lines[1000]);
    let last: Vec<f64> = lines[1000]
        .split(',')
        .map(|v| v.parse().expect("number"))
        .collect();
    assert!(last.iter().all(|v| v.is_finite()));
}

#[test]
fn bad_input_exits_2_naming_the_line_and_writes_nothing() {
    let dir = temp_dir("bad");
    for (input, needle) in [
        ("t,tau1\n0,1\n", "tau2"),
        ("t,tau1,tau2\n0,1,2\n0.001,nan,2\n", "line 3"),
        ("t,tau1,tau2\n0,1,2\n0.002,1,2\n", "line 3"),
        ("t,tau1,tau2\n0,1,2\n0.001,x,2\n", "line 3"),
    ] {
        let (code, stderr, out) = run(&dir, input);
        assert_eq!(code, 2, "input {input:?}: {stderr}");
        assert!(stderr.contains(needle), "input {input:?}: {stderr}");
        assert!(stderr.contains("in.csv"), "names the file: {stderr}");
        assert!(out.is_none(), "no partial output");
    }
}

#[test]
fn missing_file_is_an_error_and_help_explains_the_formats() {
    let o = bin()
        .args([
            "simulate",
            "--torques",
            "/nonexistent/in.csv",
            "--out",
            "/tmp/x.csv",
        ])
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/in.csv"));
    let help = bin().args(["simulate", "--help"]).output().expect("run");
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("t,tau1,tau2") && text.contains("t,q_a1,q_p1,q_a2,q_p2"),
        "{text}"
    );
}
