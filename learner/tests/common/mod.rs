//! Helpers shared by the multi-process tests.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use skillmem_shared::keys;
use skillmem_shared::msg::{EdgeStatus, NodeId};
use skillmem_shared::wire;
use skillmem_transport::Node;

/// Waits until an edge's JSON status satisfies `ready` (bounded): subscribes
/// to its pushed changes, then asks once for the state before the
/// subscription, then waits for changes — no polling.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn wait_status(
    node: &Node,
    skill: &str,
    edge: &NodeId,
    ready: impl Fn(&EdgeStatus) -> bool,
) -> Option<EdgeStatus> {
    let key = keys::status(&NodeId::new(skill).expect("valid skill name"), edge);
    let (tx, rx) = mpsc::channel();
    let _changes = node
        .subscribe_raw(&key, move |json| {
            let _ = tx.send(json);
        })
        .expect("subscribe");
    let deadline = Instant::now() + Duration::from_secs(20);
    // A query before the edge's queryable is known returns nothing (a node
    // just opened), and an idle edge pushes no change.
    node.wait_queryable_key(&key, Duration::from_secs(10))
        .expect("matching");
    let current = node.query_raw(&key, Duration::from_secs(2)).expect("query");
    let mut seen = current.into_iter();
    loop {
        let json = match seen.next() {
            Some(json) => json,
            None => rx
                .recv_timeout(deadline.saturating_duration_since(Instant::now()))
                .ok()?,
        };
        if let Some(s) = wire::from_json::<EdgeStatus>(&json)
            .ok()
            .filter(|s| ready(s))
        {
            return Some(s);
        }
    }
}

/// An arm2 edge process (`edge-worker --config`) whose `[zenoh]` section is
/// `zenoh` (TOML lines), written to `dir/<id>.toml`; killed when dropped,
/// however the test ends.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub struct EdgeChild(std::process::Child);

#[allow(dead_code)]
impl EdgeChild {
    /// Starts edge `id` with the given `[zenoh]` lines.
    pub fn start(dir: &std::path::Path, id: &str, zenoh: &str) -> Self {
        let toml = dir.join(format!("{id}.toml"));
        std::fs::write(
            &toml,
            format!(
                "[edge]\nid = \"{id}\"\nskill = \"arm2\"\npacing = \"max\"\n\n[plant]\nkind = \"arm2\"\n\n[zenoh]\n{zenoh}\n"
            ),
        )
        .expect("edge config");
        Self(
            std::process::Command::new(env!("CARGO_BIN_EXE_skillmem-learner"))
                .arg("edge-worker")
                .arg("--config")
                .arg(&toml)
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .spawn()
                .expect("edge starts"),
        )
    }
}

impl Drop for EdgeChild {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A child process killed (SIGKILL) when dropped, however the test ends.
#[allow(dead_code)]
pub struct KillOnDrop(std::process::Child);

#[allow(dead_code)]
impl KillOnDrop {
    /// Spawns `c`, stdin closed.
    pub fn spawn(mut c: std::process::Command) -> Self {
        Self(
            c.stdin(std::process::Stdio::null())
                .spawn()
                .expect("process starts"),
        )
    }

    /// Takes over a running child.
    pub fn from_child(child: std::process::Child) -> Self {
        Self(child)
    }

    /// SIGKILL now, and reap.
    pub fn kill(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Runs `c` to completion within `limit`, its stderr piped; returns that
/// stderr, asserting the process succeeded (killed past the limit).
#[allow(dead_code)]
pub fn run_to_end(mut c: std::process::Command, limit: Duration) -> String {
    use std::io::{BufRead, BufReader};
    let mut child = c
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("process starts");
    let stderr = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            s.push_str(&line);
            s.push('\n');
        }
        s
    });
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let text = reader.join().expect("reader");
            assert!(status.success(), "process failed: {status}\n{text}");
            return text;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("process did not finish in {} s", limit.as_secs());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
