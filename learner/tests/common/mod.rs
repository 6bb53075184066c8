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
