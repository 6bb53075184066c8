//! Rollouts that fail on a plant fault are tried again: a robot link that
//! survives a real network.
//!
//! ```text
//! rollout → Faulted (the plant went safe mid-rollout: a sensor time-out, …)
//!   → wait until the edge's status says plant_ready (polled every 100 ms,
//!     at most ready_wait), then run the same τ, θ again
//!   → after `tries` faulted attempts in a row: the error goes up, and the
//!     session gives the task back to its queue (at most `requeues` times,
//!     then it sets the task aside and goes on)
//! ```
//!
//! The retry sits below the ILC ([`crate::optimize::optimize`] sees one
//! rollout that took longer), so the task's ILC state — its rollouts so
//! far, the delay, the best θ — is kept. Only [`RemoteError::Faulted`] is
//! retried: a refusal (bad τ or θ) would fail again, and a lost or silent
//! edge's task belongs on another edge ([`RemoteError::is_edge_unavailable`]).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use skillmem_shared::dmp::Theta;
use skillmem_shared::msg::NodeId;
use skillmem_shared::rollout::RolloutRecord;
use skillmem_shared::task::Task;

use super::edges::{EdgeLink, RemoteError};
use crate::runner::{RolloutRunner, RunnerError};

/// How faulted rollouts and their tasks are tried again.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RetryPolicy {
    /// Attempts of one rollout, the first included, before its task is
    /// given back (3).
    pub tries: u32,
    /// Longest wait for the edge's plant to be ready before a retry, s (30):
    /// a retry after it goes ahead anyway (and faults again at once if the
    /// robot is still silent).
    pub ready_wait_s: f64,
    /// Times a task is given back to the session's queue after its
    /// rollouts kept faulting, before it is set aside (2); also the times a
    /// session that lost every edge waits for edges to come back.
    pub requeues: u32,
}

impl Default for RetryPolicy {
    fn default() -> Self {
        Self {
            tries: 3,
            ready_wait_s: 30.0,
            requeues: 2,
        }
    }
}

/// What the retries of a session came to.
#[derive(Debug, Default)]
pub struct RetryCounts {
    /// Rollouts run again after a fault.
    pub retries: AtomicU64,
    /// Tasks given back to the queue after `tries` faults in a row.
    pub requeues: AtomicU64,
}

impl RetryCounts {
    /// (retries, requeues) so far.
    #[must_use]
    pub fn get(&self) -> (u64, u64) {
        (
            self.retries.load(Ordering::Relaxed),
            self.requeues.load(Ordering::Relaxed),
        )
    }
}

/// How a retrying runner learns that its edge's plant is back.
pub trait PlantReady: Send + Sync {
    /// Waits until the plant is ready or `within` passed; true if ready.
    fn wait_ready(&self, within: Duration) -> bool;
}

/// An edge's readiness, read from its status queryable.
pub struct EdgeReady {
    /// The link.
    pub link: Arc<EdgeLink>,
    /// The edge.
    pub edge: NodeId,
}

impl PlantReady for EdgeReady {
    fn wait_ready(&self, within: Duration) -> bool {
        let deadline = Instant::now() + within;
        loop {
            let status = self
                .link
                .edge_status(&self.edge, Duration::from_millis(500));
            if status.is_some_and(|s| s.plant_ready) {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

/// A runner that runs a faulted rollout again ([module doc](self)).
pub struct RetryingRunner<'a> {
    inner: Box<dyn RolloutRunner + Send + 'a>,
    ready: Box<dyn PlantReady + 'a>,
    policy: RetryPolicy,
    counts: &'a RetryCounts,
}

impl<'a> RetryingRunner<'a> {
    /// `inner` with retries after `policy`, readiness from `ready`,
    /// counted in `counts`.
    pub fn new(
        inner: Box<dyn RolloutRunner + Send + 'a>,
        ready: Box<dyn PlantReady + 'a>,
        policy: RetryPolicy,
        counts: &'a RetryCounts,
    ) -> Self {
        Self {
            inner,
            ready,
            policy,
            counts,
        }
    }
}

impl RolloutRunner for RetryingRunner<'_> {
    fn rollout(&mut self, task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let mut attempt = 1;
        loop {
            match self.inner.rollout(task, theta) {
                Err(e) if RemoteError::is_plant_fault(&e) && attempt < self.policy.tries => {
                    let within = Duration::from_secs_f64(self.policy.ready_wait_s.max(0.0));
                    let ready = self.ready.wait_ready(within);
                    tracing::warn!(
                        "rollout of task {:?} faulted ({}), attempt {attempt} of {}; {}",
                        task.0,
                        chain(&e),
                        self.policy.tries,
                        if ready {
                            "the plant is ready again: retrying"
                        } else {
                            "the plant is not ready after the wait: retrying anyway"
                        }
                    );
                    self.counts.retries.fetch_add(1, Ordering::Relaxed);
                    attempt += 1;
                }
                other => return other,
            }
        }
    }
}

/// An error with its causes, `outer: inner: …`.
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        out.push_str(": ");
        out.push_str(&c.to_string());
        cause = c.source();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillmem_shared::signal::Signal;
    use std::sync::atomic::AtomicBool;

    /// Faults the first `faults` rollouts, then runs; counts its calls.
    struct Flaky<'c> {
        faults: usize,
        calls: &'c AtomicU64,
    }

    impl RolloutRunner for Flaky<'_> {
        fn rollout(&mut self, _: &Task, _: &Theta) -> Result<RolloutRecord, RunnerError> {
            let calls = self.calls.fetch_add(1, Ordering::Relaxed) as usize + 1;
            if calls <= self.faults {
                return Err(RunnerError(Box::new(RemoteError::Faulted {
                    edge: NodeId::new("e").expect("id"),
                    reason: "plant fault: no sensor data for 199 ms".into(),
                })));
            }
            let s = Signal::zeros(1, 4, 0.01);
            Ok(RolloutRecord {
                q_ref: s.clone(),
                q: s.clone(),
                u_ffwd: s.clone(),
                u_fb: s,
                pressure: None,
                stats: Default::default(),
            })
        }
    }

    struct Ready(AtomicBool);

    impl PlantReady for Ready {
        fn wait_ready(&self, _: Duration) -> bool {
            self.0.store(true, Ordering::Relaxed);
            true
        }
    }

    fn run(faults: usize, tries: u32) -> (Result<RolloutRecord, RunnerError>, u64, u64) {
        let (counts, calls) = (RetryCounts::default(), AtomicU64::new(0));
        let flaky = Flaky {
            faults,
            calls: &calls,
        };
        let result = {
            let mut r = RetryingRunner::new(
                Box::new(flaky),
                Box::new(Ready(AtomicBool::new(false))),
                RetryPolicy {
                    tries,
                    ..RetryPolicy::default()
                },
                &counts,
            );
            r.rollout(&Task(vec![0.0]), &Theta::zeros(1, 3))
        };
        (result, calls.load(Ordering::Relaxed), counts.get().0)
    }

    #[test]
    fn a_faulted_rollout_is_run_again_until_it_succeeds_within_its_tries() {
        let (r, calls, retries) = run(2, 3);
        assert!(r.is_ok());
        assert_eq!((calls, retries), (3, 2));
        let (r, calls, retries) = run(0, 3);
        assert!(r.is_ok());
        assert_eq!((calls, retries), (1, 0));
    }

    #[test]
    fn after_its_tries_the_fault_goes_up() {
        let (r, calls, retries) = run(5, 3);
        let e = r.expect_err("faulted three times");
        assert!(RemoteError::is_plant_fault(&e), "{e:?}");
        assert_eq!((calls, retries), (3, 2));
    }

    #[test]
    fn a_refusal_is_not_retried() {
        struct Refuses<'c>(&'c AtomicU64);
        impl RolloutRunner for Refuses<'_> {
            fn rollout(&mut self, _: &Task, _: &Theta) -> Result<RolloutRecord, RunnerError> {
                self.0.fetch_add(1, Ordering::Relaxed);
                Err(RunnerError(Box::new(RemoteError::Refused {
                    edge: NodeId::new("e").expect("id"),
                    reason: "θ[3] = NaN is not finite".into(),
                })))
            }
        }
        let (counts, calls) = (RetryCounts::default(), AtomicU64::new(0));
        let result = RetryingRunner::new(
            Box::new(Refuses(&calls)),
            Box::new(Ready(AtomicBool::new(false))),
            RetryPolicy::default(),
            &counts,
        )
        .rollout(&Task(vec![0.0]), &Theta::zeros(1, 3));
        assert!(result.is_err());
        assert_eq!((calls.load(Ordering::Relaxed), counts.get()), (1, (0, 0)));
    }
}
