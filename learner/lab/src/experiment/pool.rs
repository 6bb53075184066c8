//! Independent jobs of an experiment on a few threads, results in job order.
//!
//! `threads` workers take the next job index from a shared counter, so
//! results do not depend on how many there are (each job seeds its own
//! randomness); `progress` is called as each job ends.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use skillmem_shared::sync::lock;

/// Runs `job(i)` for `i in 0..count` on `threads` threads; the results in
/// order of `i`, or the first error by `i`.
pub fn run_all<T: Send>(
    count: usize,
    threads: usize,
    job: &(dyn Fn(usize) -> anyhow::Result<T> + Sync),
    progress: &(dyn Fn(&T) + Sync),
) -> anyhow::Result<Vec<T>> {
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::with_capacity(count));
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= count {
                    break;
                }
                let result = job(i);
                if let Ok(r) = &result {
                    progress(r);
                }
                lock(&results).push((i, result));
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_else(PoisonError::into_inner);
    results.sort_by_key(|(i, _)| *i);
    results.into_iter().map(|(_, r)| r).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_in_job_order_whatever_the_thread_count() {
        for threads in [1, 2, 5] {
            let out = run_all(7, threads, &|i| Ok(i * i), &|_| {}).expect("no error");
            assert_eq!(out, vec![0, 1, 4, 9, 16, 25, 36]);
        }
        let err = run_all(
            3,
            2,
            &|i| {
                if i == 1 {
                    anyhow::bail!("job {i}")
                } else {
                    Ok(i)
                }
            },
            &|_| {},
        );
        assert!(err.is_err());
    }
}
