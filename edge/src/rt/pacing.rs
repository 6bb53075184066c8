//! Pacing of the control loop: absolute deadlines or back to back.
//!
//! Realtime: deadline `d_k = t₀ + k·T`; wait by sleeping until `d_k − SPIN_US`
//! and spinning to `d_k` (the sleep alone wakes up late on a loaded
//! machine). Spinning the whole period is worse, not better: a SCHED_FIFO
//! thread that never sleeps is throttled by the kernel
//! (`sched_rt_runtime_us`; ARCHITECTURE.md has the stalls measured). The
//! period error of tick k is `wake_k − d_k`. When a tick
//! ends after `d_{k+1}` it is an overrun; when the loop is more than one
//! period behind, the schedule restarts from now instead of bursting.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Spin for the last this many µs before a deadline.
pub const SPIN_US: u64 = 150;

/// How the loop paces its ticks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Pacing {
    /// Wall clock, one tick per period (robots).
    Realtime,
    /// As fast as the CPU allows (simulated plants).
    Max,
}

/// Absolute-deadline pacer for one loop.
#[derive(Debug)]
pub struct Pacer {
    period: Duration,
    spin: Duration,
    next: Instant,
}

impl Pacer {
    /// A pacer whose first deadline is one period from now, spinning the
    /// last [`SPIN_US`] µs before each.
    #[must_use]
    pub fn new(period: Duration) -> Self {
        Self::with_spin(period, Duration::from_micros(SPIN_US))
    }

    /// The same with another spin; zero sleeps all the way, as `cyclictest`
    /// does (the benchmark's baseline sleeper).
    #[must_use]
    pub fn with_spin(period: Duration, spin: Duration) -> Self {
        Self {
            period,
            spin,
            next: Instant::now() + period,
        }
    }

    /// Waits for the next deadline; returns the wake-up time and the period
    /// error in ns (how late it woke).
    pub fn wait(&mut self) -> (Instant, u64) {
        let spin = self.spin;
        let now = Instant::now();
        if self.next > now + spin {
            std::thread::sleep(self.next - now - spin);
        }
        while Instant::now() < self.next {
            std::hint::spin_loop();
        }
        let wake = Instant::now();
        let late = wake.saturating_duration_since(self.next);
        (wake, u64::try_from(late.as_nanos()).unwrap_or(u64::MAX))
    }

    /// Advances to the next deadline after a tick that ended at `end`;
    /// returns true if the tick overran it.
    pub fn advance(&mut self, end: Instant) -> bool {
        self.next += self.period;
        let overrun = end > self.next;
        if end > self.next + self.period {
            self.next = end + self.period;
        }
        overrun
    }
}
