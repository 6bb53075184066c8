//! Every zenoh key of skillmem, and the one message type each carries.
//!
//! All keys live under `skillmem/<skill>/`. Names are [`NodeId`]s, validated
//! so that they cannot inject key syntax.
//!
//! | key | payload | producer | consumer | QoS |
//! |---|---|---|---|---|
//! | `skillmem/<skill>/edge/<edge>/cmd` | [`RolloutCommand`] | learner | that edge | reliable, block |
//! | `skillmem/<skill>/edge/<edge>/record` | [`RolloutReport`] | edge | learner | reliable, block |
//! | `skillmem/<skill>/edge/<edge>/exec` (queryable) | [`ExecRequest`] → [`RolloutReport`] | edge | any client | — |
//! | `skillmem/<skill>/edge/<edge>/telemetry` | [`LoopTiming`] | edge | monitors | best effort, drop |
//! | `skillmem/<skill>/model` | [`ElmModel`] | learner | all edges | reliable, block |
//! | `skillmem/<skill>/model/latest` (queryable) | () → [`ElmModel`] | learner | edges that join late | — |
//! | `skillmem/<skill>/predict` (queryable) | [`PredictRequest`] → [`Theta`] | learner | any client | — |
//! | `skillmem/<skill>/status/<node>` (queryable; replies carry the node's own key) | () → JSON [`EdgeStatus`] / [`LearnerStatus`] | edge, learner | any client, any language | — |
//! | `skillmem/<skill>/status/<edge>` (put on change) | JSON [`EdgeStatus`] | edge | monitors, tests | reliable, block |
//! | `skillmem/<skill>/learner/<learner>/progress` | JSON [`Progress`] | learner | live views, any client | reliable, block |
//! | `skillmem/<skill>/alive/edge/<edge>` (liveliness) | — | edge | learner | — |
//! | `skillmem/<skill>/alive/learner/<learner>` (liveliness) | — | learner | edges, tools | — |
//!
//! [`Topic`] pairs a key with its payload type so that nobody publishes the
//! wrong type on a key; [`Query`] pairs a queryable's key with its request
//! and reply types.
//!
//! [`EdgeStatus`]: crate::msg::EdgeStatus
//! [`Progress`]: crate::msg::Progress
//! [`LearnerStatus`]: crate::msg::LearnerStatus

use std::marker::PhantomData;

use crate::dmp::Theta;
use crate::model::ElmModel;
use crate::msg::{ExecRequest, LoopTiming, NodeId, PredictRequest, RolloutCommand, RolloutReport};

/// Root of every key.
pub const ROOT: &str = "skillmem";

/// A key (or key expression) that carries messages of type `M`.
#[derive(Debug)]
pub struct Topic<M> {
    key: String,
    _message: PhantomData<fn() -> M>,
}

impl<M> Clone for Topic<M> {
    fn clone(&self) -> Self {
        Self {
            key: self.key.clone(),
            _message: PhantomData,
        }
    }
}

impl<M> Topic<M> {
    fn new(key: String) -> Self {
        Self {
            key,
            _message: PhantomData,
        }
    }

    /// The key expression.
    #[must_use]
    pub fn key(&self) -> &str {
        &self.key
    }
}

/// A queryable's key with its request and reply types.
#[derive(Debug)]
pub struct Query<Req, Rep> {
    key: String,
    _types: PhantomData<fn(Req) -> Rep>,
}

impl<Req, Rep> Clone for Query<Req, Rep> {
    fn clone(&self) -> Self {
        Self {
            key: self.key.clone(),
            _types: PhantomData,
        }
    }
}

impl<Req, Rep> Query<Req, Rep> {
    fn new(key: String) -> Self {
        Self {
            key,
            _types: PhantomData,
        }
    }

    /// The key expression.
    #[must_use]
    pub fn key(&self) -> &str {
        &self.key
    }
}

/// A liveliness key (no payload).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Liveliness(String);

impl Liveliness {
    /// The key expression.
    #[must_use]
    pub fn key(&self) -> &str {
        &self.0
    }
}

/// Empty request of a query.
pub type NoRequest = ();

/// Rollout commands to one edge.
#[must_use]
pub fn rollout_command(skill: &NodeId, edge: &NodeId) -> Topic<RolloutCommand> {
    Topic::new(format!("{ROOT}/{skill}/edge/{edge}/cmd"))
}

/// Rollout reports from one edge.
#[must_use]
pub fn rollout_report(skill: &NodeId, edge: &NodeId) -> Topic<RolloutReport> {
    Topic::new(format!("{ROOT}/{skill}/edge/{edge}/record"))
}

/// Rollout reports from every edge of a skill.
#[must_use]
pub fn all_rollout_reports(skill: &NodeId) -> Topic<RolloutReport> {
    Topic::new(format!("{ROOT}/{skill}/edge/*/record"))
}

/// Rollout commands to every edge of a skill (for monitors: which τ a
/// rollout id ran).
#[must_use]
pub fn all_rollout_commands(skill: &NodeId) -> Topic<RolloutCommand> {
    Topic::new(format!("{ROOT}/{skill}/edge/*/cmd"))
}

/// Execute τ from the edge's local model.
#[must_use]
pub fn exec(skill: &NodeId, edge: &NodeId) -> Query<ExecRequest, RolloutReport> {
    Query::new(format!("{ROOT}/{skill}/edge/{edge}/exec"))
}

/// Loop telemetry of one edge.
#[must_use]
pub fn telemetry(skill: &NodeId, edge: &NodeId) -> Topic<LoopTiming> {
    Topic::new(format!("{ROOT}/{skill}/edge/{edge}/telemetry"))
}

/// Loop telemetry of every edge of a skill.
#[must_use]
pub fn all_telemetry(skill: &NodeId) -> Topic<LoopTiming> {
    Topic::new(format!("{ROOT}/{skill}/edge/*/telemetry"))
}

/// Every node's status of a skill, JSON.
#[must_use]
pub fn all_status(skill: &NodeId) -> String {
    format!("{ROOT}/{skill}/status/*")
}

/// Model versions of a skill.
#[must_use]
pub fn model(skill: &NodeId) -> Topic<ElmModel> {
    Topic::new(format!("{ROOT}/{skill}/model"))
}

/// The latest model version, for late joiners.
#[must_use]
pub fn model_latest(skill: &NodeId) -> Query<NoRequest, ElmModel> {
    Query::new(format!("{ROOT}/{skill}/model/latest"))
}

/// θ = PS(τ) from the learner.
#[must_use]
pub fn predict(skill: &NodeId) -> Query<PredictRequest, Theta> {
    Query::new(format!("{ROOT}/{skill}/predict"))
}

/// Status of one node, JSON.
#[must_use]
pub fn status(skill: &NodeId, node: &NodeId) -> String {
    format!("{ROOT}/{skill}/status/{node}")
}

/// A learner's progress, JSON ([`crate::msg::Progress`]).
#[must_use]
pub fn progress(skill: &NodeId, learner: &NodeId) -> String {
    format!("{ROOT}/{skill}/learner/{learner}/progress")
}

/// Every learner's progress of a skill.
#[must_use]
pub fn all_progress(skill: &NodeId) -> String {
    format!("{ROOT}/{skill}/learner/*/progress")
}

/// Liveliness token of an edge.
#[must_use]
pub fn alive_edge(skill: &NodeId, edge: &NodeId) -> Liveliness {
    Liveliness(format!("{ROOT}/{skill}/alive/edge/{edge}"))
}

/// Every edge's liveliness token of a skill.
#[must_use]
pub fn alive_edges(skill: &NodeId) -> Liveliness {
    Liveliness(format!("{ROOT}/{skill}/alive/edge/*"))
}

/// Liveliness token of a learner.
#[must_use]
pub fn alive_learner(skill: &NodeId, learner: &NodeId) -> Liveliness {
    Liveliness(format!("{ROOT}/{skill}/alive/learner/{learner}"))
}

/// Every learner's liveliness token of a skill.
#[must_use]
pub fn alive_learners(skill: &NodeId) -> Liveliness {
    Liveliness(format!("{ROOT}/{skill}/alive/learner/*"))
}

/// The node name at the end of a liveliness key (`…/alive/edge/<edge>`).
#[must_use]
pub fn node_of_liveliness(key: &str) -> Option<NodeId> {
    key.rsplit('/').next().and_then(|n| NodeId::new(n).ok())
}

/// The edge of a key under `skillmem/<skill>/edge/<edge>/…`.
#[must_use]
pub fn edge_of_key(key: &str) -> Option<NodeId> {
    let mut parts = key.split('/');
    match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(ROOT), Some(_), Some("edge"), Some(edge)) => NodeId::new(edge).ok(),
        _ => None,
    }
}

/// The edge whose key a rollout report was put on
/// (`skillmem/<skill>/edge/<edge>/record`); `None` for any other key.
#[must_use]
pub fn edge_of_report(key: &str) -> Option<NodeId> {
    let rest = key.splitn(5, '/').nth(4)?;
    (rest == "record").then(|| edge_of_key(key)).flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_follow_the_table() {
        let (s, e) = (
            NodeId::new("arm2").expect("valid"),
            NodeId::new("edge-1").expect("valid"),
        );
        assert_eq!(
            rollout_command(&s, &e).key(),
            "skillmem/arm2/edge/edge-1/cmd"
        );
        assert_eq!(all_rollout_reports(&s).key(), "skillmem/arm2/edge/*/record");
        assert_eq!(model_latest(&s).key(), "skillmem/arm2/model/latest");
        assert_eq!(alive_edge(&s, &e).key(), "skillmem/arm2/alive/edge/edge-1");
        let l = NodeId::new("learner-1").expect("valid");
        assert_eq!(progress(&s, &l), "skillmem/arm2/learner/learner-1/progress");
        assert_eq!(all_progress(&s), "skillmem/arm2/learner/*/progress");
        assert_eq!(
            node_of_liveliness(alive_edge(&s, &e).key()),
            Some(e.clone())
        );
        assert_eq!(edge_of_report(rollout_report(&s, &e).key()), Some(e));
        for other in [
            "skillmem/arm2/edge/edge-1/cmd",
            "skillmem/arm2/edge/edge-1/record/x",
            "skillmem/arm2/model",
            "other/arm2/edge/edge-1/record",
        ] {
            assert_eq!(edge_of_report(other), None, "{other}");
        }
    }
}
