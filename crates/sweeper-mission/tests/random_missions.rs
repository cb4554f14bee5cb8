//! Issue 15: the whole mission in 20 generated worlds (fixed seeds), with
//! the `kobuki` odometry noise and 3 hidden obstacles each. Every mission
//! must end with a stated status and never collide; the mean executed
//! coverage is guarded at what the robot reaches today
//! ([`MEAN_COVERAGE_FLOOR`]) on the way to the 0.95
//! ([`TARGET_MEAN_COVERAGE`]).
//!
//! The worlds are the smallest the generator makes with 2.5 m rooms
//! (5 m × 6.5 m: a 1.5 m corridor and two to four rooms, furniture in
//! each) so the 20 missions fit in CI; they run on two threads, each taking
//! the next seed when it is free.
//! `cargo test --release -p sweeper-mission --test random_missions -- --nocapture`
//! prints one row per mission.

use std::sync::atomic::{AtomicUsize, Ordering};
use sweeper_mission::demo::{run, DemoConfig};
use sweeper_sim::worlds::{random_indoor, RandomWorldConfig};

/// The seeds of the 20 worlds (and of their missions).
const SEEDS: [u64; 20] = [
    1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
];

/// Issue 15's target for the mean executed coverage.
const TARGET_MEAN_COVERAGE: f64 = 0.95;
/// What the mean must not fall below today: just under the measured mean
/// (0.290 at the end of session 9; BENCHMARKS.md, "The 20-world test"); raise it as
/// the cleaning run improves, up to the target.
const MEAN_COVERAGE_FLOOR: f64 = 0.28;

/// Missions run at once.
const THREADS: usize = 2;

/// One mission's outcome.
struct Row {
    seed: u64,
    coverage: f64,
    collisions: usize,
    contacts: usize,
    cleaning_s: f64,
    wall_s: f64,
    status: String,
}

/// The generated worlds: the generator's defaults (5 cm cells, 1.5 m
/// corridor, 0.9 m doors, furniture) in the smallest floor it splits into
/// rooms of 2.5 m.
fn world_config() -> RandomWorldConfig {
    RandomWorldConfig {
        width_m: 5.0,
        height_m: 6.5,
        min_room_m: 2.5,
        ..RandomWorldConfig::default()
    }
}

fn mission(seed: u64) -> Row {
    let world = random_indoor(&world_config(), seed)
        .unwrap_or_else(|e| panic!("random-{seed}: no world: {e}"));
    let demo = DemoConfig {
        clean: true,
        seed,
        // No demo.mcap here: the map is not kept as it grows.
        map_update_interval_s: None,
        ..DemoConfig::default()
    };
    let t = std::time::Instant::now();
    let r = run(&world, &demo, |_, _, _| {}).unwrap_or_else(|e| panic!("random-{seed}: {e}"));
    let clean = r
        .clean
        .as_ref()
        .unwrap_or_else(|| panic!("random-{seed}: the mission did not clean"));
    Row {
        seed,
        coverage: clean.coverage_executed,
        collisions: r.collisions,
        contacts: r.obstacle_contacts,
        cleaning_s: clean.cleaning_time_s,
        wall_s: t.elapsed().as_secs_f64(),
        status: clean.status.clone(),
    }
}

#[test]
fn twenty_generated_worlds_end_with_a_status_and_never_collide() {
    let next = AtomicUsize::new(0);
    let mut rows: Vec<Row> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..THREADS)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    while let Some(&seed) = SEEDS.get(next.fetch_add(1, Ordering::Relaxed)) {
                        out.push(mission(seed));
                    }
                    out
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|h| h.join().expect("a mission thread panicked"))
            .collect()
    });
    rows.sort_by_key(|r| r.seed);
    for r in &rows {
        eprintln!(
            "random-{:<3} cleaned {:.3}  collisions {}  contacts {:<3}  {:>5.0} s simulated  {:>5.1} s wall  {}",
            r.seed, r.coverage, r.collisions, r.contacts, r.cleaning_s, r.wall_s, r.status
        );
    }
    let mean = rows.iter().map(|r| r.coverage).sum::<f64>() / rows.len().max(1) as f64;
    eprintln!(
        "mean executed coverage {mean:.3} (target {TARGET_MEAN_COVERAGE}, floor {MEAN_COVERAGE_FLOOR})"
    );
    assert_eq!(rows.len(), SEEDS.len());
    for r in &rows {
        assert_eq!(r.collisions, 0, "random-{}: {}", r.seed, r.status);
        assert!(
            r.status == "complete" || r.status.starts_with("partly done: "),
            "random-{}: status {:?}",
            r.seed,
            r.status
        );
        assert!((0.0..=1.0).contains(&r.coverage), "random-{}", r.seed);
    }
    assert!(
        mean >= MEAN_COVERAGE_FLOOR,
        "mean executed coverage {mean:.3} below the floor {MEAN_COVERAGE_FLOOR}"
    );
}
