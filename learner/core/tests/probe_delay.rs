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

use skillmem_core::delay::DelaySource;
use skillmem_core::runner::{RolloutRunner, RunnerError};
use skillmem_core::skill::Skill;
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
    slope: f64,
    rollouts: usize,
    map: DmpMap,
}

impl RolloutRunner for DriftingPlant {
    fn rollout(&mut self, _task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let u = self.map.decode(theta);
        let (h, delay): (&[f64], usize) = if self.rollouts < self.acausal_rollouts {
            (&[1.0], 0)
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
        slope: 3.0,
        rollouts: 0,
        map: DmpMap::new(&spec.dmp, N, PERIOD).expect("a valid map"),
    }
}

/// The probe reads the response's peak (d + 1, the FIR's middle tap) to the
/// step, whatever the drift each start inherits, in one probe.
#[test]
fn the_probe_reads_the_peak_through_starts_that_drift() {
    let spec = affetto_spec(0);
    for delay in [2usize, 5, 9] {
        for coupling in [0.0, 0.5, 2.0] {
            let mut p = plant(delay, 0, coupling);
            let d = Skill::measure_probe(&spec, &mut p)
                .expect("runs")
                .expect("a reading");
            assert_eq!(d.source, DelaySource::Probe);
            assert_eq!(
                d.steps,
                delay + 1,
                "delay {delay}, coupling {coupling}: the response peaks at {}",
                delay + 1
            );
            // One probe: a warm-up and 8 pairs.
            assert_eq!(p.rollouts, 17);
        }
    }
}

/// A probe whose plant answers in the same step (a peak at the first causal
/// tap) gives no reading and the skill probes again; after three such
/// probes it has none.
#[test]
fn a_probe_without_a_reading_is_run_again_and_the_third_failure_gives_none() {
    let spec = affetto_spec(0);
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
