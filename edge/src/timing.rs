//! Loop timing statistics, kept on the comms side from the control thread's samples.
//!
//! Histograms (HdrHistogram, 1 µs … 10 s, 3 significant digits) of the
//! period error and the tick compute time; [`TimingStats::snapshot`] reads
//! p50 / p99 / max and the counters into a [`LoopTiming`].

use hdrhistogram::Histogram;
use skillmem_shared::msg::LoopTiming;

use crate::link::{Counters, TickSample};

/// Period-error and tick-time histograms.
pub struct TimingStats {
    period_us: u64,
    period_error: Histogram<u64>,
    tick: Histogram<u64>,
}

impl TimingStats {
    /// Empty statistics for a loop of nominal period `period_us`.
    #[must_use]
    pub fn new(period_us: u64) -> Self {
        // Bounds are constants within hdrhistogram's limits.
        let hist = || {
            Histogram::new_with_bounds(1, 10_000_000, 3)
                .unwrap_or_else(|_| unreachable!("valid bounds"))
        };
        Self {
            period_us,
            period_error: hist(),
            tick: hist(),
        }
    }

    /// Adds one tick's sample.
    pub fn record(&mut self, s: TickSample) {
        self.period_error
            .saturating_record((s.period_error_ns / 1000).max(1));
        self.tick.saturating_record((s.tick_ns / 1000).max(1));
    }

    /// Clears the histograms (e.g. after a warm-up).
    pub fn reset(&mut self) {
        self.period_error.reset();
        self.tick.reset();
    }

    /// The statistics with the shared counters.
    #[must_use]
    pub fn snapshot(&self, counters: &Counters) -> LoopTiming {
        let q = |h: &Histogram<u64>, q: f64| {
            if h.is_empty() {
                0
            } else {
                h.value_at_quantile(q)
            }
        };
        LoopTiming {
            period_us: self.period_us,
            ticks: Counters::get(&counters.ticks),
            overruns: Counters::get(&counters.overruns),
            period_error_p50_us: q(&self.period_error, 0.5),
            period_error_p99_us: q(&self.period_error, 0.99),
            period_error_max_us: if self.period_error.is_empty() {
                0
            } else {
                self.period_error.max()
            },
            tick_p50_us: q(&self.tick, 0.5),
            tick_p99_us: q(&self.tick, 0.99),
            tick_max_us: if self.tick.is_empty() {
                0
            } else {
                self.tick.max()
            },
        }
    }
}
