//! The one CPU clock of the CLI: CPU time of the whole process (every
//! thread) or of the calling thread, from `clock_gettime` (exact to the
//! nanosecond; `/proc` figures are only brought up to date at scheduler
//! ticks). Off Unix it falls back to wall-clock time and says so.

use std::time::Instant;

/// Which CPU time a [`CpuClock`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// User + system time of every thread of the process.
    Process,
    /// User + system time of the calling thread.
    Thread,
}

/// A clock of CPU seconds (wall-clock seconds where the platform has no
/// CPU clock).
#[derive(Debug, Clone, Copy)]
pub struct CpuClock {
    scope: Scope,
    wall: Instant,
}

impl CpuClock {
    pub fn process() -> Self {
        CpuClock {
            scope: Scope::Process,
            wall: Instant::now(),
        }
    }
    pub fn thread() -> Self {
        CpuClock {
            scope: Scope::Thread,
            wall: Instant::now(),
        }
    }
    /// What [`CpuClock::now`] measures, for reports.
    pub fn label(&self) -> &'static str {
        match (cpu_seconds(self.scope).is_some(), self.scope) {
            (true, Scope::Process) => "process CPU time",
            (true, Scope::Thread) => "thread CPU time",
            (false, _) => "wall-clock time",
        }
    }
    /// Seconds on this clock (only differences mean something).
    pub fn now(&self) -> f64 {
        cpu_seconds(self.scope).unwrap_or_else(|| self.wall.elapsed().as_secs_f64())
    }
}

/// CPU seconds of the whole process, `None` off Unix.
pub fn process_cpu_seconds() -> Option<f64> {
    cpu_seconds(Scope::Process)
}

#[cfg(unix)]
fn cpu_seconds(scope: Scope) -> Option<f64> {
    use rustix::time::{clock_gettime, ClockId};
    let t = clock_gettime(match scope {
        Scope::Process => ClockId::ProcessCPUTime,
        Scope::Thread => ClockId::ThreadCPUTime,
    });
    Some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

#[cfg(not(unix))]
fn cpu_seconds(_: Scope) -> Option<f64> {
    None
}

/// Peak resident set size in MB, from /proc (Linux only).
pub fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_time_advances_with_work_and_not_with_sleep() {
        for c in [CpuClock::process(), CpuClock::thread()] {
            let t0 = c.now();
            let mut x = 0u64;
            for i in 0..20_000_000u64 {
                x = x.wrapping_mul(31).wrapping_add(i);
            }
            std::hint::black_box(x);
            let t1 = c.now();
            assert!(t1 > t0, "{}", c.label());
            if c.label() != "wall-clock time" {
                std::thread::sleep(std::time::Duration::from_millis(50));
                assert!(
                    c.now() - t1 < 0.04,
                    "{}: sleeping is not CPU time",
                    c.label()
                );
            }
        }
    }
}
