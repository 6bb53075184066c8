//! Messages between learner and edges, one file per direction.
//!
//! Every message type has a kind byte ([`crate::wire::Message::KIND`]) and is
//! sent only on the key [`crate::keys`] pairs it with. Status replies are
//! JSON ([`status`]) so that any zenoh client can read them, as is a
//! learner's progress ([`progress`]).

pub mod edge_to_learner;
pub mod id;
pub mod learner_to_edge;
pub mod progress;
pub mod status;

pub use edge_to_learner::{LoopTiming, RolloutOutcome, RolloutReport};
pub use id::{IdError, NodeId};
pub use learner_to_edge::{ExecRequest, PredictRequest, RolloutCommand, RolloutId};
pub use progress::Progress;
pub use status::{EdgeState, EdgeStatus, LearnerStatus};
