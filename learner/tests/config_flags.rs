//! The learner's flags override its configuration file, field by field, as
//! the edge's do: `train --config deploy/learner.toml --samples 2` trains 2
//! samples (the file says 8), on the endpoints and memory directory the
//! flags give, and the fields no flag gives are the file's (here its seed,
//! set to 5 in a copy of the shipped file).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::store;

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner"))
}

#[test]
fn train_flags_override_the_configuration_file() {
    let port = 17_710;
    let program = EdgeProgram {
        path: exe(),
        subcommand: vec!["edge-worker".into()],
    };
    let _edge = EdgeProcesses::spawn(&program, "edge-", 1, port + 1, port, "max").expect("edge");
    let memory = std::env::temp_dir().join(format!("skillmem-config-flags-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&memory);
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/learner.toml"),
    )
    .expect("deploy/learner.toml");
    assert!(shipped.contains("\nseed = 1\n"), "{shipped}");
    let config =
        std::env::temp_dir().join(format!("skillmem-config-flags-{}.toml", std::process::id()));
    std::fs::write(&config, shipped.replace("\nseed = 1\n", "\nseed = 5\n")).expect("write");
    let mut child = Command::new(exe())
        .arg("train")
        .arg("--config")
        .arg(&config)
        .args(["--samples", "2", "--wait-s", "30"])
        .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
        .args(["--connect", &format!("tcp/127.0.0.1:{}", port + 1)])
        .arg("--memory")
        .arg(&memory)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("learner starts");
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("train did not finish in 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "train failed: {status}");
    let (inspection, _, _) = store::inspect(&memory, store::fresh_state).expect("inspect");
    assert_eq!(
        inspection.samples, 2,
        "the flag's 2 samples, not the file's 8"
    );
    assert_eq!(inspection.meta.skill, "arm2", "the file's skill");
    assert_eq!(
        inspection.meta.memory.seed, 5,
        "the file's seed, no flag gave one"
    );
    let _ = std::fs::remove_dir_all(&memory);
    let _ = std::fs::remove_file(&config);
}

#[test]
fn the_help_says_the_flags_override_the_file() {
    let out = Command::new(exe())
        .args(["train", "--help"])
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("the flags below override it"), "{text}");
    assert!(text.contains("[default: 8, or the file's]"), "{text}");
}
