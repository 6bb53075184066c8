//! A raw zenoh ping-pong, the baseline of the θ-hop benchmark.
//!
//! The `z_ping`/`z_pong` idiom on raw bytes, without skillmem's keys or
//! codec: the pong side republishes every sample of `<prefix>/ping` on
//! `<prefix>/pong` from inside the subscriber callback; the ping side
//! publishes a payload and waits for it to come back, one round trip at a
//! time, so that a benchmark can interleave it with the system's own round
//! trips. Same session configuration as the system's own traffic
//! ([`crate::Node::open`]).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use zenoh::qos::CongestionControl;
use zenoh::Wait;

use crate::matching::wait_for_subscriber;
use crate::node::{z, Handle, Node, TransportError};

impl Node {
    /// Echoes `<prefix>/ping` to `<prefix>/pong` until the handle drops.
    pub fn raw_pong(&self, prefix: &str) -> Result<Handle, TransportError> {
        let publisher = self
            .session()
            .declare_publisher(format!("{prefix}/pong"))
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(z)?;
        let sub = self
            .session()
            .declare_subscriber(format!("{prefix}/ping"))
            .callback(move |sample| {
                let _ = publisher.put(sample.payload().clone()).wait();
            })
            .wait()
            .map_err(z)?;
        Ok(Handle::new(sub))
    }

    /// A pinger on `<prefix>/ping` → `<prefix>/pong` with payloads of
    /// `payload_len` bytes; waits (≤ 10 s) until the pong side is matched.
    pub fn raw_pinger(
        &self,
        prefix: &str,
        payload_len: usize,
    ) -> Result<RawPinger, TransportError> {
        let (tx, rx) = mpsc::channel();
        let subscriber = self
            .session()
            .declare_subscriber(format!("{prefix}/pong"))
            .callback(move |_| {
                let _ = tx.send(());
            })
            .wait()
            .map_err(z)?;
        let publisher = self
            .session()
            .declare_publisher(format!("{prefix}/ping"))
            .congestion_control(CongestionControl::Block)
            .express(true)
            .wait()
            .map_err(z)?;
        if !wait_for_subscriber(&publisher, Duration::from_secs(10))? {
            return Err(TransportError::Zenoh(
                "no pong subscriber within 10 s".into(),
            ));
        }
        Ok(RawPinger {
            publisher,
            replies: rx,
            payload: vec![0xA5u8; payload_len],
            _subscriber: Handle::new(subscriber),
        })
    }
}

/// The ping side of the raw ping-pong ([`Node::raw_pinger`]).
pub struct RawPinger {
    publisher: zenoh::pubsub::Publisher<'static>,
    replies: mpsc::Receiver<()>,
    payload: Vec<u8>,
    _subscriber: Handle,
}

impl RawPinger {
    /// One round trip, timed as zenoh's own `z_ping` times it: from just
    /// before the `put` to the reply in the calling thread (≤ 5 s).
    pub fn round_trip(&mut self) -> Result<Duration, TransportError> {
        let sent = Instant::now();
        self.publisher.put(self.payload.clone()).wait().map_err(z)?;
        self.replies
            .recv_timeout(Duration::from_secs(5))
            .map_err(|_| TransportError::Zenoh("pong lost".into()))?;
        Ok(sent.elapsed())
    }
}
