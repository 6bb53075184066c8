//! The Affetto skill's delay probe on a known delayed linear plant whose
//! rollouts do not start alike.
//!
//! Plant (per joint, control rate): `q(t) = ½ Σ_k h_k u(t − d − k) + s·t/N`
//! with h = [¼, ½, ¼] (its response peaks at d + 1) and a drift whose slope
//! `s` each rollout inherits from the ones before: `s ← 0.8 s + c · mean(u)`,
//! as a controller state that the holds between rollouts carry on
//! (`start_integrator = "mean"` on the Affetto station). The probe's pairs
//! then start from different states, which a lag-0 tap fitted as the
//! response (the estimator before) read as a delay of 0.

use skillmem_core::delay::{DelayMethod, DelaySource};
use skillmem_core::runner::{RolloutRunner, RunnerError};
use skillmem_core::skill::{Skill, SkillSpec};
use skillmem_core::skills::affetto::affetto_spec;
use skillmem_shared::dmp::{DmpMap, Theta};
use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

const N: usize = 90;
const PERIOD: f64 = 1.0 / 30.0;
const DOF: usize = 6;

struct DriftingPlant {
    delay: usize,
    /// Rollouts answered with no delay at all (q(t) follows u(t)) first.
    acausal_rollouts: usize,
    coupling: f64,
    /// When > 0: the response `h_k = 0.2 · tail^k` from the delay on (a
    /// first-order lag) in place of [¼, ½, ¼].
    tail: f64,
    slope: f64,
    rollouts: usize,
    map: DmpMap,
}

impl RolloutRunner for DriftingPlant {
    fn rollout(&mut self, _task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let u = self.map.decode(theta);
        let tail: Vec<f64> = (0..30).map(|k| 0.2 * self.tail.powi(k)).collect();
        let (h, delay): (&[f64], usize) = if self.rollouts < self.acausal_rollouts {
            (&[1.0], 0)
        } else if self.tail > 0.0 {
            (&tail, self.delay)
        } else {
            (&[0.25, 0.5, 0.25], self.delay)
        };
        self.rollouts += 1;
        let mut q = Signal::zeros(DOF, N, PERIOD);
        let mut mean_u = 0.0;
        for j in 0..DOF {
            for t in 0..N {
                let y: f64 = h
                    .iter()
                    .enumerate()
                    .filter_map(|(k, hk)| t.checked_sub(delay + k).map(|s| hk * u.at(j, s)))
                    .sum();
                q.set(j, t, 0.5 * y + self.slope * t as f64 / N as f64);
                mean_u += u.at(j, t) / (DOF * N) as f64;
            }
        }
        self.slope = 0.8 * self.slope + self.coupling * mean_u;
        Ok(RolloutRecord {
            q_ref: Signal::zeros(DOF, N, PERIOD),
            q,
            u_ffwd: u,
            u_fb: Signal::zeros(DOF, N, PERIOD),
            pressure: None,
            stats: RolloutStats::default(),
        })
    }
}

fn plant(delay: usize, acausal_rollouts: usize, coupling: f64) -> DriftingPlant {
    let spec = affetto_spec(0);
    DriftingPlant {
        delay,
        acausal_rollouts,
        coupling,
        tail: 0.0,
        slope: 3.0,
        rollouts: 0,
        map: DmpMap::new(&spec.dmp, N, PERIOD).expect("a valid map"),
    }
}

/// The Affetto skill with the probe's pulse reading as its delay.
fn pulse_spec() -> SkillSpec {
    let mut spec = affetto_spec(0);
    spec.ilc.delay_method = DelayMethod::Probe;
    spec
}

/// On a symmetric pulse response both readings are its peak; on one with a
/// slow tail (a first-order lag behind the delay, as a compliant joint's)
/// the pulse reading stays near the peak (within two steps of the tail's
/// start) and the correlation lag, which weighs the whole response against
/// the bump, reads later.
#[test]
fn the_correlation_lag_reads_a_slow_tail_later_than_the_pulse_peak() {
    let spec = affetto_spec(0);
    for delay in [2usize, 5, 9] {
        let mut p = plant(delay, 0, 0.5);
        let r = Skill::probe_readings(&spec, &mut p).expect("runs");
        assert_eq!(r.pulse.map(|d| d.steps), Some(delay + 1));
        assert_eq!(r.correlation.map(|d| d.steps), Some(delay + 1));
        let mut p = plant(delay, 0, 0.5);
        p.tail = 0.8;
        let r = Skill::probe_readings(&spec, &mut p).expect("runs");
        let (pulse, corr) = (r.pulse.expect("a peak"), r.correlation.expect("a lag"));
        // The ridge and the drift columns blur a peak at the tail's start
        // (the estimator's doc): within two steps of it.
        assert!(
            (delay..=delay + 2).contains(&pulse.steps),
            "delay {delay}: {pulse:?}"
        );
        assert!(
            corr.steps > pulse.steps,
            "delay {delay}: {corr:?} vs {pulse:?}"
        );
        assert_eq!(r.for_method(DelayMethod::ProbeCorrelation), Some(corr));
        assert_eq!(r.for_method(DelayMethod::Probe), Some(pulse));
    }
}

/// The probe reads the response's peak (d + 1, the FIR's middle tap) to the
/// step, whatever the drift each start inherits, in one probe: by either
/// reading (the response is symmetric).
#[test]
fn the_probe_reads_the_peak_through_starts_that_drift() {
    for spec in [pulse_spec(), affetto_spec(0)] {
        for delay in [2usize, 5, 9] {
            for coupling in [0.0, 0.5, 2.0] {
                let mut p = plant(delay, 0, coupling);
                let d = Skill::measure_probe(&spec, &mut p)
                    .expect("runs")
                    .expect("a reading");
                let source = match spec.ilc.delay_method {
                    DelayMethod::Probe => DelaySource::Probe,
                    _ => DelaySource::ProbeCorrelation,
                };
                assert_eq!(d.source, source);
                assert_eq!(
                    d.steps,
                    delay + 1,
                    "{}: delay {delay}, coupling {coupling}: the response peaks at {}",
                    spec.ilc.delay_method,
                    delay + 1
                );
                // One probe: a warm-up and 8 pairs.
                assert_eq!(p.rollouts, 17);
            }
        }
    }
}

/// A probe whose plant answers in the same step (a peak at the first causal
/// tap) gives no reading and the skill probes again; after three such
/// probes it has none.
#[test]
fn a_probe_without_a_reading_is_run_again_and_the_third_failure_gives_none() {
    for method in [DelayMethod::Probe, DelayMethod::ProbeCorrelation] {
        let mut spec = affetto_spec(0);
        spec.ilc.delay_method = method;
        // The first probe's rollouts answer in the same step (no causal peak).
        let mut p = plant(5, 17, 0.5);
        let d = Skill::measure_probe(&spec, &mut p)
            .expect("runs")
            .expect("the second probe reads");
        assert_eq!(d.steps, 6);
        assert_eq!(p.rollouts, 34);
        // A plant that never answers causally: three probes, then none.
        let mut p = plant(5, usize::MAX, 0.5);
        assert_eq!(Skill::measure_probe(&spec, &mut p).expect("runs"), None);
        assert_eq!(p.rollouts, 51);
    }
}
