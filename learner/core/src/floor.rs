//! The converged MSE a task can expect: what ILC reached on its neighbours.
//!
//! Every consolidated sample leaves its task's memory input `τ̂` (the scaled
//! task, `TaskSpace::scale`) and the best MSE its ILC reached. For a new
//! task the expected floor is the smallest best MSE among the [`NEIGHBOURS`]
//! samples nearest in τ̂ (Euclidean):
//!
//! ```text
//! floor(τ) = min { best_mse_i : i among the K nearest τ̂_i to τ̂ },   K = 3
//! ```
//!
//! The minimum, not the median: a sample whose ILC stopped at the floor rule
//! of [`crate::stop`] lies up to the margin above its neighbours' floor, and
//! a median would let that margin ratchet the estimate upwards task by task.
//! `None` until K samples exist. The stop rule uses it to stop a task whose
//! best MSE is already within a margin of what its neighbours reached
//! (`StopRule::floor_margin`).

use serde::{Deserialize, Serialize};

/// Samples the floor is the minimum over.
pub const NEIGHBOURS: usize = 3;

/// The consolidated samples' inputs and best MSEs.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FloorHistory {
    samples: Vec<(Vec<f64>, f64)>,
}

impl FloorHistory {
    /// Records a consolidated sample: its scaled task and best MSE.
    pub fn record(&mut self, input: Vec<f64>, best_mse: f64) {
        if best_mse.is_finite() && best_mse >= 0.0 {
            self.samples.push((input, best_mse));
        }
    }

    /// Samples recorded.
    #[must_use]
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True before the first sample.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The expected floor at `input` (module doc), `None` with fewer than
    /// [`NEIGHBOURS`] samples.
    #[must_use]
    pub fn estimate(&self, input: &[f64]) -> Option<f64> {
        if self.samples.len() < NEIGHBOURS {
            return None;
        }
        let mut near: Vec<(f64, f64)> = self
            .samples
            .iter()
            .map(|(x, m)| {
                let d: f64 = x.iter().zip(input).map(|(a, b)| (a - b).powi(2)).sum();
                (d, *m)
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        near.iter()
            .take(NEIGHBOURS)
            .map(|n| n.1)
            .min_by(f64::total_cmp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_is_the_least_best_mse_of_the_three_nearest() {
        let mut h = FloorHistory::default();
        assert_eq!(h.estimate(&[0.0]), None);
        for (x, m) in [
            (-1.0, 5.0),
            (-0.9, 4.0),
            (0.0, 2.0),
            (0.1, 3.0),
            (0.2, 1.5),
            (1.0, 0.1),
        ] {
            h.record(vec![x], m);
        }
        h.record(vec![0.05], f64::NAN);
        assert_eq!(h.len(), 6);
        // Nearest to 0.05: 0.0 (2.0), 0.1 (3.0), 0.2 (1.5) → 1.5; far ones do not count.
        assert_eq!(h.estimate(&[0.05]), Some(1.5));
        assert_eq!(h.estimate(&[-1.0]), Some(2.0));
        assert_eq!(h.estimate(&[1.0]), Some(0.1));
    }
}
