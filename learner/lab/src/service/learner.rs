//! One skill memory shared by every edge.
//!
//! Declares: liveliness `alive/learner/<id>`; publisher `model` (reliable);
//! queryables `model/latest` (the current [`ElmModel`], for edges that join
//! late), `predict` (θ = PS(τ)) and `status/<id>` (JSON [`LearnerStatus`]).
//! Every consolidation publishes the new version; an edge that joins gets the
//! current version published again ([`LearnerService::greet_new_edges`]),
//! besides querying `model/latest` itself at start.

use skillmem_shared::sync::lock;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use skillmem_shared::keys;
use skillmem_shared::model::ElmModel;
use skillmem_shared::msg::{LearnerStatus, NodeId, Progress};
use skillmem_shared::wire;
use skillmem_transport::{Handle, JsonPublisher, Node, Publisher, Qos};

use super::edges::EdgeLink;
use crate::skill::{Skill, SkillSpec};

/// The learner service of one skill.
pub struct LearnerService {
    id: NodeId,
    /// Drawn at start: stamped on every model version this process publishes.
    session: u64,
    link: Arc<EdgeLink>,
    skill: Arc<Mutex<Skill>>,
    latest: Arc<Mutex<ElmModel>>,
    models: Publisher<ElmModel>,
    /// How its sessions retry faulted rollouts.
    retry: super::retry::RetryPolicy,
    /// Its progress, JSON ([`Progress`]).
    progress: JsonPublisher,
    _handles: Vec<Handle>,
}

/// A session number no earlier process of this learner drew: the clock's
/// nanoseconds and the process id, mixed (SplitMix64).
fn new_session() -> u64 {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    crate::seeds::splitmix64(t ^ (u64::from(std::process::id()) << 32)).max(1)
}

impl LearnerService {
    /// Starts the service for `spec` on `node` with an untrained memory in
    /// RAM; rollouts time out after `timeout`.
    pub fn start(
        node: Arc<Node>,
        spec: SkillSpec,
        id: NodeId,
        timeout: Duration,
    ) -> anyhow::Result<Self> {
        Self::start_with(node, Skill::new(spec)?, id, timeout)
    }

    /// Starts the service for `skill` (e.g. recovered from its memory
    /// directory, [`Skill::open`]): its current version is the one served.
    pub fn start_with(
        node: Arc<Node>,
        skill: Skill,
        id: NodeId,
        timeout: Duration,
    ) -> anyhow::Result<Self> {
        let skill_name = NodeId::new(&skill.spec().name)?;
        let session = new_session();
        let mut first = skill.memory().snapshot();
        first.learner = id.to_string();
        first.session = session;
        let latest = Arc::new(Mutex::new(first));
        let skill = Arc::new(Mutex::new(skill));
        let link = EdgeLink::new(node.clone(), skill_name.clone(), timeout)?;
        let models = node.publisher(&keys::model(&skill_name), Qos::Reliable)?;
        let progress = node.json_publisher(&keys::progress(&skill_name, &id))?;
        let mut handles = Vec::new();
        {
            let latest = latest.clone();
            handles.push(node.serve(
                &keys::model_latest(&skill_name),
                move |_req, responder| {
                    let m = lock(&latest).clone();
                    let _ = responder.reply(&m);
                },
            )?);
        }
        {
            let skill = skill.clone();
            handles.push(
                node.serve(&keys::predict(&skill_name), move |req, responder| {
                    let answer = req.map_err(|e| e.to_string()).and_then(|r| {
                        lock(&skill)
                            .memory()
                            .predict(&r.task)
                            .map_err(|e| e.to_string())
                    });
                    let _ = match answer {
                        Ok(theta) => responder.reply(&theta),
                        Err(e) => responder.reply_err(&e),
                    };
                })?,
            );
        }
        {
            let (latest, link2, name, sid) = (
                latest.clone(),
                Arc::downgrade(&link),
                skill_name.to_string(),
                id.to_string(),
            );
            handles.push(node.serve_json(&keys::status(&skill_name, &id), move || {
                let m = lock(&latest);
                let status = LearnerStatus {
                    learner: sid.clone(),
                    skill: name.clone(),
                    model_version: m.version,
                    samples: m.samples,
                    session: m.session,
                    edges: link2
                        .upgrade()
                        .map(|l| l.live().iter().map(ToString::to_string).collect())
                        .unwrap_or_default(),
                    rejected: link2.upgrade().map(|l| l.rejected()).unwrap_or_default(),
                };
                wire::to_json(&status).unwrap_or_default()
            })?);
        }
        handles.push(node.token(&keys::alive_learner(&skill_name, &id))?);
        Ok(Self {
            id,
            session,
            link,
            skill,
            latest,
            models,
            retry: super::retry::RetryPolicy::default(),
            progress,
            _handles: handles,
        })
    }

    /// The link to the edges.
    #[must_use]
    pub fn link(&self) -> &Arc<EdgeLink> {
        &self.link
    }

    /// The skill (memory, settings, delays).
    #[must_use]
    pub fn skill(&self) -> &Arc<Mutex<Skill>> {
        &self.skill
    }

    /// The current model version.
    #[must_use]
    pub fn latest(&self) -> ElmModel {
        lock(&self.latest).clone()
    }

    /// This process's session (on every model it publishes).
    #[must_use]
    pub fn session(&self) -> u64 {
        self.session
    }

    /// Records and publishes a new model version, stamped with this
    /// learner and its session.
    pub fn publish(&self, mut model: ElmModel) {
        model.learner = self.id.to_string();
        model.session = self.session;
        {
            let mut latest = lock(&self.latest);
            if model.version < latest.version {
                return;
            }
            *latest = model.clone();
        }
        if let Err(e) = self.models.put(&model) {
            tracing::warn!("cannot publish model version {}: {e}", model.version);
        }
    }

    /// Waits, at most `within`, until every live edge's status shows this
    /// learner's latest version; the edges still behind then. A learner
    /// that is about to leave calls it: an edge weighs a model only while
    /// its learner's liveliness token is there, and a token's going can
    /// reach an edge before the last version put just before it (measured:
    /// `learner_restart`'s edge left at version 7 of 8, `learner_not_alive`
    /// counted once, about 1 run in 10 on a loaded machine).
    pub fn settle(&self, within: Duration) -> Vec<NodeId> {
        let version = self.latest().version;
        let deadline = std::time::Instant::now() + within;
        let mut behind = self.link.live();
        while !behind.is_empty() {
            behind.retain(|edge| {
                self.link
                    .edge_status(edge, Duration::from_millis(200))
                    .is_none_or(|s| s.model_version < version)
            });
            if behind.is_empty() || std::time::Instant::now() >= deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        behind
    }

    /// Publishes one progress message (a lost one is logged, never an error
    /// of the session's: the progress is for watching).
    pub fn publish_progress(&self, p: &Progress) {
        match wire::to_json(p) {
            Ok(json) => {
                if let Err(e) = self.progress.put(json) {
                    tracing::debug!("progress not published: {e}");
                }
            }
            Err(e) => tracing::warn!("progress not encoded: {e}"),
        }
    }

    /// Its name.
    #[must_use]
    pub fn id(&self) -> &NodeId {
        &self.id
    }

    /// How its sessions retry faulted rollouts ([`super::retry`]).
    #[must_use]
    pub fn retry(&self) -> super::retry::RetryPolicy {
        self.retry
    }

    /// Sets how its sessions retry faulted rollouts.
    pub fn set_retry(&mut self, policy: super::retry::RetryPolicy) {
        self.retry = policy;
    }

    /// Publishes the current version again if edges joined since the last
    /// call; if none has, waits up to `within` for one to join.
    pub fn greet_new_edges(&self, within: Duration) {
        let joined = self.link.take_joined(within);
        if !joined.is_empty() {
            // Give the new edges' model subscribers a moment to be known.
            let _ = self.models.wait_matching(Duration::from_secs(2));
            let m = self.latest();
            if let Err(e) = self.models.put(&m) {
                tracing::warn!("cannot publish model to new edges: {e}");
            }
        }
    }
}
