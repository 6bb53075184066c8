//! JSON status: readable by any zenoh client, in any language.
//!
//! A node answers queries on its `status/<node>` key with its status as JSON
//! ([`Node::serve_json`]); a node that pushes changes also publishes the same
//! JSON on the same key ([`Node::json_publisher`]). A monitor subscribes
//! ([`Node::subscribe_raw`]) and then queries once ([`Node::query_raw`]) for
//! the state before its subscription: from then on it sees every change, and
//! never needs to poll. The JSON is written and parsed by
//! `skillmem_shared::wire` on either side; this module only moves bytes.

use std::time::Duration;

use zenoh::qos::CongestionControl;
use zenoh::Wait;

use crate::node::{z, Handle, Node, TransportError};

/// Publishes JSON documents on one key (reliable: status changes are rare
/// and a monitor must not miss the last one).
pub struct JsonPublisher {
    inner: zenoh::pubsub::Publisher<'static>,
}

impl JsonPublisher {
    /// Publishes one JSON document.
    pub fn put(&self, json: Vec<u8>) -> Result<(), TransportError> {
        self.inner.put(json).wait().map_err(z)
    }
}

impl Node {
    /// Answers queries on `key` with the JSON `f` returns (any payload of the
    /// query is ignored).
    pub fn serve_json<F>(&self, key: &str, f: F) -> Result<Handle, TransportError>
    where
        F: Fn() -> Vec<u8> + Send + Sync + 'static,
    {
        // Replies carry this node's own key, not the query's expression: a
        // client asking `status/*` gets one reply per node, told apart.
        let own = zenoh::key_expr::KeyExpr::try_from(key.to_string()).map_err(z)?;
        let queryable = self
            .session()
            .declare_queryable(key.to_string())
            .callback(move |q| {
                let _ = q.reply(own.clone(), f()).wait();
            })
            .wait()
            .map_err(z)?;
        Ok(Handle::new(queryable))
    }

    /// Declares a publisher of JSON documents on `key`.
    pub fn json_publisher(&self, key: &str) -> Result<JsonPublisher, TransportError> {
        let inner = self
            .session()
            .declare_publisher(key.to_string())
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(z)?;
        Ok(JsonPublisher { inner })
    }

    /// Calls `f` with the bytes of every sample on `key` (on zenoh's thread:
    /// keep it short).
    pub fn subscribe_raw<F>(&self, key: &str, f: F) -> Result<Handle, TransportError>
    where
        F: Fn(Vec<u8>) + Send + Sync + 'static,
    {
        let sub = self
            .session()
            .declare_subscriber(key.to_string())
            .callback(move |sample| f(sample.payload().to_bytes().into_owned()))
            .wait()
            .map_err(z)?;
        Ok(Handle::new(sub))
    }

    /// Sends a query without payload and returns the raw replies.
    pub fn query_raw(&self, key: &str, timeout: Duration) -> Result<Vec<Vec<u8>>, TransportError> {
        let replies = self
            .session()
            .get(key.to_string())
            .timeout(timeout)
            .wait()
            .map_err(z)?;
        let mut out = Vec::new();
        while let Ok(reply) = replies.recv() {
            if let Ok(sample) = reply.result() {
                out.push(sample.payload().to_bytes().into_owned());
            }
        }
        Ok(out)
    }
}
