//! Waiting for the other side of a declaration: a subscriber for a publisher,
//! a queryable for a querier.
//!
//! A `put` before zenoh knows a matching subscriber is lost, and a `get`
//! before it knows the queryable returns nothing. These waits block until the
//! match is known or the timeout passes. They are driven by zenoh's matching
//! listener: the current status is read once after the listener is declared
//! (so a match that already exists is seen), then only changes are awaited —
//! no polling, no sleep.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use skillmem_shared::keys::Query;
use skillmem_shared::wire::Message;
use zenoh::handlers::DefaultHandler;
use zenoh::matching::{MatchingListenerBuilder, MatchingStatus};
use zenoh::Wait;

use crate::node::{z, Node, Publisher, TransportError};

/// `now`: the status read after the listener was declared; `changes`: what
/// the listener reports from then on.
fn wait_for_match(
    now: bool,
    changes: &mpsc::Receiver<bool>,
    timeout: Duration,
) -> Result<bool, TransportError> {
    if now {
        return Ok(true);
    }
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match changes.recv_timeout(left) {
            Ok(true) => return Ok(true),
            Ok(false) => {}
            Err(mpsc::RecvTimeoutError::Timeout) => return Ok(false),
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(TransportError::Zenoh(
                    "matching listener closed while waiting".into(),
                ))
            }
        }
    }
}

impl Node {
    /// Waits until a queryable matching `query` is known, at most `timeout`.
    pub fn wait_queryable<Req, Rep>(
        &self,
        query: &Query<Req, Rep>,
        timeout: Duration,
    ) -> Result<bool, TransportError> {
        self.wait_queryable_key(query.key(), timeout)
    }

    /// Waits until a queryable on `key` is known (a JSON status key), at
    /// most `timeout`.
    pub fn wait_queryable_key(&self, key: &str, timeout: Duration) -> Result<bool, TransportError> {
        let querier = self
            .session()
            .declare_querier(key.to_string())
            .wait()
            .map_err(z)?;
        listen_then_wait(
            querier.matching_listener(),
            || querier.matching_status().wait(),
            timeout,
        )
    }
}

impl<M: Message> Publisher<M> {
    /// Waits until a subscriber is known, at most `timeout`.
    pub fn wait_matching(&self, timeout: Duration) -> Result<bool, TransportError> {
        wait_for_subscriber(&self.inner, timeout)
    }

    /// Whether a subscriber is known now (no wait; `true` when zenoh cannot
    /// tell, so that a message is put rather than held).
    #[must_use]
    pub fn has_subscribers(&self) -> bool {
        self.inner
            .matching_status()
            .wait()
            .map_or(true, |m| m.matching())
    }
}

/// Waits until `publisher` has a matching subscriber, at most `timeout`.
pub(crate) fn wait_for_subscriber(
    publisher: &zenoh::pubsub::Publisher<'_>,
    timeout: Duration,
) -> Result<bool, TransportError> {
    listen_then_wait(
        publisher.matching_listener(),
        || publisher.matching_status().wait(),
        timeout,
    )
}

/// Declares `listener`, then reads the status `now` (so that a match that
/// already exists is seen), then waits for a change to matching.
fn listen_then_wait(
    listener: MatchingListenerBuilder<'_, DefaultHandler>,
    now: impl FnOnce() -> zenoh::Result<MatchingStatus>,
    timeout: Duration,
) -> Result<bool, TransportError> {
    let (tx, rx) = mpsc::channel();
    let _listener = listener
        .callback(move |s| {
            let _ = tx.send(s.matching());
        })
        .wait()
        .map_err(z)?;
    wait_for_match(now().map_err(z)?.matching(), &rx, timeout)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_match_now_or_a_later_change_ends_the_wait_and_silence_times_out() {
        let (tx, rx) = mpsc::channel();
        assert!(wait_for_match(true, &rx, Duration::ZERO).expect("ok"));
        tx.send(false).expect("send");
        tx.send(true).expect("send");
        assert!(wait_for_match(false, &rx, Duration::from_secs(5)).expect("ok"));
        assert!(!wait_for_match(false, &rx, Duration::from_millis(20)).expect("ok"));
        drop(tx);
        assert!(wait_for_match(false, &rx, Duration::from_secs(5)).is_err());
    }
}
