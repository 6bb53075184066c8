//! The closed-form arm2 dynamics against an independent rigid-body model.
//!
//! The reference builds the mass matrix from the geometric Jacobians of the
//! five bodies (hub 1, link 1, hub 2, link 2, load) of the chain
//! `a1 → hub1 → p1 → link1 → a2 → hub2 → p2 → link2 → load`,
//! `M = Σ_b m_b J_vᵀ J_v + I_b J_ωᵀ J_ω`, the Coriolis forces from the
//! derivatives of M (`c = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q`, central differences), and
//! gravity from `Σ J_vᵀ (0, −m g)`; it shares nothing with the closed form
//! but the parameters. Both are integrated by RK4 at 1 ms with the same
//! torques for 1 s.

use nalgebra::{Matrix4, Vector4};
use skillmem_robots::plant::arm2::{Arm2, Arm2Params};
use skillmem_robots::simulate::{replay, TorqueSeries};

struct Body {
    mass: f64,
    inertia: f64,
    /// Joints (0..4) that move it.
    joints: usize,
    /// Position as a function of q.
    position: fn(&Arm2Params, &[f64; 4]) -> [f64; 2],
}

fn joint_origin(p: &Arm2Params, q: &[f64; 4], i: usize) -> [f64; 2] {
    if i < 2 {
        [0.0, 0.0]
    } else {
        let l1 = p.dof[0].link_length_m;
        [l1 * (q[0] + q[1]).cos(), l1 * (q[0] + q[1]).sin()]
    }
}

fn bodies(p: &Arm2Params) -> Vec<Body> {
    let [d1, d2] = p.dof;
    vec![
        Body {
            mass: d1.hub_mass_kg,
            inertia: d1.hub_inertia_kgm2,
            joints: 1,
            position: |_, _| [0.0, 0.0],
        },
        Body {
            mass: d1.link_mass_kg,
            inertia: d1.link_mass_kg * d1.link_length_m.powi(2) / 12.0,
            joints: 2,
            position: |p, q| {
                let a = q[0] + q[1];
                let c = p.dof[0].link_length_m / 2.0;
                [c * a.cos(), c * a.sin()]
            },
        },
        Body {
            mass: d2.hub_mass_kg,
            inertia: d2.hub_inertia_kgm2,
            joints: 3,
            position: |p, q| joint_origin(p, q, 2),
        },
        Body {
            mass: d2.link_mass_kg,
            inertia: d2.link_mass_kg * d2.link_length_m.powi(2) / 12.0,
            joints: 4,
            position: |p, q| {
                let e = joint_origin(p, q, 2);
                let a = q.iter().sum::<f64>();
                let c = p.dof[1].link_length_m / 2.0;
                [e[0] + c * a.cos(), e[1] + c * a.sin()]
            },
        },
        Body {
            mass: p.load_kg,
            inertia: 0.0,
            joints: 4,
            position: |p, q| {
                let e = joint_origin(p, q, 2);
                let a = q.iter().sum::<f64>();
                let l = p.dof[1].link_length_m;
                [e[0] + l * a.cos(), e[1] + l * a.sin()]
            },
        },
    ]
}

fn mass_matrix(p: &Arm2Params, q: &[f64; 4]) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    for b in bodies(p) {
        let pos = (b.position)(p, q);
        let mut jv = [[0.0; 4]; 2];
        let mut jw = [0.0; 4];
        for i in 0..b.joints {
            let o = joint_origin(p, q, i);
            // ẑ × (p − o) = (−(y − y₀), x − x₀)
            jv[0][i] = -(pos[1] - o[1]);
            jv[1][i] = pos[0] - o[0];
            jw[i] = 1.0;
        }
        for r in 0..4 {
            for c in 0..4 {
                m[(r, c)] += b.mass * (jv[0][r] * jv[0][c] + jv[1][r] * jv[1][c])
                    + b.inertia * jw[r] * jw[c];
            }
        }
    }
    m
}

fn accelerations(p: &Arm2Params, q: &[f64; 4], qd: &[f64; 4], tau: [f64; 2]) -> [f64; 4] {
    let h = 1e-6;
    let v = Vector4::from_column_slice(qd);
    let mut mdot = Matrix4::zeros();
    let mut dke = Vector4::zeros();
    for k in 0..4 {
        let (mut qp, mut qm) = (*q, *q);
        qp[k] += h;
        qm[k] -= h;
        let dm = (mass_matrix(p, &qp) - mass_matrix(p, &qm)) / (2.0 * h);
        mdot += dm * qd[k];
        dke[k] = 0.5 * (v.transpose() * dm * v)[(0, 0)];
    }
    let coriolis = mdot * v - dke;
    let mut gravity = Vector4::zeros();
    for b in bodies(p) {
        let pos = (b.position)(p, q);
        for i in 0..b.joints {
            let o = joint_origin(p, q, i);
            gravity[i] += (pos[0] - o[0]) * (-b.mass * p.gravity_mps2);
        }
    }
    let [d1, d2] = p.dof;
    let applied = Vector4::new(
        tau[0],
        -d1.stiffness_nm_per_rad * q[1] - d1.damping_nms_per_rad * qd[1],
        tau[1],
        -d2.stiffness_nm_per_rad * q[3] - d2.damping_nms_per_rad * qd[3],
    );
    let a = mass_matrix(p, q)
        .lu()
        .solve(&(applied + gravity - coriolis))
        .expect("M is invertible");
    [a[0], a[1], a[2], a[3]]
}

fn reference_rk4(p: &Arm2Params, q: &mut [f64; 4], qd: &mut [f64; 4], tau: [f64; 2]) {
    let h = p.step_s;
    let f = |q: &[f64; 4], v: &[f64; 4]| accelerations(p, q, v, tau);
    let add = |x: &[f64; 4], d: &[f64; 4], s: f64| {
        [
            x[0] + s * d[0],
            x[1] + s * d[1],
            x[2] + s * d[2],
            x[3] + s * d[3],
        ]
    };
    let a1 = f(q, qd);
    let (q2, v2) = (add(q, qd, h / 2.0), add(qd, &a1, h / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (add(q, &v2, h / 2.0), add(qd, &a2, h / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (add(q, &v3, h), add(qd, &a3, h));
    let a4 = f(&q4, &v4);
    for i in 0..4 {
        q[i] += h / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        qd[i] += h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
    }
}

fn torques(i: usize) -> [f64; 2] {
    let t = i as f64 * 1e-3;
    [12.0 * (3.0 * t).sin() + 8.0, -4.0 * (5.0 * t).cos() + 2.0]
}

#[test]
fn closed_form_matches_an_independent_jacobian_model_over_one_second() {
    for load in [0.0, 1.0, 2.0] {
        let p = Arm2Params::with_load(load);
        let mut arm = Arm2::new(p);
        let (mut q, mut qd) = ([0.0; 4], [0.0; 4]);
        let mut worst: f64 = 0.0;
        for i in 0..1000 {
            arm.rk4_step(torques(i));
            reference_rk4(&p, &mut q, &mut qd, torques(i));
            for (a, b) in arm.positions().iter().zip(&q) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 1e-8, "load {load} kg: max deviation {worst:e} rad");
    }
}

#[test]
fn simulate_replay_is_the_same_integration() {
    let p = Arm2Params::with_load(0.7);
    let series = TorqueSeries {
        t: (0..1000).map(|i| i as f64 * 1e-3).collect(),
        tau: (0..1000).map(torques).collect(),
    };
    let states = replay(p, &series);
    let (mut q, mut qd) = ([0.0; 4], [0.0; 4]);
    for (i, (t, s)) in states.iter().enumerate() {
        reference_rk4(&p, &mut q, &mut qd, torques(i));
        assert!((t - (i + 1) as f64 * 1e-3).abs() < 1e-12);
        for (a, b) in s.iter().zip(&q) {
            assert!((a - b).abs() < 1e-8, "row {i}: {a} vs {b}");
        }
    }
}
