//! How much of "the best of k rollouts" is luck: the replay distribution of
//! one θ and the minima of draws from it.
//!
//! On a plant whose rollouts do not repeat, the MSE of a rollout of a fixed
//! θ is a random variable `M`. `experiment ilc --replay N` plays ILC's best θ
//! N more times: `x_1 … x_N`, sorted `x_(1) ≤ … ≤ x_(N)`. With `k` draws
//! (with replacement) from that empirical distribution, the least of them,
//! `B_k`, has
//!
//! ```text
//! P(B_k ≥ x_(i))  = ((N − i + 1) / N)^k
//! E[B_k]          = Σ_i x_(i) · [((N − i + 1)/N)^k − ((N − i)/N)^k]
//! P(B_k ≤ c·B_m)  = Σ_j P(B_m = x_(j)) · (1 − (#{x > c·x_(j)} / N)^k)      (B_k, B_m independent)
//! ```
//!
//! An ILC that had converged on its very first rollout would still show
//! "the best of rollouts 1–10 / the best of all 50" distributed as
//! `B_10 / B_50`: `E[B_10] / E[B_50]` and `P(B_10 ≤ 1.25 · B_50)` bound what
//! issue 15's figure of ILC on the 1.6 s tasks can show on that plant,
//! whatever the law. On a plant that repeats (the smooth model, arm2) every
//! `x_i` is the same and the bound is 1.

/// `E[B_k]`: the expected least of `k` draws with replacement from
/// `samples` (module doc). NaN when `samples` is empty or `k` is 0.
#[must_use]
pub fn expected_best_of(samples: &[f64], k: usize) -> f64 {
    if samples.is_empty() || k == 0 {
        return f64::NAN;
    }
    let x = sorted(samples);
    let n = x.len() as f64;
    let k = i32::try_from(k).unwrap_or(i32::MAX);
    x.iter()
        .enumerate()
        .map(|(i, v)| {
            let i = i as f64;
            v * (((n - i) / n).powi(k) - ((n - i - 1.0) / n).powi(k))
        })
        .sum()
}

/// `P(B_k ≤ c · B_m)` for independent `B_k`, `B_m` (module doc). NaN when
/// `samples` is empty or `k` or `m` is 0.
#[must_use]
pub fn prob_best_within(samples: &[f64], k: usize, m: usize, c: f64) -> f64 {
    if samples.is_empty() || k == 0 || m == 0 {
        return f64::NAN;
    }
    let x = sorted(samples);
    let n = x.len() as f64;
    let (k, m) = (
        i32::try_from(k).unwrap_or(i32::MAX),
        i32::try_from(m).unwrap_or(i32::MAX),
    );
    x.iter()
        .enumerate()
        .map(|(j, &v)| {
            let j = j as f64;
            let p_m = ((n - j) / n).powi(m) - ((n - j - 1.0) / n).powi(m);
            let above = x.iter().filter(|&&y| y > c * v).count() as f64;
            p_m * (1.0 - (above / n).powi(k))
        })
        .sum()
}

fn sorted(samples: &[f64]) -> Vec<f64> {
    let mut x = samples.to_vec();
    x.sort_by(f64::total_cmp);
    x
}

/// Mean, median, least and largest of `samples` (NaN for none).
#[must_use]
pub fn summary(samples: &[f64]) -> [f64; 4] {
    if samples.is_empty() {
        return [f64::NAN; 4];
    }
    let x = sorted(samples);
    let n = x.len();
    let median = if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    };
    [x.iter().sum::<f64>() / n as f64, median, x[0], x[n - 1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// Every ordered tuple of `k` draws from `x`, as index vectors.
    fn tuples(n: usize, k: usize) -> Vec<Vec<usize>> {
        (0..n.pow(u32::try_from(k).unwrap()))
            .map(|mut code| {
                (0..k)
                    .map(|_| {
                        let i = code % n;
                        code /= n;
                        i
                    })
                    .collect()
            })
            .collect()
    }

    fn least(x: &[f64], t: &[usize]) -> f64 {
        t.iter().map(|&i| x[i]).fold(f64::INFINITY, f64::min)
    }

    proptest! {
        /// E[B_k] against the mean over every tuple of k draws.
        #[test]
        fn expected_best_matches_enumeration(
            x in prop::collection::vec(0.1f64..10.0, 1..5),
            k in 1usize..4,
        ) {
            let all = tuples(x.len(), k);
            let brute = all.iter().map(|t| least(&x, t)).sum::<f64>() / all.len() as f64;
            prop_assert!((expected_best_of(&x, k) - brute).abs() < 1e-9 * brute.max(1.0));
        }

        /// P(B_k ≤ c B_m) against counting every pair of tuples.
        #[test]
        fn prob_within_matches_enumeration(
            x in prop::collection::vec(0.1f64..10.0, 1..4),
            k in 1usize..3,
            m in 1usize..4,
            c in 0.8f64..2.0,
        ) {
            let (tk, tm) = (tuples(x.len(), k), tuples(x.len(), m));
            let hits = tk
                .iter()
                .flat_map(|a| tm.iter().map(move |b| (a, b)))
                .filter(|(a, b)| least(&x, a) <= c * least(&x, b))
                .count();
            let brute = hits as f64 / (tk.len() * tm.len()) as f64;
            prop_assert!((prob_best_within(&x, k, m, c) - brute).abs() < 1e-9);
        }
    }

    #[test]
    fn one_draw_is_the_mean_and_a_plant_that_repeats_has_no_luck() {
        let x = [3.0, 1.0, 2.0, 6.0];
        assert_relative_eq!(expected_best_of(&x, 1), 3.0, epsilon = 1e-12);
        let same = [2.5; 7];
        assert_relative_eq!(
            expected_best_of(&same, 10) / expected_best_of(&same, 50),
            1.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(prob_best_within(&same, 10, 50, 1.0), 1.0, epsilon = 1e-12);
        // More draws never raise the expected least.
        assert!(expected_best_of(&x, 50) < expected_best_of(&x, 10));
        assert_eq!(summary(&x), [3.0, 2.5, 1.0, 6.0]);
        assert!(expected_best_of(&[], 3).is_nan());
    }
}
