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

    #[test]
    fn a_busy_thread_shows_about_one_cpu_second_per_wall_second() {
        let pid = std::process::id();
        let before = CpuSnapshot::take(&[pid]);
        let start = Instant::now();
        let mut x = 0u64;
        while start.elapsed().as_millis() < 300 {
            x = std::hint::black_box(x.wrapping_add(1));
        }
        let used = CpuSnapshot::take(&[pid]).per_wall_second(&before)[0].unwrap();
        // One spinning thread: at most one core (tick granularity 10 ms over 300 ms), and at
        // least a fifth of it even on a loaded machine.
        assert!((0.2..=1.1).contains(&used), "{used}");
    }

    #[test]
    fn a_missing_process_reads_as_none() {
        assert_eq!(cpu_seconds(u32::MAX), None);
    }
}
