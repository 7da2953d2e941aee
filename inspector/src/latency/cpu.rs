//! CPU time of the pipeline's processes per second of wall time: the price of a wait strategy.

use std::time::Instant;

/// `/proc/PID/stat` reports times in USER_HZ ticks, fixed at 100 by the Linux ABI.
const TICKS_PER_SECOND: f64 = 100.0;

/// User plus system CPU seconds a process (all its threads) has used, from `/proc/PID/stat`.
pub fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may contain spaces; the fields after its ')' are fixed.
    let after_name = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of the line, i.e. 12 and 13 after the name.
    let utime: u64 = fields.get(11)?.parse().ok()?;
    let stime: u64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) as f64 / TICKS_PER_SECOND)
}

/// CPU seconds of a set of processes at one instant.
#[derive(Debug, Clone)]
pub struct CpuSnapshot {
    at: Instant,
    seconds: Vec<Option<f64>>,
}

impl CpuSnapshot {
    /// Reads every `pids` entry now.
    pub fn take(pids: &[u32]) -> Self {
        Self {
            at: Instant::now(),
            seconds: pids.iter().map(|&pid| cpu_seconds(pid)).collect(),
        }
    }

    /// CPU seconds per wall second of each process between `earlier` and `self` (`None` where a
    /// reading failed).
    pub fn per_wall_second(&self, earlier: &CpuSnapshot) -> Vec<Option<f64>> {
        let wall = self.at.duration_since(earlier.at).as_secs_f64();
        self.seconds
            .iter()
            .zip(&earlier.seconds)
            .map(|(now, then)| match (now, then) {
                (Some(now), Some(then)) if wall > 0.0 => Some((now - then) / wall),
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This process's CPU seconds from the kernel's own clock, an oracle independent of
    /// `/proc` parsing and of the machine's load.
    fn process_cpu_seconds() -> f64 {
        let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
        t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
    }

    #[test]
    fn the_cpu_seconds_per_wall_second_are_the_kernels_cpu_clock_over_wall_time() {
        let pid = std::process::id();
        let before = CpuSnapshot::take(&[pid]);
        let cpu_before = process_cpu_seconds();
        // Spin for 300 ms of CPU, not of wall time, so a loaded machine only stretches it.
        let mut x = 0u64;
        while process_cpu_seconds() - cpu_before < 0.3 {
            x = std::hint::black_box(x.wrapping_add(1));
        }
        let cpu = process_cpu_seconds() - cpu_before;
        let after = CpuSnapshot::take(&[pid]);
        let wall = after.at.duration_since(before.at).as_secs_f64();
        let used = after.per_wall_second(&before)[0].unwrap();
        // `/proc` counts whole ticks (10 ms), once at each end; other test threads may add a
        // little more.
        assert!(
            used * wall >= cpu - 0.03 && used * wall <= cpu + 0.1,
            "{used} CPU s/s over {wall} s, kernel clock {cpu} s"
        );
    }

    #[test]
    fn a_missing_process_reads_as_none() {
        assert_eq!(cpu_seconds(u32::MAX), None);
    }
}
