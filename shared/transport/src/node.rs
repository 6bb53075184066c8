//! A zenoh session with skillmem's typed operations.

use std::marker::PhantomData;
use std::time::Duration;

use skillmem_shared::keys::{self, Liveliness, Query, Topic};
use skillmem_shared::msg::NodeId;
use skillmem_shared::wire::{self, Message, WireError};
use thiserror::Error;
use zenoh::qos::CongestionControl;
use zenoh::sample::SampleKind;
use zenoh::{Config, Session, Wait};

use crate::config::{ZenohConfig, ZenohMode};

/// What went wrong in the transport.
#[derive(Debug, Error)]
pub enum TransportError {
    /// zenoh refused (session, declaration, put, get).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The zenoh configuration was rejected.
    #[error("zenoh configuration {what}: {message}")]
    Config {
        /// File or field.
        what: String,
        /// zenoh's reason.
        message: String,
    },
    /// A payload did not encode or decode.
    #[error(transparent)]
    Wire(#[from] WireError),
}

pub(crate) fn z(e: zenoh::Error) -> TransportError {
    TransportError::Zenoh(e.to_string())
}

/// Keeps a declaration (subscriber, queryable, token) alive; dropping it undeclares.
pub struct Handle(#[allow(dead_code)] Box<dyn Send + Sync>);

impl Handle {
    pub(crate) fn new<T: Send + Sync + 'static>(declaration: T) -> Self {
        Self(Box::new(declaration))
    }
}

/// Delivery of a publisher.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Qos {
    /// Commands, records, models: block rather than drop, and sent at once
    /// (zenoh's `express`: not held back to be batched with later
    /// messages; each of these is a round trip somebody waits on).
    Reliable,
    /// Telemetry: drop under congestion.
    Telemetry,
}

/// An open zenoh session.
pub struct Node {
    session: Session,
}

/// A publisher of messages of type `M`.
pub struct Publisher<M> {
    pub(crate) inner: zenoh::pubsub::Publisher<'static>,
    _message: PhantomData<fn(M)>,
}

/// Replies to one query with `Rep`; dropping it ends the reply stream.
pub struct Responder<Rep> {
    query: zenoh::query::Query,
    /// The queryable's own key: replies carry it, not the query's (possibly
    /// wildcard) expression, so that each replying node is told apart.
    key: zenoh::key_expr::KeyExpr<'static>,
    _reply: PhantomData<fn(Rep)>,
}

fn json_list(items: &[String]) -> String {
    let quoted: Vec<String> = items.iter().map(|s| format!("{s:?}")).collect();
    format!("[{}]", quoted.join(","))
}

/// Parses a zenoh JSON5 configuration file as zenoh would (syntax and schema).
pub fn validate_config_file(path: &std::path::Path) -> Result<(), TransportError> {
    Config::from_file(path)
        .map(|_| ())
        .map_err(|e| TransportError::Config {
            what: path.display().to_string(),
            message: e.to_string(),
        })
}

/// A `tls/` endpoint in a build without the `tls` feature is refused here,
/// with the fix, rather than by zenoh's "unsupported protocol" later.
fn require_tls_support(config: &Config) -> Result<(), TransportError> {
    if cfg!(feature = "tls") {
        return Ok(());
    }
    for key in ["listen/endpoints", "connect/endpoints"] {
        if config.get_json(key).is_ok_and(|j| j.contains("\"tls/")) {
            return Err(TransportError::Config {
                what: key.to_string(),
                message: "has a tls/ endpoint, but this build has no TLS: \
                          build with `--features tls` (deploy/README.md)"
                    .to_string(),
            });
        }
    }
    Ok(())
}

impl Node {
    pub(crate) fn session(&self) -> &Session {
        &self.session
    }

    /// Opens a session as `config` says.
    pub fn open(config: &ZenohConfig) -> Result<Self, TransportError> {
        let cfg_err = |what: &str, e: zenoh::Error| TransportError::Config {
            what: what.to_string(),
            message: e.to_string(),
        };
        let mut c = match &config.config_file {
            Some(path) => {
                Config::from_file(path).map_err(|e| cfg_err(&path.display().to_string(), e))?
            }
            None => Config::default(),
        };
        let mode = match config.mode {
            ZenohMode::Peer => "\"peer\"",
            ZenohMode::Client => "\"client\"",
            ZenohMode::Router => "\"router\"",
        };
        if config.config_file.is_none() || config.mode != ZenohMode::Peer {
            c.insert_json5("mode", mode)
                .map_err(|e| cfg_err("mode", e))?;
        }
        if !config.listen.is_empty() {
            c.insert_json5("listen/endpoints", &json_list(&config.listen))
                .map_err(|e| cfg_err("listen", e))?;
        }
        if !config.connect.is_empty() {
            c.insert_json5("connect/endpoints", &json_list(&config.connect))
                .map_err(|e| cfg_err("connect", e))?;
        }
        if config.config_file.is_none() {
            let on = if config.multicast_scouting {
                "true"
            } else {
                "false"
            };
            c.insert_json5("scouting/multicast/enabled", on)
                .map_err(|e| cfg_err("multicast_scouting", e))?;
        }
        require_tls_support(&c)?;
        let session = zenoh::open(c).wait().map_err(z)?;
        Ok(Self { session })
    }

    /// Declares a publisher on `topic`.
    pub fn publisher<M: Message>(
        &self,
        topic: &Topic<M>,
        qos: Qos,
    ) -> Result<Publisher<M>, TransportError> {
        let (cc, express) = match qos {
            Qos::Reliable => (CongestionControl::Block, true),
            Qos::Telemetry => (CongestionControl::Drop, false),
        };
        let inner = self
            .session
            .declare_publisher(topic.key().to_string())
            .congestion_control(cc)
            .express(express)
            .wait()
            .map_err(z)?;
        Ok(Publisher {
            inner,
            _message: PhantomData,
        })
    }

    /// Calls `f` with every message on `topic` (on zenoh's thread: keep it short).
    pub fn subscribe<M, F>(&self, topic: &Topic<M>, f: F) -> Result<Handle, TransportError>
    where
        M: Message + 'static,
        F: Fn(Result<M, WireError>) + Send + Sync + 'static,
    {
        self.subscribe_keyed(topic, move |_, m| f(m))
    }

    /// As [`Node::subscribe`], with the key each message was put on (for a
    /// wildcard topic: whose message it claims to be).
    pub fn subscribe_keyed<M, F>(&self, topic: &Topic<M>, f: F) -> Result<Handle, TransportError>
    where
        M: Message + 'static,
        F: Fn(&str, Result<M, WireError>) + Send + Sync + 'static,
    {
        let sub = self
            .session
            .declare_subscriber(topic.key().to_string())
            .callback(move |sample| {
                f(
                    sample.key_expr().as_str(),
                    wire::decode::<M>(&sample.payload().to_bytes()),
                );
            })
            .wait()
            .map_err(z)?;
        Ok(Handle::new(sub))
    }

    /// Answers queries on `query` with `f` (on zenoh's thread; `f` may keep
    /// the responder and reply later from another thread).
    pub fn serve<Req, Rep, F>(
        &self,
        query: &Query<Req, Rep>,
        f: F,
    ) -> Result<Handle, TransportError>
    where
        Req: Message + 'static,
        Rep: Message + 'static,
        F: Fn(Result<Req, WireError>, Responder<Rep>) + Send + Sync + 'static,
    {
        let own = zenoh::key_expr::KeyExpr::try_from(query.key().to_string()).map_err(z)?;
        let queryable = self
            .session
            .declare_queryable(query.key().to_string())
            .callback(move |q| {
                let bytes = q
                    .payload()
                    .map(|p| p.to_bytes().into_owned())
                    .unwrap_or_default();
                f(
                    wire::decode::<Req>(&bytes),
                    Responder {
                        query: q,
                        key: own.clone(),
                        _reply: PhantomData,
                    },
                )
            })
            .wait()
            .map_err(z)?;
        Ok(Handle::new(queryable))
    }

    /// Sends a query and collects every reply until `timeout`.
    pub fn query<Req: Message, Rep: Message>(
        &self,
        query: &Query<Req, Rep>,
        request: &Req,
        timeout: Duration,
    ) -> Result<Vec<Result<Rep, String>>, TransportError> {
        let replies = self
            .session
            .get(query.key().to_string())
            .payload(wire::encode(request)?)
            .timeout(timeout)
            .wait()
            .map_err(z)?;
        let mut out = Vec::new();
        while let Ok(reply) = replies.recv() {
            out.push(match reply.result() {
                Ok(sample) => {
                    wire::decode::<Rep>(&sample.payload().to_bytes()).map_err(|e| e.to_string())
                }
                Err(err) => Err(err
                    .payload()
                    .try_to_string()
                    .map(|s| s.into_owned())
                    .unwrap_or_else(|_| "error reply".into())),
            });
        }
        Ok(out)
    }

    /// Declares a liveliness token (withdrawn when the handle drops or the process dies).
    pub fn token(&self, key: &Liveliness) -> Result<Handle, TransportError> {
        let token = self
            .session
            .liveliness()
            .declare_token(key.key().to_string())
            .wait()
            .map_err(z)?;
        Ok(Handle::new(token))
    }

    /// Calls `f(node, alive)` for every token matching `key`, those alive now included.
    pub fn watch_liveliness<F>(&self, key: &Liveliness, f: F) -> Result<Handle, TransportError>
    where
        F: Fn(NodeId, bool) + Send + Sync + 'static,
    {
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(key.key().to_string())
            .history(true)
            .callback(move |sample| {
                if let Some(id) = keys::node_of_liveliness(sample.key_expr().as_str()) {
                    f(id, sample.kind() == SampleKind::Put);
                }
            })
            .wait()
            .map_err(z)?;
        Ok(Handle::new(sub))
    }

    /// Closes the session.
    pub fn close(self) -> Result<(), TransportError> {
        self.session.close().wait().map_err(z)
    }
}

impl<M: Message> Publisher<M> {
    /// Publishes `message`.
    pub fn put(&self, message: &M) -> Result<(), TransportError> {
        self.inner.put(wire::encode(message)?).wait().map_err(z)
    }
}

impl<Rep: Message> Responder<Rep> {
    /// Sends the reply.
    pub fn reply(&self, reply: &Rep) -> Result<(), TransportError> {
        self.query
            .reply(self.key.clone(), wire::encode(reply)?)
            .wait()
            .map_err(z)
    }

    /// Sends an error reply.
    pub fn reply_err(&self, message: &str) -> Result<(), TransportError> {
        self.query.reply_err(message.to_string()).wait().map_err(z)
    }
}
