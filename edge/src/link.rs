//! The hand-off between the control thread and the comms thread.
//!
//! Three pre-allocated, wait-free single-producer single-consumer rings
//! (`rtrb`): jobs comms → control (capacity 1: at most one rollout waits),
//! finished jobs control → comms, and per-tick timing samples control →
//! comms (full ring: the sample is dropped and counted). Counters the comms
//! side reads at any time are atomics. Nothing here locks or allocates after
//! [`link`].

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use rtrb::{Consumer, Producer, RingBuffer};
use skillmem_shared::msg::RolloutId;

use skillmem_robots::plant::PlantFault;
use skillmem_robots::rollout::RolloutRun;

/// Who asked for a rollout: a learner's command, or a local exec request.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobTag {
    /// A learner's rollout command.
    Command(RolloutId),
    /// An exec request (local PS(τ)), by the comms side's request number.
    Exec(u64),
}

/// One rollout to run, fully built by the comms side.
pub struct Job<S> {
    /// Origin.
    pub tag: JobTag,
    /// Per-rollout set-up of the station.
    pub setup: S,
    /// The run, with its reference, feed-forward and record buffers.
    pub run: RolloutRun<'static>,
    /// Model version the θ came from (exec) or 0.
    pub model_version: u64,
    /// Set by the control thread when the plant failed during the run (the
    /// job then comes back unfinished).
    pub fault: Option<PlantFault>,
}

/// Timing of one tick, ns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickSample {
    /// Wake-up minus deadline (0 in max pacing).
    pub period_error_ns: u64,
    /// Compute time of the tick.
    pub tick_ns: u64,
}

/// Counters shared by both sides.
#[derive(Debug, Default)]
pub struct Counters {
    /// Ticks run.
    pub ticks: AtomicU64,
    /// Ticks that ended after the next deadline.
    pub overruns: AtomicU64,
    /// Timing samples dropped because the ring was full.
    pub dropped_samples: AtomicU64,
    /// Rollouts completed.
    pub rollouts: AtomicU64,
    /// Rollouts ended by a plant fault.
    pub faults: AtomicU64,
    /// True while the loop is in its safe state after a fault.
    pub safe: AtomicBool,
    /// Set by the comms side to stop the loop.
    pub stop: AtomicBool,
}

impl Counters {
    /// Reads a counter.
    #[must_use]
    pub fn get(counter: &AtomicU64) -> u64 {
        counter.load(Ordering::Relaxed)
    }
}

/// The control thread's ends.
pub struct RtEnd<S> {
    /// Jobs to run.
    pub jobs: Consumer<Job<S>>,
    /// Finished jobs.
    pub done: Producer<Job<S>>,
    /// Timing samples.
    pub samples: Producer<TickSample>,
    /// Shared counters.
    pub counters: Arc<Counters>,
}

/// The comms thread's ends.
pub struct CommsEnd<S> {
    /// Jobs to run.
    pub jobs: Producer<Job<S>>,
    /// Finished jobs.
    pub done: Consumer<Job<S>>,
    /// Timing samples.
    pub samples: Consumer<TickSample>,
    /// Shared counters.
    pub counters: Arc<Counters>,
}

/// Most jobs on the control side at once (queued, playing, or finished and
/// not yet taken back): the comms side hands a job over only below it, so
/// the `done` ring, of this capacity, can never be full when the control
/// thread returns a job. Two: one playing while the next waits, which is
/// what a pipelined learner needs.
pub const MAX_IN_FLIGHT: usize = 2;

/// Creates the three rings and the counters.
#[must_use]
pub fn link<S>(sample_capacity: usize) -> (RtEnd<S>, CommsEnd<S>) {
    let (jobs_tx, jobs_rx) = RingBuffer::new(1);
    let (done_tx, done_rx) = RingBuffer::new(MAX_IN_FLIGHT);
    let (samples_tx, samples_rx) = RingBuffer::new(sample_capacity);
    let counters = Arc::new(Counters::default());
    (
        RtEnd {
            jobs: jobs_rx,
            done: done_tx,
            samples: samples_tx,
            counters: counters.clone(),
        },
        CommsEnd {
            jobs: jobs_tx,
            done: done_rx,
            samples: samples_rx,
            counters,
        },
    )
}
