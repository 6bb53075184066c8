//! Seeds: the one derivation of a run's training tasks from its `--seed`,
//! shared by `train`, `demo` and every experiment, so that the same seed
//! draws the same tasks everywhere. (The memory's weight seed is
//! [`rep_seed`] in the experiments and `--seed` itself in a session, whose
//! memory directory keeps it in `meta.json`.)
//!
//! Repetition r of master seed s has the seed `s_r = splitmix64(s + r)`
//! ([`rep_seed`]); its training tasks come from ChaCha8 seeded with
//! `s_r ⊕ 0x5EED_7A5C` ([`task_order`]), drawn one after the other with the
//! skill's `sample`. A training session (`train`, `demo`) is repetition 0 of
//! its seed: `train --seed 11` learns the tasks fig7's first repetition of
//! `--seed 11` learns, in the same order.
//!
//! Neighbouring master seeds share repetitions: with R repetitions, seed s
//! runs the streams s, s + 1, …, s + R − 1, so seeds whose results are to
//! be independent lie R apart (with 3 repetitions: 11, 14, 17, …;
//! `docs/ilc.md`, "Held-out seeds that share no repetition").

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use skillmem_shared::task::Task;

/// SplitMix64: one well-spread 64-bit value from another (Steele, Lea and
/// Flood, 2014).
#[must_use]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of repetition `rep` under master seed `master`: its memory's
/// hidden weights and, through [`task_order`], its training tasks.
#[must_use]
pub fn rep_seed(master: u64, rep: usize) -> u64 {
    splitmix64(master.wrapping_add(rep as u64))
}

/// The generator of a repetition's training tasks (drawn with the skill's
/// `sample`, one after the other).
#[must_use]
pub fn task_order(rep_seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(rep_seed ^ 0x5EED_7A5C)
}

/// The first `n` training tasks of a session of seed `seed` (repetition 0),
/// drawn with `sample`.
pub fn session_tasks(seed: u64, n: usize, sample: fn(&mut ChaCha8Rng) -> Task) -> Vec<Task> {
    let mut order = task_order(rep_seed(seed, 0));
    (0..n).map(|_| sample(&mut order)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skills::arm2::ARM2;

    /// A session's tasks are its seed's repetition 0, and other seeds or
    /// repetitions draw others.
    #[test]
    fn a_session_draws_the_tasks_of_repetition_zero() {
        let mut order = task_order(rep_seed(11, 0));
        let rep0: Vec<Task> = (0..5).map(|_| (ARM2.sample)(&mut order)).collect();
        assert_eq!(session_tasks(11, 5, ARM2.sample), rep0);
        assert_ne!(session_tasks(12, 5, ARM2.sample), rep0);
        let mut other = task_order(rep_seed(11, 1));
        assert_ne!((ARM2.sample)(&mut other), rep0[0]);
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
