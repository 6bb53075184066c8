//! DMP benchmarks: fit (encode) and decode of one DOF, 20 basis functions, 1000 samples.

use criterion::{criterion_group, criterion_main, Criterion};
use skillmem_shared::dmp::{DmpConfig, DmpMap};
use std::hint::black_box;

fn dmp(c: &mut Criterion) {
    let config = DmpConfig::default();
    let len = 1000;
    let map = DmpMap::new(&config, len, 0.02).expect("valid config");
    let u: Vec<f64> = (0..len)
        .map(|n| (n as f64 * 0.01).sin() + 0.3 * (n as f64 * 0.037).cos())
        .collect();
    let mut params = vec![0.0; config.params_per_dof()];
    c.bench_function("dmp_fit_20basis_1000samples", |b| {
        b.iter(|| map.encode_dof(black_box(&u), black_box(&mut params)))
    });
    map.encode_dof(&u, &mut params);
    let mut out = vec![0.0; len];
    c.bench_function("dmp_decode_1000samples", |b| {
        b.iter(|| map.decode_dof(black_box(&params), black_box(&mut out)))
    });
    c.bench_function("dmp_map_build_1000samples", |b| {
        b.iter(|| DmpMap::new(black_box(&config), len, 0.02))
    });
}

criterion_group!(benches, dmp);
criterion_main!(benches);
