//! The only module that calls the codec: a versioned bincode envelope.
//!
//! ```text
//! envelope = "SK" (2 bytes) ‖ WIRE_VERSION (u8) ‖ KIND (u8) ‖ bincode(payload)
//! ```
//!
//! bincode 1.3 with fixed-width integers, little-endian, trailing bytes
//! rejected. [`decode`] rejects a wrong magic, an unknown version, a kind that
//! is not the expected message's, and trailing bytes, each with a typed
//! [`WireError`]. Status replies are JSON ([`to_json`]) so that any zenoh
//! client in any language can read them.

use bincode::Options;
use serde::de::DeserializeOwned;
use serde::Serialize;
use thiserror::Error;

use crate::dmp::Theta;
use crate::model::ElmModel;
use crate::msg::{ExecRequest, LoopTiming, PredictRequest, RolloutCommand, RolloutReport};

/// Version of the envelope and of every payload layout (2: rollout stats
/// carry homing and the plant's delay; 3: rollout records carry chamber
/// pressures; 4: models carry their learner and its session; 5: task axes
/// carry their scale, linear or log; 6: or log-reciprocal, two inputs; 7:
/// models carry the memory's lead; 8: a report may say the plant faulted;
/// 9: an axis may be a factor, and a model's β then has (1 + F)·H rows).
pub const WIRE_VERSION: u8 = 9;
const MAGIC: [u8; 2] = *b"SK";
const HEADER: usize = 4;

/// A message type with its kind byte.
pub trait Message: Serialize + DeserializeOwned {
    /// Kind byte in the envelope.
    const KIND: u8;
}

impl Message for RolloutCommand {
    const KIND: u8 = 1;
}
impl Message for RolloutReport {
    const KIND: u8 = 2;
}
impl Message for ElmModel {
    const KIND: u8 = 3;
}
impl Message for ExecRequest {
    const KIND: u8 = 4;
}
impl Message for PredictRequest {
    const KIND: u8 = 5;
}
impl Message for Theta {
    const KIND: u8 = 6;
}
impl Message for LoopTiming {
    const KIND: u8 = 7;
}
impl Message for () {
    const KIND: u8 = 8;
}

/// Why bytes could not be decoded.
#[derive(Debug, Error)]
pub enum WireError {
    /// Shorter than the header, or not starting with the magic.
    #[error("not a skillmem message ({len} bytes)")]
    NotAMessage {
        /// Bytes received.
        len: usize,
    },
    /// A version this build does not speak.
    #[error("wire version {got}, this build speaks {WIRE_VERSION}")]
    Version {
        /// Version received.
        got: u8,
    },
    /// Another message type than expected.
    #[error("message kind {got}, expected {want}")]
    Kind {
        /// Kind received.
        got: u8,
        /// Kind expected.
        want: u8,
    },
    /// The payload did not decode (or had trailing bytes).
    #[error("payload: {0}")]
    Payload(#[from] bincode::Error),
    /// JSON encoding failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// Largest payload encoded or decoded: a length prefix that claims more is
/// refused before anything is allocated for it (a Fig. 9 rollout record is
/// ~60 kB, a model ~60 kB).
pub const MAX_MESSAGE_BYTES: u64 = 16 << 20;

fn options() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .reject_trailing_bytes()
        .with_limit(MAX_MESSAGE_BYTES)
}

/// Encodes `message` in its envelope.
pub fn encode<M: Message>(message: &M) -> Result<Vec<u8>, WireError> {
    encode_as::<M, M>(message)
}

/// Encodes any serde `payload` in `M`'s envelope, unchecked: for forging
/// the messages a decoder must refuse (a θ whose length is not
/// DOF × (K + 2) in a command's layout; the tests and `bench rt --flood`).
pub fn encode_as<M: Message, P: Serialize>(payload: &P) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::with_capacity(HEADER + 64);
    out.extend_from_slice(&MAGIC);
    out.push(WIRE_VERSION);
    out.push(M::KIND);
    options().serialize_into(&mut out, payload)?;
    Ok(out)
}

/// Decodes a message of type `M` from its envelope.
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, WireError> {
    if bytes.len() < HEADER || bytes[..2] != MAGIC {
        return Err(WireError::NotAMessage { len: bytes.len() });
    }
    if bytes[2] != WIRE_VERSION {
        return Err(WireError::Version { got: bytes[2] });
    }
    if bytes[3] != M::KIND {
        return Err(WireError::Kind {
            got: bytes[3],
            want: M::KIND,
        });
    }
    Ok(options().deserialize(&bytes[HEADER..])?)
}

/// JSON for status replies.
pub fn to_json<T: Serialize>(value: &T) -> Result<Vec<u8>, WireError> {
    Ok(serde_json::to_vec(value)?)
}

/// Parses a JSON status reply.
pub fn from_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, WireError> {
    Ok(serde_json::from_slice(bytes)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{ExecRequest, RolloutId};
    use crate::task::Task;
    use proptest::prelude::*;

    #[test]
    fn golden_bytes_of_an_exec_request() {
        let bytes = encode(&ExecRequest {
            task: Task(vec![0.5, 1.0]),
        })
        .expect("encodes");
        let mut want = vec![b'S', b'K', WIRE_VERSION, 4];
        want.extend_from_slice(&2u64.to_le_bytes()); // Vec length
        want.extend_from_slice(&0.5f64.to_le_bytes());
        want.extend_from_slice(&1.0f64.to_le_bytes());
        assert_eq!(bytes, want);
    }

    #[test]
    fn rejects_version_kind_magic_and_trailing_bytes() {
        let good = encode(&ExecRequest {
            task: Task(vec![0.1]),
        })
        .expect("encodes");
        let mut v = good.clone();
        v[2] = WIRE_VERSION + 1;
        assert!(matches!(
            decode::<ExecRequest>(&v),
            Err(WireError::Version { got }) if got == WIRE_VERSION + 1
        ));
        assert!(matches!(
            decode::<PredictRequest>(&good),
            Err(WireError::Kind { got: 4, want: 5 })
        ));
        assert!(matches!(
            decode::<ExecRequest>(b"XK\x01\x04"),
            Err(WireError::NotAMessage { .. })
        ));
        let mut t = good.clone();
        t.push(0);
        assert!(matches!(
            decode::<ExecRequest>(&t),
            Err(WireError::Payload(_))
        ));
        assert!(decode::<ExecRequest>(&good[..good.len() - 1]).is_err());
    }

    proptest! {
        #[test]
        fn commands_round_trip(session in any::<u64>(), seq in any::<u64>(), task in proptest::collection::vec(-1e6f64..1e6, 0..4), theta in proptest::collection::vec(-1e3f64..1e3, 44)) {
            let msg = RolloutCommand {
                id: RolloutId { session, seq },
                task: Task(task),
                theta: Theta::from_values(2, 22, theta).expect("finite"),
                dmp: crate::dmp::DmpConfig::default(),
            };
            let back: RolloutCommand = decode(&encode(&msg).expect("encodes")).expect("decodes");
            prop_assert_eq!(back, msg);
        }

        /// Any bytes, as every message type: a value or a typed error, never
        /// a panic.
        #[test]
        fn any_bytes_decode_or_fail_cleanly(body in proptest::collection::vec(any::<u8>(), 0..512), kind in 0u8..12, envelope in any::<bool>()) {
            let mut bytes = Vec::new();
            if envelope {
                bytes.extend_from_slice(&[b'S', b'K', WIRE_VERSION, kind]);
            }
            bytes.extend_from_slice(&body);
            let _ = decode::<RolloutCommand>(&bytes);
            let _ = decode::<RolloutReport>(&bytes);
            let _ = decode::<ElmModel>(&bytes);
            let _ = decode::<ExecRequest>(&bytes);
            let _ = decode::<PredictRequest>(&bytes);
            let _ = decode::<LoopTiming>(&bytes);
            let _ = decode::<Theta>(&bytes);
        }

        /// A command cut anywhere, or with one byte changed, never panics.
        #[test]
        fn damaged_commands_fail_cleanly(cut in 0usize..600, flip in 0usize..600, bit in 0u8..8) {
            let msg = RolloutCommand {
                id: RolloutId { session: 1, seq: 2 },
                task: Task(vec![0.5, 1.0]),
                theta: Theta::zeros(2, 22),
                dmp: crate::dmp::DmpConfig::default(),
            };
            let good = encode(&msg).expect("encodes");
            let _ = decode::<RolloutCommand>(&good[..cut.min(good.len())]);
            let mut bad = good.clone();
            let i = flip % bad.len();
            bad[i] ^= 1 << bit;
            // What decodes is usable as the edge uses it: every DOF of θ.
            // (A flip of θ's `dof` decoded, and panicked here, before
            // `Theta` checked its length on decoding.)
            if let Ok(cmd) = decode::<RolloutCommand>(&bad) {
                for j in 0..cmd.theta.dof().min(64) {
                    prop_assert_eq!(cmd.theta.of_dof(j).len(), cmd.theta.per_dof());
                }
            }
        }
    }

    #[test]
    fn a_theta_of_the_wrong_length_does_not_decode() {
        #[derive(Serialize)]
        struct Loose {
            dof: usize,
            per_dof: usize,
            values: Vec<f64>,
        }
        let bytes = encode_as::<Theta, _>(&Loose {
            dof: 2,
            per_dof: 22,
            values: vec![0.0],
        })
        .expect("encodes");
        let err = decode::<Theta>(&bytes).expect_err("refused");
        assert!(err.to_string().contains("θ has 1 values"), "{err}");
    }

    #[test]
    fn a_length_prefix_beyond_the_limit_is_refused_before_allocating() {
        // An ExecRequest is a Task, a Vec<f64>: claim 2⁶⁰ values.
        let mut bytes = vec![b'S', b'K', WIRE_VERSION, <ExecRequest as Message>::KIND];
        bytes.extend_from_slice(&(1u64 << 60).to_le_bytes());
        assert!(matches!(
            decode::<ExecRequest>(&bytes),
            Err(WireError::Payload(_))
        ));
    }
}
