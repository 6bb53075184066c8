//! The one lock helper: a mutex whose holder panicked is still used.
//!
//! Every critical section in skillmem leaves the data it guards whole
//! before anything in it can panic (a push, a swap, a counter), so a
//! poisoned mutex guards consistent data: the learner keeps serving and an
//! edge keeps its loop when one worker thread failed, and the failure is
//! reported where it happened rather than as a second panic here.

use std::sync::{Mutex, MutexGuard, PoisonError};

/// Locks `m`, poisoned or not.
pub fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_poisoned_mutex_still_locks() {
        let m = std::sync::Arc::new(Mutex::new(1));
        let held = m.clone();
        let _ = std::thread::spawn(move || {
            let _g = held.lock().expect("first");
            panic!("poison it");
        })
        .join();
        assert!(m.is_poisoned());
        *lock(&m) += 1;
        assert_eq!(*lock(&m), 2);
    }
}
