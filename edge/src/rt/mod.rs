//! The real-time side of the edge: a control loop on its own thread.
//!
//! ```text
//!  comms thread (zenoh)                         control thread (rt)
//!  ───────────────────                          ───────────────────
//!  RolloutCommand → build Job ──jobs (SPSC)──►  Idle: pop a job (only between rollouts)
//!  (decode θ, reference)                        Playing: tick() every period
//!  publish RolloutReport ◄────done (SPSC)─────  push the finished job back
//!  histograms, status    ◄───samples (SPSC)───  (period error, tick time) per tick
//! ```
//!
//! The tick ([`skillmem_robots::rollout::RolloutRun::tick`]) does not allocate, lock, log
//! or await: jobs arrive fully built and go back whole (their memory is freed
//! on the comms side), timing samples go into a wait-free ring that drops
//! (and counts) when full. New parameters take effect only when a job is
//! popped, i.e. between rollouts.
//!
//! Pacing ([`pacing::Pacing`]): `realtime` waits for absolute deadlines
//! `t₀ + k·period` (sleep, then spin the last [`pacing::SPIN_US`] µs) and
//! counts overruns; `max` runs ticks back to back, for simulated plants.
//! [`scheduling::request_realtime`] asks for SCHED_FIFO and locked memory and
//! reports what it got; [`steal`] reads how long the hypervisor took the
//! CPU away, the platform's share of late wake-ups.

pub mod control_loop;
pub mod pacing;
pub mod scheduling;
pub mod steal;
