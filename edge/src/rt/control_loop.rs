//! The control loop: one thread, one station, jobs in, finished jobs out.
//!
//! ```text
//! state Idle:    pop a job if any → station.begin(setup, start pose) → Playing
//! state Playing: station.tick(run); when the run is done → push the job back → Idle
//! every tick:    pace (realtime: absolute deadline; max: none), time the tick,
//!                push a TickSample (dropped and counted if the ring is full)
//! ```
//!
//! Idle in realtime pacing holds the pose (the robot is still controlled);
//! idle in max pacing sleeps 200 µs per iteration instead of burning a core.
//! [`ControlLoop::step`] is one iteration without pacing, for tests.

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use super::pacing::{Pacer, Pacing};
use super::station::Station;
use crate::link::{Job, RtEnd, TickSample};

// The job is moved in once per rollout and never copied per tick; boxing it
// would only add an allocation on the comms side.
#[allow(clippy::large_enum_variant)]
enum State<S> {
    Idle,
    Playing(Job<S>),
}

/// The loop's state; run it with [`ControlLoop::run`] on its own thread.
pub struct ControlLoop<T: Station> {
    station: T,
    end: RtEnd<T::Setup>,
    state: State<T::Setup>,
    start: [f64; 8],
}

impl<T: Station> ControlLoop<T> {
    /// A loop driving `station` through the control thread's ends of a link.
    #[must_use]
    pub fn new(station: T, end: RtEnd<T::Setup>) -> Self {
        Self {
            station,
            end,
            state: State::Idle,
            start: [0.0; 8],
        }
    }

    /// One iteration: take a job when idle, tick, hand back a finished job.
    /// Returns true if a rollout tick ran (false: idle).
    pub fn step(&mut self) -> bool {
        if let State::Idle = self.state {
            if let Ok(job) = self.end.jobs.pop() {
                job.run.start_pose(&mut self.start);
                self.station.begin(&job.setup, &self.start);
                self.state = State::Playing(job);
            }
        }
        let played = match &mut self.state {
            State::Playing(job) => {
                self.station.tick(&mut job.run);
                true
            }
            State::Idle => false,
        };
        if let State::Playing(job) = &self.state {
            if job.run.is_done() {
                if let State::Playing(job) = std::mem::replace(&mut self.state, State::Idle) {
                    // Capacity 2 and at most one job in flight: never full.
                    let _ = self.end.done.push(job);
                    self.end.counters.rollouts.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        played
    }

    /// Runs until the comms side sets `stop`. `period` is the realtime tick period.
    pub fn run(mut self, pacing: Pacing, period: Duration) {
        let mut pacer = Pacer::new(period);
        while !self.end.counters.stop.load(Ordering::Relaxed) {
            let (wake, period_error_ns) = match pacing {
                Pacing::Realtime => pacer.wait(),
                Pacing::Max => (Instant::now(), 0),
            };
            let played = self.step();
            if !played {
                match pacing {
                    Pacing::Realtime => self.station.hold(),
                    Pacing::Max => {
                        std::thread::sleep(Duration::from_micros(200));
                        continue;
                    }
                }
            }
            let end = Instant::now();
            let tick_ns = u64::try_from((end - wake).as_nanos()).unwrap_or(u64::MAX);
            self.end.counters.ticks.fetch_add(1, Ordering::Relaxed);
            if pacing == Pacing::Realtime && pacer.advance(end) {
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
