//! Zero-phase Gaussian smoothing of the ILC error (paper §II-B).
//!
//! `ē(t) = Σ_{k=−W/2}^{W/2} g_k e(t + k) / Σ g_k`, `g_k = exp(−k² / (2σ²))`,
//! `σ = W / 5` for a window of W control steps. The kernel is symmetric, so
//! the filter has no phase lag. Samples before the start are padded with the
//! first value and samples past the end with the last value.
//!
//! Paper: W = 100 for the 2-DOF arm, 20 for Affetto; on the arm2 prototype
//! W = 10–25 worked best (W = 100 left 0.15–0.6 of the error).

/// A Gaussian smoothing kernel for a window of `window` samples.
#[derive(Clone, Debug)]
pub struct GaussianFilter {
    taps: Vec<f64>,
    half: usize,
}

impl GaussianFilter {
    /// The kernel for a window of `window` samples (0 or 1: identity).
    #[must_use]
    pub fn new(window: usize) -> Self {
        let half = window / 2;
        if half == 0 {
            return Self {
                taps: vec![1.0],
                half: 0,
            };
        }
        let sigma = window as f64 / 5.0;
        let mut taps: Vec<f64> = (0..=2 * half)
            .map(|i| {
                let k = i as f64 - half as f64;
                (-k * k / (2.0 * sigma * sigma)).exp()
            })
            .collect();
        let sum: f64 = taps.iter().sum();
        taps.iter_mut().for_each(|t| *t /= sum);
        Self { taps, half }
    }

    /// Smooths `input` into `out` (same length).
    ///
    /// The interior is computed one tap at a time as a contiguous
    /// `out += g_k · input[k..]` (which vectorises); the `half` samples at
    /// each end, where the padding applies, one sample at a time.
    pub fn apply(&self, input: &[f64], out: &mut [f64]) {
        let n = input.len();
        if n == 0 {
            return;
        }
        let h = self.half;
        let edge = |t: usize| -> f64 {
            self.taps
                .iter()
                .enumerate()
                .map(|(i, g)| g * input[(t + i).saturating_sub(h).min(n - 1)])
                .sum()
        };
        if n <= 2 * h {
            for (t, o) in out.iter_mut().enumerate() {
                *o = edge(t);
            }
            return;
        }
        let interior = &mut out[h..n - h];
        interior.fill(0.0);
        for (k, g) in self.taps.iter().enumerate() {
            for (o, x) in interior.iter_mut().zip(&input[k..k + n - 2 * h]) {
                *o += g * x;
            }
        }
        for t in (0..h).chain(n - h..n) {
            out[t] = edge(t);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_constants_and_ramps_and_has_no_lag() {
        let f = GaussianFilter::new(20);
        let c = vec![3.0; 50];
        let mut out = vec![0.0; 50];
        f.apply(&c, &mut out);
        assert!(out.iter().all(|v| (v - 3.0).abs() < 1e-12));
        // A ramp is unchanged away from the ends (symmetric kernel, zero phase).
        let ramp: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let mut out = vec![0.0; 100];
        f.apply(&ramp, &mut out);
        for i in 10..90 {
            assert!((out[i] - ramp[i]).abs() < 1e-9, "{} vs {}", out[i], ramp[i]);
        }
        // A pulse spreads symmetrically around where it was.
        let mut pulse = vec![0.0; 61];
        pulse[30] = 1.0;
        let mut out = vec![0.0; 61];
        f.apply(&pulse, &mut out);
        for k in 1..10 {
            assert!((out[30 - k] - out[30 + k]).abs() < 1e-15);
        }
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn equals_the_direct_convolution_with_padding() {
        for (window, n) in [(20, 300), (15, 40), (10, 9), (4, 3)] {
            let f = GaussianFilter::new(window);
            let x: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
            let mut out = vec![0.0; n];
            f.apply(&x, &mut out);
            let h = window as isize / 2;
            for t in 0..n as isize {
                let direct: f64 = (-h..=h)
                    .map(|k| {
                        f.taps[(k + h) as usize] * x[(t + k).clamp(0, n as isize - 1) as usize]
                    })
                    .sum();
                assert!(
                    (out[t as usize] - direct).abs() < 1e-12,
                    "window {window}, n {n}, t {t}"
                );
            }
        }
    }

    #[test]
    fn pads_the_ends_with_the_end_values() {
        let f = GaussianFilter::new(10);
        let mut x = vec![1.0; 30];
        x[29] = 5.0;
        let mut out = vec![0.0; 30];
        f.apply(&x, &mut out);
        // The padded tail repeats 5, so the last sample stays above the mean of 1 and 5.
        assert!(out[29] > 3.0 && out[29] < 5.0, "{}", out[29]);
    }
}
