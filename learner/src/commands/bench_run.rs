//! Benchmarks that need processes: what `skillmem-learner bench hop|rt`
//! measures ([`super::bench`] prints it).
//!
//! **hop** — the θ hop learner → edge beside a raw zenoh ping-pong, in the
//! same run, same session configuration (peer, loopback, multicast off):
//! * raw: a `bench-pong` process echoes raw bytes of the size of an encoded
//!   arm2 [`RolloutCommand`] ([`skillmem_transport::RawPinger`]), timed as
//!   zenoh's `z_ping` times it (put → reply in the calling thread);
//!   one-way = RTT / 2;
//! * θ: a real edge process gets a `RolloutCommand` (θ of 2 × 22) whose task
//!   is out of range, so its comms thread decodes and validates it and
//!   answers at once with a `Failed` report: the full command path of the
//!   edge, both ways through skillmem's keys and codec; one-way = RTT / 2.
//!
//! Raw and θ round trips alternate, back to back and at 100 Hz, so that
//! both see the same moments of a noisy machine; medians and 99th
//! percentiles in µs.
//!
//! **rt** — the 1 kHz realtime loop while the learner trains: one edge in
//! realtime pacing trains tasks for `seconds`, optionally beside `load_edges`
//! max-pacing edges that train too (a saturating load); the realtime edge's
//! status gives ticks, overruns, period error p50 / p99 / max and the
//! scheduling it obtained. Beside it, on the same CPU one priority lower, a
//! bare sleeper with the same period and no work counts the wake-ups that
//! come a period late: the platform's share, in the same run (as the raw
//! ping-pong is the hop's).
//!
//! **rt --flood** — the same, while a [`HostilePeer`] floods every key with
//! its volleys back to back and answers every command to the realtime edge
//! with forged reports: the edge's comms thread decodes and refuses all of
//! it beside the loop; the loop's overruns, against the run without the
//! flood and against the sleeper, say whether any of it reached the loop.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use skillmem_edge::rt::pacing::Pacer;
use skillmem_edge::rt::scheduling::{realtime_cpu, request_realtime};
use skillmem_edge::rt::steal::steal_ms;
use skillmem_robots::robot::shapes::ShapeFamily;
use skillmem_shared::dmp::{DmpConfig, Theta};
use skillmem_shared::keys;
use skillmem_shared::msg::{EdgeStatus, NodeId, RolloutCommand, RolloutId};
use skillmem_shared::task::Task;
use skillmem_shared::wire;
use skillmem_transport::{Node, ZenohConfig};

use skillmem_lab::hostile::HostilePeer;
use skillmem_lab::service::edges::{EdgeLink, RemoteError};
use skillmem_lab::service::learner::LearnerService;
use skillmem_lab::service::session::train;
use skillmem_lab::service::spawn::{EdgeProcesses, EdgeProgram};
use skillmem_lab::skills::arm2::arm2_spec;

/// Percentiles of a set of durations, µs.
#[derive(Clone, Copy, Debug)]
pub struct Percentiles {
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
}

fn percentiles(mut v: Vec<Duration>) -> Percentiles {
    v.sort_unstable();
    let at = |q: f64| {
        v.get(((v.len() as f64 - 1.0) * q).round() as usize)
            .map_or(f64::NAN, |d| d.as_secs_f64() * 1e6)
    };
    Percentiles {
        p50_us: at(0.5),
        p99_us: at(0.99),
    }
}

fn half(p: Percentiles) -> Percentiles {
    Percentiles {
        p50_us: p.p50_us / 2.0,
        p99_us: p.p99_us / 2.0,
    }
}

/// Runs the raw pong side until killed (`bench-pong`).
pub fn pong(listen: u16, connect: u16) -> anyhow::Result<()> {
    let node = Node::open(&ZenohConfig::loopback(listen, &[connect]))?;
    let _pong = node.raw_pong("skillmem/bench/raw")?;
    loop {
        std::thread::park();
    }
}

/// One row of the hop benchmark.
#[derive(Clone, Copy, Debug)]
pub struct HopRow {
    /// Rate label.
    pub rate: &'static str,
    /// Raw zenoh one-way.
    pub raw: Percentiles,
    /// θ hop one-way.
    pub theta: Percentiles,
}

/// The θ-hop benchmark.
pub fn hop(port: u16, count: usize) -> anyhow::Result<Vec<HopRow>> {
    let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[]))?);
    let program = EdgeProgram::this_executable()?;
    let _edge = EdgeProcesses::spawn(&program, "hop-", 1, port + 1, port, "max")?;
    let exe = std::env::current_exe()?;
    let mut pong = std::process::Command::new(exe)
        .args([
            "bench-pong",
            "--listen",
            &(port + 2).to_string(),
            "--connect",
            &port.to_string(),
        ])
        .spawn()
        .context("cannot start bench-pong")?;
    let result = (|| {
        let skill = NodeId::new("arm2")?;
        let link = EdgeLink::new(node.clone(), skill, Duration::from_secs(10))?;
        let edges = link.wait_for_edges(1, Duration::from_secs(30));
        let edge = edges.first().context("the edge did not come up")?.clone();
        let dmp = DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        };
        let theta = Theta::from_values(2, 22, (0..44).map(|i| i as f64 * 0.1).collect())?;
        let bad = Task(vec![2.0, 0.0]); // shape out of [0, 1]: refused after decoding
        let size = wire::encode(&RolloutCommand {
            id: RolloutId { session: 1, seq: 1 },
            task: bad.clone(),
            theta: theta.clone(),
            dmp: dmp.clone(),
        })?
        .len();
        let mut pinger = node.raw_pinger("skillmem/bench/raw", size)?;
        let mut rows = Vec::new();
        for (rate, interval) in [
            ("back to back", Duration::ZERO),
            ("100 Hz", Duration::from_millis(10)),
        ] {
            let n = if interval.is_zero() {
                count
            } else {
                count.min(500)
            };
            // Raw and θ round trips alternate, one per interval, so that both
            // see the same machine; the first tenth of each warms up.
            let (mut raw, mut rtts) = (Vec::with_capacity(n), Vec::with_capacity(n));
            let mut next = Instant::now();
            for i in 0..2 * (n + n / 10) {
                if !interval.is_zero() {
                    next += interval;
                    if let Some(w) = next.checked_duration_since(Instant::now()) {
                        std::thread::sleep(w);
                    }
                }
                let keep = i / 2 >= n / 10;
                if i % 2 == 0 {
                    let rtt = pinger.round_trip()?;
                    if keep {
                        raw.push(rtt);
                    }
                } else {
                    let sent = Instant::now();
                    match link.rollout(&edge, &bad, &theta, &dmp) {
                        Err(RemoteError::Refused { .. }) => {}
                        other => anyhow::bail!("expected a refusal, got {other:?}"),
                    }
                    if keep {
                        rtts.push(sent.elapsed());
                    }
                }
            }
            rows.push(HopRow {
                rate,
                raw: half(percentiles(raw)),
                theta: half(percentiles(rtts)),
            });
        }
        Ok(rows)
    })();
    let _ = pong.kill();
    let _ = pong.wait();
    result
}

/// Wake-ups of a bare sleeper with the edge loop's period, beside it: the
/// platform's share of the overruns, measured in the same run.
#[derive(Clone, Debug, Default)]
pub struct Baseline {
    /// Periods waited.
    pub ticks: u64,
    /// Wake-ups that missed the next deadline: overruns by the loop's own
    /// definition ([`Pacer::advance`]), with no work in the tick.
    pub late: u64,
    /// Latest wake-up, µs.
    pub max_late_us: u64,
    /// The scheduling the sleeper obtained.
    pub scheduling: String,
}

/// Priority of the baseline sleeper: one below the edge's default (80), so
/// that it never delays the loop it is compared with.
const BASELINE_PRIORITY: u8 = 79;

/// The loop's pacer without spin (as `cyclictest` sleeps) and without work,
/// on the realtime CPU at [`BASELINE_PRIORITY`], until `stop`.
fn baseline(stop: &AtomicBool, period: Duration) -> Baseline {
    let mut b = Baseline {
        scheduling: request_realtime(BASELINE_PRIORITY, false),
        ..Baseline::default()
    };
    let mut pacer = Pacer::with_spin(period, Duration::ZERO);
    while !stop.load(Ordering::Relaxed) {
        let (_, late_ns) = pacer.wait();
        b.ticks += 1;
        b.max_late_us = b.max_late_us.max(late_ns / 1000);
        if pacer.advance(Instant::now()) {
            b.late += 1;
        }
    }
    b
}

/// Result of the realtime-loop benchmark.
#[derive(Clone, Debug)]
pub struct RtResult {
    /// The realtime edge's status at the end.
    pub status: EdgeStatus,
    /// The bare sleeper beside it.
    pub baseline: Baseline,
    /// Rollouts trained during the run.
    pub rollouts: u64,
    /// Seconds run.
    pub seconds: f64,
    /// The CPU the loop and the sleeper ran on.
    pub cpu: usize,
    /// Steal time on that CPU during the run, ms (`None`: not reported).
    pub steal_ms: Option<u64>,
    /// Hostile volleys put during the run (`--flood`; 0 without).
    pub volleys: u64,
    /// Rollout reports the learner refused, by reason.
    pub learner_rejected: BTreeMap<String, u64>,
    /// The learner's model version at the end (the edge's should be it).
    pub learner_version: u64,
}

/// The realtime-loop benchmark, with `load_edges` max-pacing edges training too.
pub fn rt(port: u16, seconds: u64, load_edges: usize, flood: bool) -> anyhow::Result<RtResult> {
    let node = Arc::new(Node::open(&ZenohConfig::loopback(port, &[]))?);
    let service = LearnerService::start(
        node,
        arm2_spec(1),
        NodeId::new("learner")?,
        Duration::from_secs(60),
    )?;
    let program = EdgeProgram::this_executable()?;
    let _rt_edge = EdgeProcesses::spawn(&program, "rt-", 1, port + 1, port, "realtime")?;
    let _load = EdgeProcesses::spawn(&program, "load-", load_edges, port + 2, port, "max")?;
    let live = service
        .link()
        .wait_for_edges(1 + load_edges, Duration::from_secs(30));
    anyhow::ensure!(live.len() == 1 + load_edges, "edges did not come up");
    let rt_id = NodeId::new("rt-1")?;
    let skill = NodeId::new("arm2")?;
    let peer = if flood {
        let evil = Node::open(&ZenohConfig::loopback(port + 40, &[port, port + 1]))?;
        let peer = HostilePeer::connect(evil, &skill, &rt_id, arm2_spec(1).dmp)?;
        let mimic = peer.mimic()?;
        Some((peer, mimic))
    } else {
        None
    };
    let volleys = AtomicU64::new(0);
    let (stop, done) = (AtomicBool::new(false), AtomicBool::new(false));
    let cpu = realtime_cpu();
    let steal_before = steal_ms(cpu);
    let start = Instant::now();
    // Each edge trains in its own thread, one task per session, so the
    // max-pacing edge keeps the machine busy all the time.
    let baseline = std::thread::scope(|s| -> anyhow::Result<Baseline> {
        let trainers: Vec<_> = live
            .iter()
            .enumerate()
            .map(|(k, edge)| {
                let (service, stop) = (&service, &stop);
                s.spawn(move || -> anyhow::Result<()> {
                    let mut n = 0usize;
                    while !stop.load(Ordering::Relaxed) {
                        let task = Task(vec![
                            ShapeFamily::shape_of_index(1 + (37 * n + 11 * k) % 100),
                            (n % 3) as f64,
                        ]);
                        train(
                            service,
                            vec![task],
                            std::slice::from_ref(edge),
                            &|_, _| {},
                            None,
                        )?;
                        n += 1;
                    }
                    Ok(())
                })
            })
            .collect();
        // The sleeper and the flood last as long as the loop is measured:
        // until the trainers have finished their tasks in hand.
        let sleeper = s.spawn(|| baseline(&done, Duration::from_millis(1)));
        let flood = peer.as_ref().map(|(peer, _)| {
            s.spawn(|| -> anyhow::Result<()> {
                while !done.load(Ordering::Relaxed) {
                    peer.volley()?;
                    volleys.fetch_add(1, Ordering::Relaxed);
                }
                Ok(())
            })
        });
        std::thread::sleep(Duration::from_secs(seconds));
        stop.store(true, Ordering::Relaxed);
        let trained = trainers
            .into_iter()
            .try_for_each(|t| t.join().map_err(|_| anyhow::anyhow!("trainer panicked"))?);
        done.store(true, Ordering::Relaxed);
        if let Some(f) = flood {
            f.join().map_err(|_| anyhow::anyhow!("flood panicked"))??;
        }
        trained?;
        sleeper
            .join()
            .map_err(|_| anyhow::anyhow!("baseline sleeper panicked"))
    })?;
    let seconds_run = start.elapsed().as_secs_f64();
    let steal = steal_before
        .zip(steal_ms(cpu))
        .map(|(a, b)| b.saturating_sub(a));
    drop(peer);
    // Telemetry reaches the status once a second; take the freshest.
    std::thread::sleep(Duration::from_millis(1100));
    let raw = service
        .link()
        .node()
        .query_raw(&keys::status(&skill, &rt_id), Duration::from_secs(2))?;
    let status: EdgeStatus =
        wire::from_json(raw.first().context("no status from the realtime edge")?)?;
    let rollouts = service.link().rollouts_per_edge().values().sum();
    Ok(RtResult {
        status,
        baseline,
        rollouts,
        seconds: seconds_run,
        cpu,
        steal_ms: steal,
        volleys: volleys.into_inner(),
        learner_rejected: service.link().rejected(),
        learner_version: service.latest().version,
    })
}
