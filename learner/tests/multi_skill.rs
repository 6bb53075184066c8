//! One learner process, two skills: `train --config` on a copy of
//! deploy/learner-multi.toml trains arm2 and Affetto at once, each on its own
//! edge, into its own memory directory; both status queryables answer; and a
//! learner killed with SIGKILL mid-session and started again resumes both
//! memories: each keeps, bit for bit, every entry journalled before the
//! kill and learns each of the session's tasks once, and arm2's (whose
//! plant repeats exactly) ends bit for bit where an uninterrupted run ends
//! (issue 16).
//!
//! Processes: an arm2 edge and an Affetto edge (`edge-worker`, max pacing)
//! that run throughout, and `skillmem-learner train` processes on the same
//! port, connected to both.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::store::{self, export};
use skillmem_robots::kind::PlantKind;
use skillmem_shared::keys;
use skillmem_shared::msg::{LearnerStatus, NodeId};
use skillmem_shared::wire;
use skillmem_transport::{Node, ZenohConfig};

mod common;

const ARM2_SAMPLES: u64 = 4;
const AFFETTO_SAMPLES: u64 = 3;

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_skillmem-learner"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skillmem-multi-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// deploy/learner-multi.toml with the memory directories under `dir` and
/// smaller sessions, written to `dir/learner.toml`.
fn config(dir: &Path) -> PathBuf {
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy/learner-multi.toml"),
    )
    .expect("deploy/learner-multi.toml");
    let mut text = shipped;
    for skill in ["arm2", "affetto"] {
        let from = format!("memory_dir = \"memory/{skill}\"");
        assert!(text.contains(&from), "{from}");
        text = text.replace(
            &from,
            &format!("memory_dir = {:?}", dir.join(skill).display().to_string()),
        );
    }
    // The arm2 session first, then Affetto's.
    let (a, b) = text.split_once("samples = 8").expect("arm2's session");
    let b = b.replacen("samples = 8", &format!("samples = {AFFETTO_SAMPLES}"), 1);
    let text = format!("{a}samples = {ARM2_SAMPLES}{b}");
    std::fs::create_dir_all(dir).expect("dir");
    let path = dir.join("learner.toml");
    std::fs::write(&path, text).expect("write");
    path
}

/// `train --config` on `port`, connected to both edges.
fn train(port: u16, config: &Path) -> Command {
    let mut c = Command::new(exe());
    c.arg("train")
        .arg("--config")
        .arg(config)
        .args(["--wait-s", "30"])
        .args(["--listen", &format!("tcp/127.0.0.1:{port}")])
        .args(["--connect", &format!("tcp/127.0.0.1:{}", port + 1)])
        .args(["--connect", &format!("tcp/127.0.0.1:{}", port + 2)])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    c
}

/// Runs `c` to completion (≤ 240 s); returns its stderr.
fn run(c: Command) -> String {
    common::run_to_end(c, Duration::from_secs(240))
}

/// Edge `<plant>-1` of `plant` on `port`, connected to the learner's.
fn edge(plant: PlantKind, port: u16, learner: u16) -> EdgeProcesses {
    let program = EdgeProgram {
        path: exe(),
        subcommand: vec!["edge-worker".into()],
    }
    .with_plant(plant);
    EdgeProcesses::spawn(&program, &format!("{plant}-"), 1, port, learner, "max").expect("edge")
}

fn sessions_done(log: &str) -> usize {
    log.lines()
        .filter(|l| l.contains("session done: model version"))
        .count()
}

#[test]
fn one_learner_trains_two_skills_and_a_kill_resumes_both_bit_for_bit() {
    let port = 17_760;
    let _arm2 = edge(PlantKind::Arm2, port + 1, port);
    let _affetto = edge(PlantKind::Affetto, port + 2, port);
    let (reference, crashed) = (temp("reference"), temp("crashed"));

    // Uninterrupted: both sessions, each logged done once, each memory full.
    let log = run(train(port, &config(&reference)));
    assert_eq!(sessions_done(&log), 2, "{log}");
    for (skill, n) in [("arm2", ARM2_SAMPLES), ("affetto", AFFETTO_SAMPLES)] {
        assert!(
            log.contains(&format!("{skill}: session done: model version {n}")),
            "{log}"
        );
        let (i, _, _) =
            store::inspect(&reference.join(skill), store::fresh_state).expect("inspect");
        assert_eq!((i.skill.as_str(), i.samples), (skill, n));
    }

    // Killed (SIGKILL) once both skills consolidated a sample, then again.
    let mut child = train(port, &config(&crashed))
        .spawn()
        .expect("learner starts");
    let stderr = child.stderr.take().expect("piped");
    let mut seen = Vec::new();
    let versions = |seen: &[String], skill: &str| {
        seen.iter()
            .filter(|l| l.starts_with(&format!("{skill}:   version")))
            .count()
    };
    for line in BufReader::new(stderr).lines().map_while(Result::ok) {
        seen.push(line);
        if versions(&seen, "arm2") >= 2 && versions(&seen, "affetto") >= 1 {
            child.kill().expect("SIGKILL");
            break;
        }
    }
    let _ = child.wait();
    let killed: Vec<export::Export> = ["arm2", "affetto"]
        .iter()
        .map(|s| export::export(&crashed.join(s)).expect("export"))
        .collect();
    let before: Vec<u64> = ["arm2", "affetto"]
        .iter()
        .map(|s| {
            store::inspect(&crashed.join(s), store::fresh_state)
                .expect("inspect")
                .0
                .samples
        })
        .collect();
    assert!(
        before[0] >= 2
            && before[1] >= 1
            && (before[0] < ARM2_SAMPLES || before[1] < AFFETTO_SAMPLES),
        "killed after {before:?} samples: {seen:?}"
    );

    // Restarted (and serving on): both resume, and then each skill's status
    // queryable answers with its last version.
    // A node the restarted learner connects to (a peer does not retry its
    // connect endpoints, so it listens first).
    let monitor = Node::open(&ZenohConfig::loopback(port + 5, &[])).expect("zenoh");
    let mut child = train(port, &config(&crashed))
        .args(["--connect", &format!("tcp/127.0.0.1:{}", port + 5)])
        .arg("--keep-serving")
        .spawn()
        .expect("learner restarts");
    let stderr = child.stderr.take().expect("piped");
    let mut child = common::KillOnDrop::from_child(child);
    let mut log = Vec::new();
    for line in BufReader::new(stderr).lines().map_while(Result::ok) {
        log.push(line);
        if sessions_done(&log.join("\n")) == 2 {
            break;
        }
    }
    let log = log.join("\n");
    assert_eq!(sessions_done(&log), 2, "{log}");
    let learner = NodeId::new("learner-1").expect("valid");
    for (skill, n) in [("arm2", ARM2_SAMPLES), ("affetto", AFFETTO_SAMPLES)] {
        let key = keys::status(&NodeId::new(skill).expect("valid"), &learner);
        assert!(
            monitor
                .wait_queryable_key(&key, Duration::from_secs(20))
                .expect("matching"),
            "no status queryable for {skill}"
        );
        let raw = monitor
            .query_raw(&key, Duration::from_secs(5))
            .expect("query");
        let status: LearnerStatus = wire::from_json(raw.first().expect("an answer")).expect("json");
        assert_eq!(
            (
                status.skill.as_str(),
                status.learner.as_str(),
                status.model_version
            ),
            (skill, "learner-1", n)
        );
    }
    child.kill();
    for (skill, n, done) in [
        ("arm2", ARM2_SAMPLES, before[0]),
        ("affetto", AFFETTO_SAMPLES, before[1]),
    ] {
        if done > 0 && done < n {
            assert!(
                log.contains(&format!(
                    "{skill}: resuming session 1: {done} of {n} tasks consolidated already"
                )),
                "{log}"
            );
        }
        let a = export::export(&reference.join(skill)).expect("export reference");
        let b = export::export(&crashed.join(skill)).expect("export crashed");
        let (ib, sb, _) = store::inspect(&crashed.join(skill), store::fresh_state).expect("b");
        assert_eq!(ib.samples, n, "{skill}");
        // Nothing the killed learner journalled is lost or changed: its
        // entries, bit for bit, begin the resumed memory's.
        let k = &killed[usize::from(skill == "affetto")];
        assert_eq!(b.entries[..k.entries.len()], k.entries[..], "{skill}");
        // Each of the session's tasks once, in order, as uninterrupted.
        let tasks = |e: &export::Export| {
            e.entries
                .iter()
                .filter_map(|e| match e {
                    store::Entry::Sample(s) => Some(s.task.clone()),
                    _ => None,
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(tasks(&b), tasks(&a), "{skill}");
        if skill == "arm2" {
            // arm2's plant repeats exactly, so the whole memory is the
            // uninterrupted run's, bit for bit. (Affetto's edge carries its
            // arm's state and its pneumatics' noise from rollout to rollout:
            // the rollouts after the restart are other rollouts.)
            assert_eq!(b.entries, a.entries, "{skill}");
            let (_, sa, _) = store::inspect(&reference.join(skill), store::fresh_state).expect("a");
            assert_eq!(sa, sb, "{skill}");
        }
    }
    let _ = std::fs::remove_dir_all(&reference);
    let _ = std::fs::remove_dir_all(&crashed);
}
