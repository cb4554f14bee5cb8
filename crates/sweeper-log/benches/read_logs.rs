//! Reading the full Intel Research Lab log (13 631 scans, 26 915 odometry
//! lines; ../shared/data/slam/intel.clf.gz) as a ROS 1 bag and as MCAP
//! through the one log reader, in messages per second on one thread.
//! Peer: the CARMEN text reader on the same log, in the same run.
//! Time is the reading thread's CPU time (`/proc/thread-self/stat`, 10 ms
//! ticks summed over whole iterations), not wall time, so neighbours'
//! builds on a shared machine do not count against it; where that file is
//! missing, wall time.
//! The bag and MCAP are written by `sweeper log convert`'s library call:
//! /odom and /tf for every frame, /scan for every scan.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;
use std::time::{Duration, Instant};

/// CPU time of the calling thread (user + system), if the kernel says.
fn thread_cpu() -> Option<Duration> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the command name (which is in parentheses): state is
    // field 3, utime 14 and stime 15, in clock ticks (USER_HZ = 100).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    Some(Duration::from_millis(ticks * 10))
}
use sweeper_log::{read_log, ReadConfig};

fn bench(c: &mut Criterion) {
    let clf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/slam/intel.clf.gz");
    if !clf.exists() {
        eprintln!("skipped: {} is missing", clf.display());
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let cfg = ReadConfig::default();
    let mut g = c.benchmark_group("read_log_intel_full");
    g.sample_size(10);
    for ext in ["clf.gz", "bag", "mcap"] {
        let path = if ext == "clf.gz" {
            clf.clone()
        } else {
            let p = dir.path().join(format!("intel.{ext}"));
            sweeper_log::info::convert(&clf, &p, &cfg).unwrap();
            p
        };
        let (_, s) = read_log(&path, &cfg).unwrap();
        assert_eq!(s.scans, 13_631);
        eprintln!(
            "{ext}: {} messages, {} scans, {} odometry",
            s.messages, s.scans, s.odometry
        );
        g.throughput(Throughput::Elements(s.messages as u64));
        g.bench_function(ext, |b| {
            b.iter_custom(|iters| {
                let (cpu0, wall0) = (thread_cpu(), Instant::now());
                for _ in 0..iters {
                    std::hint::black_box(read_log(&path, &cfg).unwrap());
                }
                match (cpu0, thread_cpu()) {
                    (Some(a), Some(b)) => b - a,
                    _ => wall0.elapsed(),
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
