//! ILC on a known delayed linear plant: the error shrinks and the delay is found.
//!
//! Plant (per DOF, control rate): `q(t) = Σ_k h_k u(t − d − k) + w(t)` with a
//! short low-pass FIR h, a pure delay of d steps and a repeating disturbance w
//! (what a feed-forward signal can cancel). The reference is a smooth curve.

use skillmem_core::delay::{DelayMethod, DelaySource};
use skillmem_core::ilc::IlcGains;
use skillmem_core::optimize::{optimize, IlcConfig, IlcLaw};
use skillmem_core::runner::{RolloutRunner, RunnerError};
use skillmem_core::stop::{StopReason, StopRule};
use skillmem_shared::dmp::{DmpConfig, MapCache, Theta};
use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use skillmem_shared::task::Task;

const N: usize = 250;
const PERIOD: f64 = 0.02;

struct DelayedPlant {
    delay: usize,
    map: skillmem_shared::dmp::DmpMap,
}

impl DelayedPlant {
    fn reference(j: usize, t: usize) -> f64 {
        let x = t as f64 / N as f64;
        (1.0 + j as f64) * (std::f64::consts::PI * x).sin().powi(2) * (2.0 * x + j as f64).cos()
    }
}

impl RolloutRunner for DelayedPlant {
    fn rollout(&mut self, _task: &Task, theta: &Theta) -> Result<RolloutRecord, RunnerError> {
        let u = self.map.decode(theta);
        let h = [0.25, 0.5, 0.25];
        let mut q = Signal::zeros(2, N, PERIOD);
        let mut q_ref = Signal::zeros(2, N, PERIOD);
        for j in 0..2 {
            for t in 0..N {
                let mut y = 0.0;
                for (k, hk) in h.iter().enumerate() {
                    if let Some(s) = t.checked_sub(self.delay + k) {
                        y += hk * u.at(j, s);
                    }
                }
                // Zero in the rest phases, like a load that acts only in motion.
                let x = t as f64 / N as f64;
                let w =
                    -0.3 * (std::f64::consts::PI * x).sin().powi(2) * (6.0 * x + j as f64).cos();
                q.set(j, t, 0.5 * y + w);
                q_ref.set(j, t, Self::reference(j, t));
            }
        }
        Ok(RolloutRecord {
            q_ref,
            q,
            u_ffwd: u,
            u_fb: Signal::zeros(2, N, PERIOD),
            pressure: None,
            stats: RolloutStats::default(),
        })
    }
}

/// The ILC settings of these tests: P-type gain `kp` on both DOF, window 10,
/// the delay found by cross-correlation.
fn config(kp: f64, stop: StopRule, law: IlcLaw) -> IlcConfig {
    IlcConfig {
        gains: IlcGains {
            kp: vec![kp, kp],
            kd: vec![0.0, 0.0],
        },
        window: 10,
        max_delay_s: 0.4,
        fixed_delay_s: None,
        delay_method: DelayMethod::CrossCorrelation,
        stop,
        law,
    }
}

#[test]
fn ilc_cancels_the_error_of_a_delayed_linear_plant_and_finds_its_delay() {
    for delay in [3usize, 8] {
        let dmp = DmpConfig {
            k_s: 400.0,
            ..DmpConfig::default()
        };
        let mut plant = DelayedPlant {
            delay,
            map: skillmem_shared::dmp::DmpMap::new(&dmp, N, PERIOD).expect("valid"),
        };
        let config = config(
            1.0,
            StopRule {
                tolerance_mse: 1e-6,
                min_gain: 0.01,
                patience: 3,
                max_rollouts: 40,
                floor_margin: None,
            },
            IlcLaw::default(),
        );
        let mut maps = MapCache::new(dmp);
        let out = optimize(
            &mut plant,
            &Task(vec![]),
            Theta::zeros(2, 22),
            &config,
            &mut maps,
            None,
            None,
        )
        .expect("runs");
        assert_eq!(out.delay.source, DelaySource::InputOutput);
        // The FIR adds one step of group delay to the pure delay.
        assert_eq!(out.delay.steps, delay + 1, "delay found");
        let ratio = out.best_mse() / out.mse[0];
        assert!(
            ratio < 1e-3,
            "delay {delay}: error ratio {ratio:e} after {} rollouts",
            out.rollouts()
        );
        assert_eq!(out.reason, StopReason::Tolerance);
        // Best iterate kept: nothing later was better.
        assert!(out.mse.iter().all(|&m| m >= out.best_mse()));
    }
}

/// The lifted law on the same plant: after the first (PD) update it steps
/// through the impulse response it fits on the task's rollouts — half the
/// least-squares step (γ = 0.5), so a perfect model cuts the MSE 4× per
/// rollout — while a PD law of low gain (k_P 0.4 against the plant's gain
/// of 0.5) cuts it by 0.64: after 6 rollouts the lifted law is far ahead.
#[test]
fn the_lifted_law_converges_faster_than_the_pd_law_on_a_delayed_linear_plant() {
    let dmp = DmpConfig {
        k_s: 400.0,
        ..DmpConfig::default()
    };
    let run = |law: IlcLaw| {
        let mut plant = DelayedPlant {
            delay: 8,
            map: skillmem_shared::dmp::DmpMap::new(&dmp, N, PERIOD).expect("valid"),
        };
        let config = config(
            0.4,
            StopRule {
                tolerance_mse: 0.0,
                min_gain: 0.01,
                patience: usize::MAX,
                max_rollouts: 6,
                floor_margin: None,
            },
            law,
        );
        let mut maps = MapCache::new(dmp.clone());
        optimize(
            &mut plant,
            &Task(vec![]),
            Theta::zeros(2, 22),
            &config,
            &mut maps,
            None,
            None,
        )
        .expect("runs")
    };
    let pd = run(IlcLaw::PdType);
    let lifted = run(IlcLaw::Lifted(skillmem_core::lifted::LiftedGains::default()));
    // The same first update (the PD law's).
    assert_eq!(pd.mse[..2], lifted.mse[..2]);
    let (p, l) = (pd.best_mse() / pd.mse[0], lifted.best_mse() / lifted.mse[0]);
    eprintln!("after 6 rollouts: PD {p:e}, lifted {l:e} of the first error");
    assert!(l < 0.2 * p, "lifted {l:e} vs PD {p:e}");
}
