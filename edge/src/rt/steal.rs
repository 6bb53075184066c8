//! Steal time: how long the hypervisor ran something else while one of this
//! machine's virtual CPUs had work to do.
//!
//! Linux counts it per CPU in `/proc/stat`: the 8th value of a `cpuN` line,
//! in USER_HZ ticks (1/100 s on every Linux ABI). A late wake-up of the
//! control loop that coincides with steal time on its CPU is the host's,
//! not the loop's; `skillmem-learner bench rt` reports it beside the
//! overruns. The counter is coarse (10 ms) and the host may not report it
//! at all: `None` where it cannot be read.

/// Milliseconds per USER_HZ tick.
const MS_PER_TICK: u64 = 10;

/// Cumulative steal time of `cpu` since boot, ms.
#[must_use]
pub fn steal_ms(cpu: usize) -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    steal_ms_in(&stat, cpu)
}

/// The steal time of `cpu` in a `/proc/stat` text, ms.
fn steal_ms_in(stat: &str, cpu: usize) -> Option<u64> {
    let label = format!("cpu{cpu}");
    let line = stat
        .lines()
        .find(|l| l.split_whitespace().next() == Some(label.as_str()))?;
    let ticks: u64 = line.split_whitespace().nth(8)?.parse().ok()?;
    Some(ticks * MS_PER_TICK)
}

#[cfg(test)]
mod tests {
    use super::*;

    const STAT: &str = "cpu  1993397 0 247764 891215 5092 0 1955 9754 0 0\n\
                        cpu0 875249 0 143442 543313 3148 0 490 6291 0 0\n\
                        cpu1 1118147 0 104322 347902 1943 0 1464 3463 0 0\n\
                        intr 12345 0 0\n";

    #[test]
    fn reads_the_eighth_value_of_the_cpus_line_in_ms() {
        assert_eq!(steal_ms_in(STAT, 0), Some(62_910));
        assert_eq!(steal_ms_in(STAT, 1), Some(34_630));
    }

    #[test]
    fn a_missing_cpu_or_a_short_line_is_none() {
        assert_eq!(steal_ms_in(STAT, 2), None);
        assert_eq!(steal_ms_in("cpu3 1 2 3\n", 3), None);
    }
}
