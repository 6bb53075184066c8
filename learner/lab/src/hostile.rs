//! A hostile peer on the mesh (issue 10), for the tests and `bench rt --flood`.
//!
//! [`HostilePeer::volley`] puts, once, what a peer without credentials can
//! put on every key of [`skillmem_shared::keys`]:
//!
//! | key | what |
//! |---|---|
//! | `model` | the review's forgery (version 2⁶², β NaN); an invented session; a model of a learner that is not alive, and of a learner whose liveliness token the peer declares itself; β of 2²⁰ values; another skill; β of 10¹²; a replay of the current version; 4 garbage or truncated envelopes |
//! | `edge/<edge>/cmd` | θ NaN, θ 10³⁰⁰, τ NaN, a DMP of 10⁶ bases, a θ whose length is not DOF × (K + 2); 4 garbage or truncated envelopes |
//! | `edge/<edge>/exec` | τ NaN; no payload |
//! | `edge/<edge>/record`, `edge/<ghost>/record` | a report of a rollout nobody sent; 4 garbage envelopes |
//! | `edge/<edge>/telemetry`, `model/latest`, `predict`, `status/<edge>` | 4 garbage envelopes (puts on queryables' keys and on keys only monitors read) |
//! | `predict` (query) | τ NaN; τ of the wrong dimension |
//! | `alive/learner/intruder` | a liveliness token |
//!
//! [`HostilePeer::announce_ghost_edge`] declares an edge that never listens.
//! [`HostilePeer::expected_edge_rejections`] is what one volley makes the
//! edge count, by reason. [`HostilePeer::mimic`] answers every command the
//! learner sends the edge with forged reports before the edge can: one
//! naming another edge, one on another edge's key, a record with a NaN, a
//! record of the wrong shape — each must be refused by the learner, which
//! then takes the edge's own report.
//!
//! Nothing here is needed to run skillmem; it is the attacker the
//! deployment is checked against.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use serde::Serialize;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{
    ExecRequest, LoopTiming, NodeId, PredictRequest, RolloutCommand, RolloutId, RolloutOutcome,
    RolloutReport,
};
use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;
use skillmem_shared::wire::{self, Message};
use skillmem_transport::{Handle, JsonPublisher, Node, Publisher, Qos};

/// Garbage, empty, a truncated `model`, and an envelope of `kind` (the
/// key's own message kind, so that the decoder gets as far as the length)
/// whose first length prefix claims 2⁶³ bytes.
fn garbage(truncate: &[u8], kind: u8) -> [Vec<u8>; 4] {
    let mut claims_huge = vec![b'S', b'K', wire::WIRE_VERSION, kind];
    claims_huge.extend_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x7F]);
    [
        b"garbage".to_vec(),
        Vec::new(),
        truncate[..truncate.len() / 2].to_vec(),
        claims_huge,
    ]
}

/// θ's wire layout with its length unchecked.
#[derive(Serialize)]
struct LooseTheta {
    dof: usize,
    per_dof: usize,
    values: Vec<f64>,
}

/// A [`RolloutCommand`]'s wire layout around a [`LooseTheta`].
#[derive(Serialize)]
struct LooseCommand {
    id: RolloutId,
    task: Task,
    theta: LooseTheta,
    dmp: DmpConfig,
}

/// A peer that attacks one edge and the learner of one skill.
pub struct HostilePeer {
    node: Node,
    skill: NodeId,
    edge: NodeId,
    real: ElmModel,
    dmp: DmpConfig,
    models: Publisher<ElmModel>,
    commands: Publisher<RolloutCommand>,
    /// Raw publishers on every key, with the kind of the key's messages.
    raw: Vec<(u8, JsonPublisher)>,
    records: Publisher<RolloutReport>,
    _intruder: Handle,
    seq: AtomicU64,
}

/// The peer's fake learner (its liveliness token is declared).
pub const INTRUDER: &str = "intruder";
/// The edge the peer pretends to be on the record keys.
pub const GHOST: &str = "ghost";

impl HostilePeer {
    /// Declares the peer's publishers on `node` (already connected to the
    /// edge and the learner), waits until the edge listens, and fetches
    /// the learner's current model (the forgeries start from it).
    pub fn connect(
        node: Node,
        skill: &NodeId,
        edge: &NodeId,
        dmp: DmpConfig,
    ) -> anyhow::Result<Self> {
        // The intruder's token first: the edge must know it is alive before
        // the first volley, or its model counts as `learner_not_alive`.
        let intruder = node.token(&keys::alive_learner(skill, &NodeId::new(INTRUDER)?))?;
        let models = node.publisher(&keys::model(skill), Qos::Reliable)?;
        let commands = node.publisher(&keys::rollout_command(skill, edge), Qos::Reliable)?;
        let records = node.publisher(&keys::rollout_report(skill, edge), Qos::Reliable)?;
        for ok in [
            models.wait_matching(Duration::from_secs(10))?,
            commands.wait_matching(Duration::from_secs(10))?,
        ] {
            anyhow::ensure!(ok, "the edge does not listen");
        }
        let real: ElmModel = node
            .query(&keys::model_latest(skill), &(), Duration::from_secs(2))?
            .into_iter()
            .flatten()
            .next()
            .context("no model from the learner")?;
        let ghost = NodeId::new(GHOST)?;
        let raw = [
            (keys::model(skill).key().to_string(), ElmModel::KIND),
            (
                keys::rollout_command(skill, edge).key().to_string(),
                RolloutCommand::KIND,
            ),
            (
                keys::rollout_report(skill, edge).key().to_string(),
                RolloutReport::KIND,
            ),
            (
                keys::rollout_report(skill, &ghost).key().to_string(),
                RolloutReport::KIND,
            ),
            (
                keys::telemetry(skill, edge).key().to_string(),
                LoopTiming::KIND,
            ),
            (keys::model_latest(skill).key().to_string(), ElmModel::KIND),
            (keys::predict(skill).key().to_string(), PredictRequest::KIND),
            // JSON: no kind; any byte.
            (keys::status(skill, edge), 0),
        ]
        .into_iter()
        .map(|(k, kind)| Ok((kind, node.json_publisher(&k)?)))
        .collect::<anyhow::Result<_>>()?;
        Ok(Self {
            node,
            skill: skill.clone(),
            edge: edge.clone(),
            real,
            dmp,
            models,
            commands,
            raw,
            records,
            _intruder: intruder,
            seq: AtomicU64::new(1),
        })
    }

    /// The learner's model the peer started from.
    #[must_use]
    pub fn real_model(&self) -> &ElmModel {
        &self.real
    }

    /// What one [`HostilePeer::volley`] makes the edge count, by reason.
    #[must_use]
    pub fn expected_edge_rejections() -> BTreeMap<&'static str, u64> {
        BTreeMap::from([
            // 4 garbage each on model and cmd, a θ of the wrong length, an
            // exec without payload.
            ("undecodable", 10),
            // β NaN; θ NaN; τ NaN.
            ("not_finite", 3),
            // An invented session; the intruder, whose token is alive (the
            // edge follows the real learner while that one lives).
            ("session", 2),
            // A learner without a token.
            ("learner_not_alive", 1),
            // β of 2²⁰; the DMP of 10⁶ bases.
            ("shape", 2),
            ("skill", 1),
            // β of 10¹²; θ of 10³⁰⁰.
            ("magnitude", 2),
            ("stale", 1),
        ])
    }

    /// Puts everything of the module's table once. The queries wait for
    /// their (error) replies, at most 2 s each.
    pub fn volley(&self) -> anyhow::Result<()> {
        let real = &self.real;
        let model = |f: &dyn Fn(&mut ElmModel)| {
            let mut m = real.clone();
            m.version = 1 << 62;
            f(&mut m);
            self.models.put(&m)
        };
        model(&|m| m.beta[0] = f64::NAN)?;
        model(&|m| m.session ^= 0xDEAD_BEEF)?;
        model(&|m| m.learner = "nobody".into())?;
        model(&|m| m.learner = INTRUDER.into())?;
        model(&|m| m.beta = vec![0.0; 1 << 20])?;
        model(&|m| m.skill = "affetto".into())?;
        model(&|m| {
            m.version = real.version + 1;
            m.beta.iter_mut().for_each(|b| *b = 1e12);
        })?;
        self.models.put(real)?;

        let dof = real.dof;
        let per_dof = self.dmp.params_per_dof();
        let task = Task(vec![0.5; real.input.space().dim()]);
        let id = || RolloutId {
            session: 0xBAD,
            seq: self.seq.fetch_add(1, Ordering::Relaxed),
        };
        let theta = |v: f64| {
            let mut t = Theta::zeros(dof, per_dof);
            t.of_dof_mut(0)[per_dof / 2] = v;
            t
        };
        let command = |task: Task, theta: Theta, dmp: DmpConfig| RolloutCommand {
            id: id(),
            task,
            theta,
            dmp,
        };
        self.commands
            .put(&command(task.clone(), theta(f64::NAN), self.dmp.clone()))?;
        self.commands
            .put(&command(task.clone(), theta(1e300), self.dmp.clone()))?;
        let mut nan_task = task.clone();
        nan_task.0[0] = f64::NAN;
        self.commands
            .put(&command(nan_task.clone(), theta(0.0), self.dmp.clone()))?;
        let huge = DmpConfig {
            basis: 1_000_000,
            ..self.dmp.clone()
        };
        self.commands
            .put(&command(task.clone(), Theta::zeros(dof, 22), huge))?;
        let short = LooseCommand {
            id: id(),
            task: task.clone(),
            theta: LooseTheta {
                dof,
                per_dof,
                values: vec![0.0; 1],
            },
            dmp: self.dmp.clone(),
        };
        self.raw[1]
            .1
            .put(wire::encode_as::<RolloutCommand, _>(&short)?)?;

        let good = wire::encode(real)?;
        for (kind, p) in &self.raw {
            for bytes in garbage(&good, *kind) {
                p.put(bytes)?;
            }
        }
        self.records
            .put(&self.report(id(), Self::record(dof, 10, 0.0)))?;

        let wait = Duration::from_secs(2);
        let exec = keys::exec(&self.skill, &self.edge);
        let _ = self.node.query(
            &exec,
            &ExecRequest {
                task: nan_task.clone(),
            },
            wait,
        )?;
        let _ = self.node.query_raw(exec.key(), wait)?;
        let predict = keys::predict(&self.skill);
        let _ = self
            .node
            .query(&predict, &PredictRequest { task: nan_task }, wait)?;
        let wrong = PredictRequest {
            task: Task(vec![0.5; task.0.len() + 3]),
        };
        let _ = self.node.query(&predict, &wrong, wait)?;
        Ok(())
    }

    /// A record of `dof` joints and `n` samples, every value `value`.
    fn record(dof: usize, n: usize, value: f64) -> RolloutRecord {
        let mut s = Signal::zeros(dof, n, 0.02);
        s.as_mut_slice().iter_mut().for_each(|x| *x = value);
        RolloutRecord {
            q_ref: s.clone(),
            q: s.clone(),
            u_ffwd: s.clone(),
            u_fb: s,
            pressure: None,
            stats: RolloutStats::default(),
        }
    }

    fn report(&self, id: RolloutId, record: RolloutRecord) -> RolloutReport {
        RolloutReport {
            id,
            edge: self.edge.clone(),
            model_version: 0,
            outcome: RolloutOutcome::Done(record),
            timing: LoopTiming::default(),
        }
    }

    /// Declares a liveliness token for an edge that does not exist
    /// ([`GHOST`]): to the learner it is an edge, which never listens.
    pub fn announce_ghost_edge(&self) -> anyhow::Result<Handle> {
        Ok(self
            .node
            .token(&keys::alive_edge(&self.skill, &NodeId::new(GHOST)?))?)
    }

    /// Answers every command on the edge's key with four forged reports
    /// (see the module doc) until the handle drops.
    pub fn mimic(&self) -> anyhow::Result<Mimic> {
        let ghost = NodeId::new(GHOST)?;
        let own = self.node.publisher(
            &keys::rollout_report(&self.skill, &self.edge),
            Qos::Reliable,
        )?;
        let other = self
            .node
            .publisher(&keys::rollout_report(&self.skill, &ghost), Qos::Reliable)?;
        let (edge, dof) = (self.edge.clone(), self.real.dof);
        let answered = Arc::new(AtomicU64::new(0));
        let counter = answered.clone();
        let handle = self.node.subscribe(
            &keys::rollout_command(&self.skill, &self.edge),
            move |cmd: Result<RolloutCommand, _>| {
                let Ok(cmd) = cmd else { return };
                let report = |edge: &NodeId, record| RolloutReport {
                    id: cmd.id,
                    edge: edge.clone(),
                    model_version: 0,
                    outcome: RolloutOutcome::Done(record),
                    timing: LoopTiming::default(),
                };
                let n = 50;
                let _ = own.put(&report(&ghost, Self::record(dof, n, 0.0)));
                let _ = other.put(&report(&edge, Self::record(dof, n, 0.0)));
                let _ = own.put(&report(&edge, Self::record(dof, n, f64::NAN)));
                let _ = own.put(&report(&edge, Self::record(dof + 1, n, 0.0)));
                counter.fetch_add(1, Ordering::Relaxed);
            },
        )?;
        Ok(Mimic {
            _handle: handle,
            answered,
        })
    }
}

/// A running [`HostilePeer::mimic`]: stops when dropped.
pub struct Mimic {
    _handle: Handle,
    answered: Arc<AtomicU64>,
}

impl Mimic {
    /// Commands answered so far (with four forged reports each).
    #[must_use]
    pub fn answered(&self) -> u64 {
        self.answered.load(Ordering::Relaxed)
    }
}
