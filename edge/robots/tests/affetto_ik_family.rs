//! IK over the whole hand-path family: 101 shapes `s = 0, 0.01, …, 1`,
//! shortest motion `T = 1.6 s`, sampled at 100 Hz (Δt = 0.01 s, 261 samples).
//!
//! For every trajectory: every sample's hand position within 1 mm of its
//! path target, every joint within its limits, per-sample joint change
//! below 0.05 rad, first and last samples equal within 10⁻³ rad (closed
//! path), no spikes in the second difference (a branch switch would show as
//! one), and neighbouring shapes give neighbouring joint paths. Units: m, rad.

use skillmem_robots::plant::affetto::chain::NJ;
use skillmem_robots::robot::affetto::path::Planner;

const DT: f64 = 0.01;
const T_MIN: f64 = 1.6;

fn max_abs(a: &[f64; NJ], b: &[f64; NJ]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn whole_family_is_tracked_continuously_within_limits() {
    let planner = Planner::default();
    let chain = planner.ik().chain();
    let mut previous: Option<Vec<[f64; NJ]>> = None;
    let mut worst_residual: f64 = 0.0;
    let mut worst_step: f64 = 0.0;
    let mut worst_second: f64 = 0.0;
    let mut worst_shape_gap: f64 = 0.0;
    for k in 0..=100 {
        let s = k as f64 / 100.0;
        let traj = planner
            .joint_trajectory(s, T_MIN, DT)
            .unwrap_or_else(|e| panic!("s = {s}: {e}"));
        let targets = planner
            .hand_trajectory(s, T_MIN, DT)
            .unwrap_or_else(|e| panic!("s = {s}: {e}"));
        assert_eq!(traj.len(), 261);
        assert_eq!(traj.len(), targets.len());
        for (n, (q, target)) in traj.iter().zip(&targets).enumerate() {
            let residual = (chain.forward(q) - target).norm();
            assert!(
                residual < 1e-3,
                "s = {s}, sample {n}: residual {residual} m"
            );
            worst_residual = worst_residual.max(residual);
            assert!(chain.within_limits(q, 0.0), "s = {s}, sample {n}: {q:?}");
        }
        for n in 1..traj.len() {
            let step = max_abs(&traj[n], &traj[n - 1]);
            assert!(step < 0.05, "s = {s}, sample {n}: step {step} rad");
            worst_step = worst_step.max(step);
        }
        for n in 1..traj.len() - 1 {
            let second = (0..NJ)
                .map(|i| (traj[n + 1][i] - 2.0 * traj[n][i] + traj[n - 1][i]).abs())
                .fold(0.0, f64::max);
            assert!(
                second < 1e-2,
                "s = {s}, sample {n}: second difference {second} rad"
            );
            worst_second = worst_second.max(second);
        }
        let (first, last) = (traj[0], traj[traj.len() - 1]);
        let closure = max_abs(&first, &last);
        assert!(closure < 1e-3, "s = {s}: closure {closure} rad");
        // The rest phases hold still.
        assert!(max_abs(&traj[0], &traj[49]) < 1e-9);
        assert!(max_abs(&traj[211], &traj[260]) < 1e-9);
        if let Some(prev) = &previous {
            let gap = prev
                .iter()
                .zip(&traj)
                .map(|(a, b)| max_abs(a, b))
                .fold(0.0, f64::max);
            assert!(
                gap < 0.02,
                "shapes {} and {s}: joint paths differ by {gap} rad",
                s - 0.01
            );
            worst_shape_gap = worst_shape_gap.max(gap);
        }
        previous = Some(traj);
    }
    eprintln!(
        "family: max residual {worst_residual:.2e} m, max step {worst_step:.4} rad, \
         max second difference {worst_second:.2e} rad, max shape gap {worst_shape_gap:.4} rad"
    );
}

#[test]
fn first_sample_is_the_converged_solution_from_rest() {
    let planner = Planner::default();
    let ik = planner.ik();
    let rest = ik.chain().params().rest_pose_rad;
    let sol = ik.solve_detailed(&planner.path().center(), &rest);
    assert!(sol.converged);
    let traj = planner.joint_trajectory(0.4, T_MIN, DT).expect("reachable");
    assert!(max_abs(&traj[0], &sol.q) < 1e-12);
    // The elbow stays bent along the path.
    assert!(traj.iter().all(|q| q[4] > 0.8), "elbow straightened");
}

#[test]
fn joint_path_depends_on_duration_only_through_timing() {
    // Doubling T and Δt samples the same σ values during the motion.
    let planner = Planner::default();
    let a = planner.joint_trajectory(0.5, 1.6, 0.01).expect("reachable");
    let b = planner.joint_trajectory(0.5, 3.2, 0.02).expect("reachable");
    // Motion starts at t = 0.5 s: index 50 in `a`, 25 in `b`; 161 samples each.
    for j in 0..=160 {
        let d = max_abs(&a[50 + j], &b[25 + j]);
        assert!(d < 1e-7, "sample {j}: {d} rad");
    }
}

#[test]
fn longest_duration_closes_and_tracks() {
    let planner = Planner::default();
    let chain = planner.ik().chain();
    let traj = planner.joint_trajectory(1.0, 26.6, DT).expect("reachable");
    let targets = planner.hand_trajectory(1.0, 26.6, DT).expect("valid");
    assert_eq!(traj.len(), 2761);
    for (q, p) in traj.iter().zip(&targets) {
        assert!((chain.forward(q) - p).norm() < 1e-3);
    }
    assert!(max_abs(&traj[0], &traj[2760]) < 1e-3);
    let short = planner.joint_trajectory(1.0, T_MIN, DT).expect("reachable");
    assert!(max_abs(&traj[0], &short[0]) < 1e-12);
}
