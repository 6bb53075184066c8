//! Property tests of the kinematics: the analytic Jacobian `J[:, i] =
//! zᵢ × (p − oᵢ)` against central finite differences of `forward`,
//! `(p(q + h eᵢ) − p(q − h eᵢ)) / 2h` with `h = 10⁻⁶ rad` (truncation error
//! ~h²·|p'''| ≈ 10⁻¹³ m/rad, rounding ~ε·|p|/h ≈ 10⁻¹⁰ m/rad), at random
//! joint configurations spanning ±π on every joint (units m, rad).

use proptest::prelude::*;
use skillmem_robots::plant::affetto::chain::{Chain, NJ};

fn any_q() -> impl Strategy<Value = [f64; NJ]> {
    proptest::array::uniform6(-3.2f64..3.2)
}

proptest! {
    #[test]
    fn jacobian_matches_central_differences(q in any_q()) {
        let chain = Chain::default();
        let j = chain.jacobian(&q);
        let h = 1e-6;
        for i in 0..NJ {
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let fd = (chain.forward(&qp) - chain.forward(&qm)) / (2.0 * h);
            let err = (fd - j.column(i)).norm();
            prop_assert!(err < 1e-6, "joint {}: err {} (fd {:?}, J {:?})", i, err, fd, j.column(i));
        }
    }

    #[test]
    fn forward_and_jacobian_agree_with_separate_calls(q in any_q()) {
        let chain = Chain::default();
        let (p, j) = chain.forward_and_jacobian(&q);
        prop_assert!((p - chain.forward(&q)).norm() < 1e-15);
        prop_assert!((j - chain.jacobian(&q)).norm() < 1e-15);
    }

    #[test]
    fn hand_stays_within_reach(q in any_q()) {
        // |p − o₂| ≤ 0.16 + 0.14 + |(0.03, 0, −0.07)| for any q: the links
        // after the shoulder cannot stretch.
        let chain = Chain::default();
        let f = chain.frames(&q);
        let reach = 0.16 + 0.14 + (0.03f64.powi(2) + 0.07f64.powi(2)).sqrt();
        prop_assert!((f.hand - f.origin[1]).norm() <= reach + 1e-12);
        prop_assert!((f.origin[1] - f.origin[0]).norm() - 0.08 < 1e-14);
    }
}
