//! A raw zenoh ping-pong, the baseline of the θ-hop benchmark.
//!
//! The `z_ping`/`z_pong` idiom on raw bytes, without skillmem's keys or
//! codec: the pong side republishes every sample of `<prefix>/ping` on
//! `<prefix>/pong` from inside the subscriber callback; the ping side
//! publishes a payload and waits for it to come back. Same session
//! configuration as the system's own traffic ([`crate::Node::open`]).

use std::sync::mpsc;
use std::time::{Duration, Instant};

use zenoh::qos::CongestionControl;
use zenoh::Wait;

use crate::node::{Handle, Node, TransportError};

fn z(e: zenoh::Error) -> TransportError {
    TransportError::Zenoh(e.to_string())
}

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

    /// Round-trip times of `count` pings of `payload_len` bytes, one every
    /// `interval` (zero: back to back). Waits for the pong side first.
    pub fn raw_ping(
        &self,
        prefix: &str,
        payload_len: usize,
        count: usize,
        interval: Duration,
    ) -> Result<Vec<Duration>, TransportError> {
        let (tx, rx) = mpsc::channel();
        let _sub = self
            .session()
            .declare_subscriber(format!("{prefix}/pong"))
            .callback(move |_| {
                let _ = tx.send(Instant::now());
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
        let start = Instant::now();
        while !publisher.matching_status().wait().map_err(z)?.matching() {
            if start.elapsed() > Duration::from_secs(10) {
                return Err(TransportError::Zenoh(
                    "no pong subscriber within 10 s".into(),
                ));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let payload = vec![0xA5u8; payload_len];
        let mut rtts = Vec::with_capacity(count);
        let mut next = Instant::now();
        for i in 0..count + count / 10 {
            if !interval.is_zero() {
                next += interval;
                if let Some(wait) = next.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            let sent = Instant::now();
            publisher.put(payload.clone()).wait().map_err(z)?;
            let back = rx
                .recv_timeout(Duration::from_secs(5))
                .map_err(|_| TransportError::Zenoh("pong lost".into()))?;
            // The first tenth warms up.
            if i >= count / 10 {
                rtts.push(back - sent);
            }
        }
        Ok(rtts)
    }
}
