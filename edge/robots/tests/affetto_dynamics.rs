//! Tests of the dynamics against independent formulations.
//!
//! * CRBA vs RNEA: `M(q) q̈ + h(q, q̇) = RNEA(q, q̇, q̈)` and
//!   `M(q) eᵢ = RNEA(q, 0, eᵢ) − g(q)` (N·m).
//! * Energy (J): `T = ½ q̇ᵀ M q̇` (link-velocity formula vs CRBA),
//!   `g(q) = ∂V/∂q` (finite differences), and the velocity terms against the
//!   Christoffel form `C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q` with `Ṁ = ∂M/∂q · q̇`
//!   by central differences of `M`.
//! * Integration (RK4, Δt = 0.5 ms): with τ = 0 and no damping the total
//!   energy `T + V` is conserved to < 10⁻⁶ relative for 2 s; with a
//!   constant torque `E(t) − E(0) = τᵀ (q(t) − q(0))` (work–energy).
//! * Statics: `τ = g(q)` gives `q̈ = 0`.

use nalgebra::{Matrix6, Vector6};
use proptest::prelude::*;
use skillmem_robots::plant::affetto::chain::{Chain, NJ};

type State = ([f64; NJ], [f64; NJ]);

fn any_q() -> impl Strategy<Value = [f64; NJ]> {
    proptest::array::uniform6(-3.2f64..3.2)
}

fn any_qd() -> impl Strategy<Value = [f64; NJ]> {
    proptest::array::uniform6(-3.0f64..3.0)
}

fn v6(a: &[f64; NJ]) -> Vector6<f64> {
    Vector6::from_column_slice(a)
}

fn max_abs_diff(a: &[f64; NJ], b: &[f64; NJ]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn axpy(x: &[f64; NJ], a: f64, y: &[f64; NJ]) -> [f64; NJ] {
    let mut out = *x;
    for i in 0..NJ {
        out[i] += a * y[i];
    }
    out
}

/// One classical RK4 step of `q̇ = v, v̇ = acc(q, v)`.
fn rk4_with(acc: &impl Fn(&[f64; NJ], &[f64; NJ]) -> [f64; NJ], (q, v): State, h: f64) -> State {
    let f = |q: &[f64; NJ], v: &[f64; NJ]| (*v, acc(q, v));
    let (k1q, k1v) = f(&q, &v);
    let (k2q, k2v) = f(&axpy(&q, h / 2.0, &k1q), &axpy(&v, h / 2.0, &k1v));
    let (k3q, k3v) = f(&axpy(&q, h / 2.0, &k2q), &axpy(&v, h / 2.0, &k2v));
    let (k4q, k4v) = f(&axpy(&q, h, &k3q), &axpy(&v, h, &k3v));
    let mut qn = q;
    let mut vn = v;
    for i in 0..NJ {
        qn[i] += h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
        vn[i] += h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
    (qn, vn)
}

/// One RK4 step of the arm under constant torque `tau`.
fn rk4(chain: &Chain, state: State, tau: &[f64; NJ], h: f64) -> State {
    rk4_with(
        &|q: &[f64; NJ], v: &[f64; NJ]| chain.accelerations(q, v, tau),
        state,
        h,
    )
}

struct RunStats {
    max_drift_j: f64,
    scale_j: f64,
    kinetic_range_j: f64,
    work_error_j: f64,
}

/// Integrates for `steps` RK4 steps of `h` s under constant `tau` and
/// tracks `E(t) − E(0) − τᵀ(q(t) − q(0))`, which is zero for exact dynamics.
fn run(chain: &Chain, start: State, tau: &[f64; NJ], h: f64, steps: usize) -> RunStats {
    let e0 = chain.energy(&start.0, &start.1);
    let mut state = start;
    let mut max_drift: f64 = 0.0;
    let mut ke_min = e0.kinetic_j;
    let mut ke_max = e0.kinetic_j;
    let mut scale = e0.total_j().abs();
    for _ in 0..steps {
        state = rk4(chain, state, tau, h);
        let e = chain.energy(&state.0, &state.1);
        let work: f64 = (0..NJ).map(|i| tau[i] * (state.0[i] - start.0[i])).sum();
        max_drift = max_drift.max((e.total_j() - e0.total_j() - work).abs());
        ke_min = ke_min.min(e.kinetic_j);
        ke_max = ke_max.max(e.kinetic_j);
        scale = scale.max(e.kinetic_j).max(e.potential_j.abs());
    }
    let e = chain.energy(&state.0, &state.1);
    let work: f64 = (0..NJ).map(|i| tau[i] * (state.0[i] - start.0[i])).sum();
    RunStats {
        max_drift_j: max_drift,
        scale_j: scale,
        kinetic_range_j: ke_max - ke_min,
        work_error_j: (e.total_j() - e0.total_j() - work).abs(),
    }
}

proptest! {
    #[test]
    fn crba_plus_bias_equals_rnea(q in any_q(), qd in any_qd(), qdd in proptest::array::uniform6(-20.0f64..20.0)) {
        let chain = Chain::default();
        let m = chain.mass_matrix(&q);
        let h = chain.bias_forces(&q, &qd);
        let lhs = m * v6(&qdd) + v6(&h);
        let rhs = chain.inverse_dynamics(&q, &qd, &qdd);
        for i in 0..NJ {
            prop_assert!((lhs[i] - rhs[i]).abs() < 1e-12 * (1.0 + rhs[i].abs()), "{} {} {}", i, lhs[i], rhs[i]);
        }
    }

    #[test]
    fn mass_matrix_columns_are_unit_acceleration_torques(q in any_q()) {
        let chain = Chain::default();
        let m = chain.mass_matrix(&q);
        let g = chain.gravity(&q);
        prop_assert!((m - m.transpose()).amax() < 1e-16);
        for i in 0..NJ {
            let mut e = [0.0; NJ];
            e[i] = 1.0;
            let tau = chain.inverse_dynamics(&q, &[0.0; NJ], &e);
            for j in 0..NJ {
                prop_assert!((m[(j, i)] - (tau[j] - g[j])).abs() < 1e-14);
            }
        }
        prop_assert!(m.symmetric_eigenvalues().min() > 0.0);
    }

    #[test]
    fn kinetic_energy_is_quadratic_form_of_mass_matrix(q in any_q(), qd in any_qd()) {
        let chain = Chain::default();
        let t = chain.energy(&q, &qd).kinetic_j;
        let v = v6(&qd);
        let t_m = 0.5 * v.dot(&(chain.mass_matrix(&q) * v));
        prop_assert!((t - t_m).abs() < 1e-13 * (1.0 + t), "{} vs {}", t, t_m);
    }

    #[test]
    fn gravity_is_gradient_of_potential(q in any_q()) {
        let chain = Chain::default();
        let g = chain.gravity(&q);
        let h = 1e-6;
        for i in 0..NJ {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let dv = (chain.energy(&qp, &[0.0; NJ]).potential_j
                - chain.energy(&qm, &[0.0; NJ]).potential_j) / (2.0 * h);
            prop_assert!((dv - g[i]).abs() < 1e-8, "joint {}: {} vs {}", i, dv, g[i]);
        }
    }

    #[test]
    fn velocity_terms_match_christoffel_form(q in any_q(), qd in any_qd()) {
        // C(q, q̇) q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, both parts by central
        // differences of the CRBA mass matrix.
        let chain = Chain::default();
        let eps = 1e-6;
        let v = v6(&qd);
        let m_dot: Matrix6<f64> = (chain.mass_matrix(&axpy(&q, eps, &qd))
            - chain.mass_matrix(&axpy(&q, -eps, &qd))) / (2.0 * eps);
        let mut grad = Vector6::zeros();
        for i in 0..NJ {
            let mut qp = q;
            let mut qm = q;
            qp[i] += eps;
            qm[i] -= eps;
            let tp = v.dot(&(chain.mass_matrix(&qp) * v));
            let tm = v.dot(&(chain.mass_matrix(&qm) * v));
            grad[i] = (tp - tm) / (2.0 * eps);
        }
        let expected = m_dot * v - grad * 0.5;
        let h = chain.bias_forces(&q, &qd);
        let g = chain.gravity(&q);
        for i in 0..NJ {
            let c = h[i] - g[i];
            prop_assert!((c - expected[i]).abs() < 1e-7, "joint {}: {} vs {}", i, c, expected[i]);
        }
        // Passivity: q̇ᵀ (½ Ṁ − C) q̇ = 0.
        let cq: f64 = (0..NJ).map(|i| qd[i] * (h[i] - g[i])).sum();
        prop_assert!((cq - 0.5 * v.dot(&(m_dot * v))).abs() < 1e-7);
    }

    #[test]
    fn accelerations_invert_inverse_dynamics(q in any_q(), qd in any_qd(), qdd in proptest::array::uniform6(-20.0f64..20.0)) {
        let chain = Chain::default();
        let tau = chain.inverse_dynamics(&q, &qd, &qdd);
        let back = chain.accelerations(&q, &qd, &tau);
        prop_assert!(max_abs_diff(&back, &qdd) < 1e-9, "{:?} vs {:?}", back, qdd);
    }

    #[test]
    fn gravity_compensation_holds_the_arm_still(q in any_q()) {
        let chain = Chain::default();
        let qdd = chain.accelerations(&q, &[0.0; NJ], &chain.gravity(&q));
        prop_assert!(qdd.iter().all(|a| a.abs() < 1e-10), "{:?}", qdd);
        // ... and without compensation the arm does accelerate.
        let free = chain.accelerations(&q, &[0.0; NJ], &[0.0; NJ]);
        let g = chain.gravity(&q);
        if g.iter().any(|t| t.abs() > 1e-3) {
            prop_assert!(free.iter().any(|a| a.abs() > 1e-3));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]

    #[test]
    fn free_motion_conserves_energy(q in any_q(), qd in proptest::array::uniform6(-2.0f64..2.0)) {
        let chain = Chain::default();
        let s = run(&chain, (q, qd), &[0.0; NJ], 5e-4, 4000);
        // The motion exchanges a substantial amount of energy between T and V,
        // so a wrong velocity or gravity term could not hide below the bound.
        prop_assert!(s.kinetic_range_j > 1e-2, "kinetic range {}", s.kinetic_range_j);
        prop_assert!(s.max_drift_j < 1e-6 * s.scale_j, "drift {} J, scale {} J", s.max_drift_j, s.scale_j);
    }

    #[test]
    fn constant_torque_work_equals_energy_change(
        q in any_q(),
        qd in proptest::array::uniform6(-1.0f64..1.0),
        tau in proptest::array::uniform6(-0.3f64..0.3),
    ) {
        let chain = Chain::default();
        let s = run(&chain, (q, qd), &tau, 5e-4, 2000);
        prop_assert!(s.work_error_j < 1e-6 * s.scale_j, "error {} J, scale {} J", s.work_error_j, s.scale_j);
        prop_assert!(s.max_drift_j < 1e-6 * s.scale_j, "max error {} J", s.max_drift_j);
    }
}

#[test]
fn conservation_check_detects_missing_velocity_terms() {
    // The energy test has teeth: dynamics without the Coriolis/centrifugal
    // part, q̈ = M⁻¹ (τ − g), drift far above the 10⁻⁶ bound.
    let chain = Chain::default();
    let wrong = |q: &[f64; NJ], _v: &[f64; NJ]| {
        let rhs = -v6(&chain.gravity(q));
        let x = chain
            .mass_matrix(q)
            .cholesky()
            .map(|c| c.solve(&rhs))
            .unwrap_or_else(Vector6::zeros);
        let out: [f64; NJ] = x.into();
        out
    };
    let start = (
        [0.3, 0.4, 0.5, 0.2, 1.0, 0.1],
        [1.5, -1.0, 2.0, 1.0, -1.5, 2.0],
    );
    let e0 = chain.energy(&start.0, &start.1).total_j();
    let mut state = start;
    let mut max_drift: f64 = 0.0;
    for _ in 0..4000 {
        state = rk4_with(&wrong, state, 5e-4);
        let e = chain.energy(&state.0, &state.1).total_j();
        max_drift = max_drift.max((e - e0).abs());
    }
    assert!(max_drift > 1e-3 * e0.abs(), "drift {max_drift} J");
    // The correct dynamics from the same state conserve energy.
    let s = run(&chain, start, &[0.0; NJ], 5e-4, 4000);
    assert!(s.max_drift_j < 1e-6 * s.scale_j, "drift {}", s.max_drift_j);
}

#[test]
fn gravity_torque_holds_the_arm_for_two_seconds() {
    let chain = Chain::default();
    let q0 = [0.3, 0.4, 0.5, 0.2, 1.0, 0.1];
    let mut state = (q0, [0.0; NJ]);
    for _ in 0..4000 {
        let tau = chain.gravity(&state.0);
        state = rk4(&chain, state, &tau, 5e-4);
    }
    assert!(max_abs_diff(&state.0, &q0) < 1e-9, "{:?}", state.0);
    // Without the holding torque the arm falls away from q0.
    let mut state = (q0, [0.0; NJ]);
    for _ in 0..1000 {
        state = rk4(&chain, state, &[0.0; NJ], 5e-4);
    }
    assert!(max_abs_diff(&state.0, &q0) > 0.05, "{:?}", state.0);
}
