//! A session's task queue, shared by one worker per edge.
//!
//! A worker takes a task ([`WorkQueue::take`]) and either finishes it (drops
//! its [`Taken`]), gives it back ([`Taken::give_back`], to the front: its
//! edge was lost or never answered) or re-queues it ([`Taken::requeue`], to
//! the end: its rollouts kept faulting). A worker that finds the queue empty while other
//! tasks are still in flight waits instead of ending: one of them may come
//! back, and then it is the only edge left to learn it. (Ending at once
//! left a task given back late — after a 10 s wait for a ghost edge's
//! subscriber — with no worker to take it.)

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

struct State<T> {
    queue: VecDeque<T>,
    in_flight: usize,
}

/// Tasks of type `T`, taken by workers, finished or given back.
pub struct WorkQueue<T> {
    state: Mutex<State<T>>,
    changed: Condvar,
}

/// A task taken from a [`WorkQueue`]: finished when dropped, unless given back.
pub struct Taken<'a, T> {
    queue: &'a WorkQueue<T>,
    task: Option<T>,
}

impl<T> WorkQueue<T> {
    /// A queue holding `tasks`, in order.
    pub fn new(tasks: impl IntoIterator<Item = T>) -> Self {
        Self {
            state: Mutex::new(State {
                queue: tasks.into_iter().collect(),
                in_flight: 0,
            }),
            changed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, State<T>> {
        skillmem_shared::sync::lock(&self.state)
    }

    /// The next task; waits while the queue is empty and tasks are in
    /// flight; `None` once it is empty with none in flight.
    pub fn take(&self) -> Option<Taken<'_, T>> {
        let mut s = self.lock();
        loop {
            if let Some(task) = s.queue.pop_front() {
                s.in_flight += 1;
                return Some(Taken {
                    queue: self,
                    task: Some(task),
                });
            }
            if s.in_flight == 0 {
                return None;
            }
            s = self.changed.wait(s).unwrap_or_else(PoisonError::into_inner);
        }
    }

    /// Tasks not taken (or given back and not taken again).
    #[must_use]
    pub fn left(&self) -> usize {
        self.lock().queue.len()
    }

    fn settle(&self, back: Option<T>, last: bool) {
        let mut s = self.lock();
        s.in_flight -= 1;
        match back {
            Some(task) if last => s.queue.push_back(task),
            Some(task) => s.queue.push_front(task),
            None => {}
        }
        drop(s);
        self.changed.notify_all();
    }
}

impl<T> Taken<'_, T> {
    /// The task.
    ///
    /// # Panics
    /// Never: the task is only moved out by [`Taken::give_back`], which
    /// consumes `self`.
    #[must_use]
    pub fn task(&self) -> &T {
        self.task.as_ref().expect("a taken task until given back")
    }

    /// Puts the task back at the front of the queue, for another worker.
    pub fn give_back(mut self) {
        let task = self.task.take();
        self.queue.settle(task, false);
    }

    /// Puts `task` (this one, changed) at the end of the queue: to be
    /// tried again after the others.
    pub fn requeue(mut self, task: T) {
        self.task = None;
        self.queue.settle(Some(task), true);
    }
}

impl<T> Drop for Taken<'_, T> {
    fn drop(&mut self) {
        if self.task.is_some() {
            self.queue.settle(None, false);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    #[test]
    fn a_task_given_back_late_is_taken_by_a_worker_that_had_found_the_queue_empty() {
        let q = WorkQueue::new([1, 2]);
        let done = AtomicUsize::new(0);
        std::thread::scope(|s| {
            // The ghost: has task 1, gives it back after the other worker
            // has finished task 2 and found the queue empty; then ends.
            let ghost = q.take().expect("a task");
            assert_eq!(*ghost.task(), 1);
            s.spawn(move || {
                std::thread::sleep(Duration::from_millis(100));
                ghost.give_back();
            });
            s.spawn(|| {
                while let Some(t) = q.take() {
                    assert!([1, 2].contains(t.task()));
                    done.fetch_add(1, Ordering::Relaxed);
                }
            });
        });
        assert_eq!(done.load(Ordering::Relaxed), 2);
        assert_eq!(q.left(), 0);
    }

    #[test]
    fn the_last_worker_ends_when_nothing_is_in_flight() {
        let q = WorkQueue::new([7]);
        let t = q.take().expect("a task");
        t.give_back();
        assert_eq!(q.left(), 1);
        drop(q.take());
        assert!(q.take().is_none());
        assert_eq!(q.left(), 0);
    }
}
