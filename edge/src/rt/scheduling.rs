//! Real-time scheduling for the control thread, where the process may have it.
//!
//! `SCHED_FIFO` at the configured priority (needs `CAP_SYS_NICE` or an
//! `rtprio` limit), the thread pinned to the last CPU, and
//! `mlockall(MCL_CURRENT | MCL_FUTURE)` (needs
//! `CAP_IPC_LOCK` or a `memlock` limit). Each is tried; the result is a
//! sentence for the log and the status reply, never an error: a simulated
//! plant runs without them.

use nix::sched::{sched_setaffinity, CpuSet};
use nix::sys::mman::{mlockall, MlockAllFlags};
use nix::unistd::Pid;
use thread_priority::{
    set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
    ThreadPriorityValue, ThreadSchedulePolicy,
};

/// The CPU the control thread is pinned to: the machine's last.
#[must_use]
pub fn realtime_cpu() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from) - 1
}

/// Pins the calling thread to [`realtime_cpu`] (the kernel tends to put
/// interrupts and other work on CPU 0). Returns what was obtained.
#[must_use]
pub fn pin_to_last_cpu() -> String {
    let cpu = realtime_cpu();
    if cpu == 0 {
        return "not pinned (one CPU)".into();
    }
    let mut set = CpuSet::new();
    match set
        .set(cpu)
        .and_then(|()| sched_setaffinity(Pid::from_raw(0), &set))
    {
        Ok(()) => format!("pinned to CPU {cpu}"),
        Err(e) => format!("not pinned ({e})"),
    }
}

/// Asks for SCHED_FIFO at `priority` (1–99) on the calling thread, pins it
/// to the last CPU and, if `lock_memory`, locks the process's memory.
/// Returns what was obtained.
#[must_use]
pub fn request_realtime(priority: u8, lock_memory: bool) -> String {
    let fifo = match ThreadPriorityValue::try_from(priority.clamp(1, 99)) {
        Ok(value) => match set_thread_priority_and_policy(
            thread_native_id(),
            ThreadPriority::Crossplatform(value),
            ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
        ) {
            Ok(()) => format!("SCHED_FIFO priority {priority}"),
            Err(e) => format!("SCHED_FIFO refused ({e:?}), normal scheduling"),
        },
        Err(e) => format!("SCHED_FIFO priority {priority} invalid ({e}), normal scheduling"),
    };
    let memory = if !lock_memory {
        "memory not locked (not requested)".to_string()
    } else {
        match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
            Ok(()) => "memory locked".to_string(),
            Err(e) => format!("mlockall refused ({e}), memory not locked"),
        }
    };
    format!("{fifo}; {}; {memory}", pin_to_last_cpu())
}
