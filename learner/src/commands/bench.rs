//! `skillmem-learner bench hop|rt`: benchmarks that need processes
//! ([`super::bench_run`] runs them; this module prints their tables).

use std::fmt;

pub use super::bench_run::pong;
use super::bench_run::{self, HopRow, RtResult};

/// A benchmark.
#[derive(clap::Subcommand)]
pub enum Bench {
    /// θ hop learner → edge beside a raw zenoh ping-pong (one-way = RTT/2,
    /// back to back and at 100 Hz, p50/p99).
    Hop {
        /// Round trips back to back (100 Hz: at most 500).
        #[arg(long, default_value_t = 5000)]
        count: usize,
        /// First port on 127.0.0.1.
        #[arg(long, default_value_t = 7470)]
        port: u16,
    },
    /// Period error of a 1 kHz realtime edge loop while the learner trains
    /// (beside `--load-edges` max-pacing edges, default none).
    Rt {
        /// Seconds to run.
        #[arg(long, default_value_t = 30)]
        seconds: u64,
        /// First port on 127.0.0.1.
        #[arg(long, default_value_t = 7480)]
        port: u16,
        /// Max-pacing edges training beside it (a saturating load).
        #[arg(long, default_value_t = 0)]
        load_edges: usize,
        /// Flood every key with a hostile peer's forgeries and garbage, back
        /// to back, and forge reports for every command (issue 10).
        #[arg(long)]
        flood: bool,
    },
}

impl Bench {
    /// Runs the benchmark and prints its table.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            Bench::Hop { count, port } => {
                print!("{}", HopTable(bench_run::hop(port, count)?));
            }
            Bench::Rt {
                seconds,
                port,
                load_edges,
                flood,
            } => {
                let r = bench_run::rt(port, seconds, load_edges, flood)?;
                print!("{}", RtReport { r: &r, flood });
            }
        }
        Ok(())
    }
}

/// `bench hop`'s rows as a markdown table.
pub struct HopTable(pub Vec<HopRow>);

impl fmt::Display for HopTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "| rate | raw zenoh one-way p50 / p99 (µs) | θ hop p50 / p99 (µs) | θ hop p50 / raw p50 |")?;
        writeln!(f, "|---|---|---|---|")?;
        for r in &self.0 {
            writeln!(
                f,
                "| {} | {:.1} / {:.1} | {:.1} / {:.1} | {:.2} |",
                r.rate,
                r.raw.p50_us,
                r.raw.p99_us,
                r.theta.p50_us,
                r.theta.p99_us,
                r.theta.p50_us / r.raw.p50_us
            )?;
        }
        Ok(())
    }
}

/// `bench rt`'s result in words.
pub struct RtReport<'a> {
    /// The measurement.
    pub r: &'a RtResult,
    /// Whether a hostile peer flooded the run.
    pub flood: bool,
}

impl fmt::Display for RtReport<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (r, flood) = (self.r, self.flood);
        let t = r.status.timing;
        writeln!(
                f,
                "realtime edge over {:.1} s while training ({} rollouts in all): {} ticks, {} overruns ({:.2} per 10,000), period error p50 {} µs, p99 {} µs, max {} µs; tick p50 {} µs, p99 {} µs; scheduling: {}",
                r.seconds,
                r.rollouts,
                t.ticks,
                t.overruns,
                per_10k(t.overruns, t.ticks),
                t.period_error_p50_us,
                t.period_error_p99_us,
                t.period_error_max_us,
                t.tick_p50_us,
                t.tick_p99_us,
                r.status.scheduling
            )?;
        let b = &r.baseline;
        writeln!(
                f,
                "bare sleeper beside it (same period, no work; {}): {} wake-ups, {} missed the next deadline ({:.2} per 10,000), latest {} µs",
                b.scheduling,
                b.ticks,
                b.late,
                per_10k(b.late, b.ticks),
                b.max_late_us
            )?;
        match r.steal_ms {
                Some(ms) => writeln!(
                f,
                    "steal time on CPU {} during the run: {ms} ms (the hypervisor ran something else; 10 ms resolution)",
                    r.cpu
                ),
                None => writeln!(f, "steal time on CPU {}: not reported by this kernel", r.cpu),
            }?;
        if flood {
            writeln!(
                f,
                    "hostile flood: {} volleys ({:.1} per s); the realtime edge refused {:?} and holds model version {} (the learner's: {}), {} faults; the learner refused {:?}",
                    r.volleys,
                    r.volleys as f64 / r.seconds,
                    r.status.rejected,
                    r.status.model_version,
                    r.learner_version,
                    r.status.faults,
                    r.learner_rejected
                )?;
        }
        Ok(())
    }
}

/// `count` per 10,000 of `ticks`.
fn per_10k(count: u64, ticks: u64) -> f64 {
    count as f64 * 1e4 / ticks.max(1) as f64
}
