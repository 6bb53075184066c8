//! Learner benchmarks: one OS-ELM update (H = 50; N = 44 and 132) and one ILC
//! iteration (filter, shifted PD update, DMP re-encoding) for 2 DOF × 250 and
//! 6 DOF × 2000 samples.

use criterion::{criterion_group, criterion_main, Criterion};
use skillmem_core::ilc::{IlcGains, IlcStep};
use skillmem_core::oselm::Oselm;
use skillmem_shared::dmp::{DmpConfig, DmpMap};
use skillmem_shared::rollout::{RolloutRecord, RolloutStats};
use skillmem_shared::signal::Signal;
use std::hint::black_box;

fn oselm(c: &mut Criterion) {
    for outputs in [44, 132] {
        let mut model = Oselm::new(50, outputs, 1e-3, 1.0).expect("valid");
        let h: Vec<f64> = (0..50)
            .map(|i| 1.0 / (1.0 + (-(i as f64 * 0.1 - 2.5)).exp()))
            .collect();
        let t: Vec<f64> = (0..outputs).map(|i| (i as f64).sin() * 10.0).collect();
        c.bench_function(&format!("oselm_update_h50_n{outputs}"), |b| {
            b.iter(|| model.update(black_box(&h), black_box(&t)))
        });
    }
}

fn record(dof: usize, len: usize, period: f64) -> RolloutRecord {
    let wave = |j: usize, lag: f64| -> Vec<f64> {
        (0..len)
            .map(|n| ((n as f64 - lag) * 0.01 + j as f64).sin())
            .collect()
    };
    let q_ref: Vec<Vec<f64>> = (0..dof).map(|j| wave(j, 0.0)).collect();
    let q: Vec<Vec<f64>> = (0..dof).map(|j| wave(j, 8.0)).collect();
    RolloutRecord {
        q_ref: Signal::from_channels(&q_ref, period).expect("equal"),
        q: Signal::from_channels(&q, period).expect("equal"),
        u_ffwd: Signal::zeros(dof, len, period),
        u_fb: Signal::zeros(dof, len, period),
        pressure: None,
        stats: RolloutStats::default(),
    }
}

fn ilc(c: &mut Criterion) {
    for (dof, len, period, window) in [(2usize, 250usize, 0.02, 15usize), (6, 2000, 1.0 / 30.0, 20)]
    {
        let map = DmpMap::new(&DmpConfig::default(), len, period).expect("valid");
        let rec = record(dof, len, period);
        let gains = IlcGains {
            kp: vec![10.0; dof],
            kd: vec![80.0; dof],
        };
        let mut step = IlcStep::new(window);
        c.bench_function(&format!("ilc_iteration_{dof}dof_{len}samples"), |b| {
            b.iter(|| step.update(black_box(&rec), 6, &gains, 1.0, &map))
        });
    }
}

criterion_group!(benches, oselm, ilc);
criterion_main!(benches);
