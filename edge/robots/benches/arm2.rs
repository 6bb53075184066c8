//! arm2 benchmarks: one RK4 physics step (1 ms) and one whole 4 s rollout with PID.

use criterion::{criterion_group, criterion_main, Criterion};
use skillmem_robots::plant::arm2::{Arm2, Arm2Params};
use skillmem_robots::robot::arm2::Arm2Robot;
use skillmem_robots::robot::shapes::ShapeFamily;
use std::hint::black_box;

fn arm2(c: &mut Criterion) {
    let mut arm = Arm2::new(Arm2Params::with_load(1.0));
    arm.rest_at([0.3, 1.2]);
    c.bench_function("arm2_physics_step_rk4_1ms", |b| {
        b.iter(|| arm.rk4_step(black_box([3.0, -1.0])))
    });
    let robot = Arm2Robot::default();
    let reference = robot
        .reference_of_shape(ShapeFamily::shape_of_index(50))
        .expect("reachable shape");
    let zero = robot.zero_ffwd();
    c.bench_function("arm2_rollout_4s_pid", |b| {
        b.iter(|| robot.execute_reference(black_box(&reference), 1.0, black_box(&zero)))
    });
}

criterion_group!(benches, arm2);
criterion_main!(benches);
