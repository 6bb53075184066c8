//! Which model versions an edge takes, once a model has passed its checks
//! ([`skillmem_shared::model_check`]).
//!
//! Every published model carries its learner's name and session (a random
//! number the learner draws at start). The edge follows one (learner,
//! session) at a time:
//!
//! * a model of the followed session is taken only if its version is higher
//!   than the one held (`stale` otherwise);
//! * a model from a learner whose liveliness token is not alive is refused
//!   (`learner_not_alive`);
//! * a model of another session is refused while the followed learner is
//!   still alive with the token it had when the edge began to follow it
//!   (`session`); once that token has gone (the learner died, or restarted
//!   and announced itself anew), the next valid model of a live learner
//!   begins a new session — whatever its version, so that a restarted
//!   learner is a new session, not a version jump.
//!
//! This stops a stale, replayed or cross-session model, and a peer that
//! invents a session. A peer that copies the live session's numbers into a
//! well-formed model with a higher version is stopped only by the router's
//! access control (`deploy/zenoh/router.json5`, tested in
//! `learner/tests/router_acl.rs`), which keeps non-learner identities from
//! publishing on the model key at all.

use std::collections::HashMap;

use skillmem_shared::model::ElmModel;

/// Why a checked model was not taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FollowRejection {
    /// Its learner has no live token.
    LearnerNotAlive,
    /// Another session than the followed one, whose learner is alive.
    OtherSession,
    /// Not newer than the version held.
    Stale,
}

impl FollowRejection {
    /// The key of its count in the edge's `rejected`.
    #[must_use]
    pub fn reason(self) -> &'static str {
        match self {
            Self::LearnerNotAlive => "learner_not_alive",
            Self::OtherSession => "session",
            Self::Stale => "stale",
        }
    }
}

#[derive(Clone, Debug)]
struct Followed {
    learner: String,
    session: u64,
    /// The learner's token epoch when following began.
    epoch: u64,
    version: u64,
}

/// The followed session and the learners' liveliness.
#[derive(Debug, Default)]
pub struct Follower {
    followed: Option<Followed>,
    /// Per learner name: alive now, and how many times its token went away.
    tokens: HashMap<String, (bool, u64)>,
}

impl Follower {
    /// A learner's token appeared (`alive`) or went away.
    pub fn learner_alive(&mut self, learner: &str, alive: bool) {
        let t = self.tokens.entry(learner.to_string()).or_insert((false, 0));
        if t.0 && !alive {
            t.1 += 1;
        }
        t.0 = alive;
    }

    /// Takes `model` (its version becomes the held one) or says why not.
    ///
    /// # Errors
    /// A [`FollowRejection`] (module doc).
    pub fn admit(&mut self, model: &ElmModel) -> Result<(), FollowRejection> {
        let Some(&(true, epoch)) = self.tokens.get(&model.learner) else {
            return Err(FollowRejection::LearnerNotAlive);
        };
        if let Some(f) = &mut self.followed {
            if f.learner == model.learner && f.session == model.session {
                if model.version <= f.version {
                    return Err(FollowRejection::Stale);
                }
                f.version = model.version;
                return Ok(());
            }
            if self.tokens.get(&f.learner) == Some(&(true, f.epoch)) {
                return Err(FollowRejection::OtherSession);
            }
        }
        self.followed = Some(Followed {
            learner: model.learner.clone(),
            session: model.session,
            epoch,
            version: model.version,
        });
        Ok(())
    }

    /// The followed learner and session, if any.
    #[must_use]
    pub fn followed(&self) -> Option<(&str, u64)> {
        self.followed
            .as_ref()
            .map(|f| (f.learner.as_str(), f.session))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::dmp::DmpConfig;
    use skillmem_shared::model::ElmInput;
    use skillmem_shared::task::{TaskAxis, TaskSpace};

    fn model(learner: &str, session: u64, version: u64) -> ElmModel {
        let space = TaskSpace::new(vec![TaskAxis {
            name: "s".into(),
            low: 0.0,
            high: 1.0,
            scale: skillmem_shared::task::AxisScale::Linear,
        }])
        .expect("valid");
        ElmModel {
            skill: "arm2".into(),
            version,
            samples: version,
            dof: 1,
            per_dof: 22,
            dmp: DmpConfig::default(),
            lead: None,
            input: ElmInput::new(space, 4, 1),
            beta: vec![0.0; 4 * 22],
            learner: learner.into(),
            session,
        }
    }

    #[test]
    fn versions_go_forward_within_the_followed_session() {
        let mut f = Follower::default();
        f.learner_alive("learner-1", true);
        assert_eq!(f.admit(&model("learner-1", 7, 3)), Ok(()));
        assert_eq!(
            f.admit(&model("learner-1", 7, 3)),
            Err(FollowRejection::Stale)
        );
        assert_eq!(
            f.admit(&model("learner-1", 7, 2)),
            Err(FollowRejection::Stale)
        );
        assert_eq!(f.admit(&model("learner-1", 7, 4)), Ok(()));
        // An invented session of the live learner, or a learner with no token.
        assert_eq!(
            f.admit(&model("learner-1", 8, 1 << 62)),
            Err(FollowRejection::OtherSession)
        );
        assert_eq!(
            f.admit(&model("intruder", 1, 1 << 62)),
            Err(FollowRejection::LearnerNotAlive)
        );
        assert_eq!(f.followed(), Some(("learner-1", 7)));
    }

    #[test]
    fn a_restarted_learner_is_a_new_session_even_with_a_lower_version() {
        let mut f = Follower::default();
        f.learner_alive("learner-1", true);
        assert_eq!(f.admit(&model("learner-1", 7, 12)), Ok(()));
        // It dies; a model of its old session is still its own (not newer: stale).
        f.learner_alive("learner-1", false);
        assert_eq!(
            f.admit(&model("learner-1", 7, 13)),
            Err(FollowRejection::LearnerNotAlive)
        );
        // It comes back with a new session and the version it recovered.
        f.learner_alive("learner-1", true);
        assert_eq!(f.admit(&model("learner-1", 9, 10)), Ok(()));
        assert_eq!(f.followed(), Some(("learner-1", 9)));
        assert_eq!(
            f.admit(&model("learner-1", 7, 14)),
            Err(FollowRejection::OtherSession)
        );
    }
}
