//! The control loop: one thread, one station, jobs in, finished jobs out.
//!
//! ```text
//! state Idle:           pop a job if any → station.begin(setup, run) → Playing
//!                       none → station.hold() (realtime) / park until a job (max)
//! state Playing:        station.tick(run); done → push the job back → Idle
//!                       plant fault → station.safe(), job back with the fault → Safe
//! state Safe { fault }: station.safe() every tick; a new job → begin → Playing
//! every tick:           realtime: absolute deadline, time the tick, push a
//!                       TickSample (dropped and counted if full); max: none of it
//! ```
//!
//! The period is the robot model's feedback tick ([`Robot::tick_period_s`]);
//! buffers are sized by the station, not here. Idle in realtime pacing
//! holds the pose (the robot is still controlled); idle in max pacing parks
//! until the comms side hands over a job (or 5 ms pass) instead of burning a
//! core, and a finished job unparks the comms thread
//! ([`ControlLoop::with_waker`]): no poll stands between a command and its
//! rollout, or between a rollout and its report. A fault in `hold` also
//! leads to Safe. [`ControlLoop::step`] is one iteration without pacing, for
//! tests.
//!
//! [`Robot::tick_period_s`]: skillmem_robots::robot::Robot::tick_period_s

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use skillmem_robots::plant::PlantFault;
use skillmem_robots::station::Station;

use super::pacing::{Pacer, Pacing};

/// How long an idle loop in max pacing sleeps unless a job wakes it.
const IDLE_WAIT: Duration = Duration::from_millis(5);
use crate::link::{Job, RtEnd, TickSample};

// The job is moved in once per rollout and never copied per tick; boxing it
// would only add an allocation on the comms side.
#[allow(clippy::large_enum_variant)]
enum State<S> {
    Idle,
    Playing(Job<S>),
    Safe(PlantFault),
}

/// What one iteration did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// A rollout tick ran.
    Played,
    /// Nothing to play.
    Idle,
    /// In the safe state after a fault.
    Safe(PlantFault),
}

/// The loop's state; run it with [`ControlLoop::run`] on its own thread.
pub struct ControlLoop<T: Station> {
    station: T,
    end: RtEnd<T::Setup>,
    state: State<T::Setup>,
    waker: Option<std::thread::Thread>,
}

impl<T: Station> ControlLoop<T> {
    /// A loop driving `station` through the control thread's ends of a link.
    #[must_use]
    pub fn new(station: T, end: RtEnd<T::Setup>) -> Self {
        Self {
            station,
            end,
            state: State::Idle,
            waker: None,
        }
    }

    /// Unparks `thread` (the comms thread) whenever a job comes back, so
    /// that it reports at once instead of at its next poll. `unpark` is an
    /// atomic swap and, only if that thread sleeps, one futex wake: no lock,
    /// no allocation.
    #[must_use]
    pub fn with_waker(mut self, thread: std::thread::Thread) -> Self {
        self.waker = Some(thread);
        self
    }

    /// Commands the safe state after `fault`, counts it, and returns the
    /// state to enter.
    fn go_safe(&mut self, fault: PlantFault) -> State<T::Setup> {
        self.station.safe();
        self.end.counters.safe.store(true, Ordering::Relaxed);
        self.end.counters.faults.fetch_add(1, Ordering::Relaxed);
        State::Safe(fault)
    }

    /// One iteration: take a job when idle or safe, tick, hand back a
    /// finished (or failed) job.
    pub fn step(&mut self) -> Step {
        if !matches!(self.state, State::Playing(_)) {
            if let Ok(job) = self.end.jobs.pop() {
                self.station.begin(&job.setup, &job.run);
                self.end.counters.safe.store(false, Ordering::Relaxed);
                self.state = State::Playing(job);
            }
        }
        let outcome = match &mut self.state {
            State::Playing(job) => match self.station.tick(&mut job.run) {
                Ok(_) if job.run.is_done() => Some(None),
                Ok(_) => None,
                Err(fault) => Some(Some(fault)),
            },
            State::Idle => return Step::Idle,
            State::Safe(fault) => {
                self.station.safe();
                return Step::Safe(*fault);
            }
        };
        if let Some(fault) = outcome {
            let next = match fault {
                Some(f) => self.go_safe(f),
                None => State::Idle,
            };
            if let State::Playing(mut job) = std::mem::replace(&mut self.state, next) {
                job.fault = fault;
                // The comms side keeps at most MAX_IN_FLIGHT jobs on this
                // side, the ring's capacity: never full (link.rs).
                let pushed = self.end.done.push(job);
                debug_assert!(pushed.is_ok(), "done ring full: a job lost");
                self.end.counters.rollouts.fetch_add(1, Ordering::Relaxed);
                if let Some(w) = &self.waker {
                    w.unpark();
                }
            }
        }
        Step::Played
    }

    /// Runs until the comms side sets `stop`. `period` is the realtime tick period.
    pub fn run(self, pacing: Pacing, period: Duration) {
        match pacing {
            Pacing::Realtime => self.run_realtime(period),
            Pacing::Max => self.run_max(),
        }
    }

    /// Max pacing: ticks back to back. Timing is a property of the realtime
    /// loop, so no clock is read and no sample is pushed per tick here (they
    /// cost ≈ 0.2 ms of a 4 s arm2 rollout's 0.8 ms); ticks are counted.
    fn run_max(mut self) {
        while !self.end.counters.stop.load(Ordering::Relaxed) {
            match self.step() {
                Step::Played => {
                    self.end.counters.ticks.fetch_add(1, Ordering::Relaxed);
                }
                // The comms side unparks this thread when it hands over a
                // job; the time-out only bounds how late `stop` is seen.
                Step::Idle | Step::Safe(_) => std::thread::park_timeout(IDLE_WAIT),
            }
        }
    }

    /// Realtime pacing: absolute deadlines, overruns counted, a timing sample
    /// per tick; idle ticks hold the pose.
    fn run_realtime(mut self, period: Duration) {
        let mut pacer = Pacer::new(period);
        while !self.end.counters.stop.load(Ordering::Relaxed) {
            let (wake, period_error_ns) = pacer.wait();
            match self.step() {
                Step::Played | Step::Safe(_) => {}
                Step::Idle => {
                    if let Err(fault) = self.station.hold() {
                        self.state = self.go_safe(fault);
                    }
                }
            }
            let end = Instant::now();
            let tick_ns = u64::try_from((end - wake).as_nanos()).unwrap_or(u64::MAX);
            self.end.counters.ticks.fetch_add(1, Ordering::Relaxed);
            if pacer.advance(end) {
                self.end.counters.overruns.fetch_add(1, Ordering::Relaxed);
            }
            if self
                .end
                .samples
                .push(TickSample {
                    period_error_ns,
                    tick_ns,
                })
                .is_err()
            {
                self.end
                    .counters
                    .dropped_samples
                    .fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}
