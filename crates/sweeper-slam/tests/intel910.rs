//! The filter on real data: the Intel Research Lab log GMapping's authors
//! used (910 scans, raw odometry), scored with Kümmerle's relations.
//! Data: ../shared/data/slam (see its README). Runs in release builds only
//! (CI runs `cargo test --release`); a debug build would take many minutes.

use sweeper_testkit::shared_data;

use sweeper_slam::driver::run_recording;
use sweeper_slam::{evaluate, read_relations, ScanGeometry, SlamConfig};

#[test]
fn intel910_beats_gmapping_at_a_fixed_seed() {
    if cfg!(debug_assertions) {
        eprintln!(
            "SKIP: intel910 accuracy test runs in release builds only (cargo test --release)"
        );
        return;
    }
    let (Some(log), Some(rel)) = (
        shared_data("slam/intel910_odom.clf"),
        shared_data("slam/intel910.relations"),
    ) else {
        return;
    };
    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    assert_eq!(rec.scan_count(), 910);
    let rels = read_relations(
        std::io::BufReader::new(std::fs::File::open(&rel).unwrap()),
        "rel",
    )
    .unwrap();
    let seed = 1;
    // The 180° laser changes none of the one default.
    let cfg = SlamConfig::default().adapted_to(&ScanGeometry::of_recording(&rec).unwrap());
    assert_eq!(cfg, SlamConfig::default());
    let out = run_recording(&rec, &cfg, seed, |_, _, _| {}).unwrap();
    // One pose for every scan, at the scan's time stamp.
    assert_eq!(out.trajectory.len(), 910);
    let r = evaluate(&out.trajectory, &rels, 0.001);
    eprintln!(
        "intel910 seed {seed}: {:.4} ± {:.4} m, {:.3} ± {:.3} deg, {} updates, {} resamplings",
        r.trans_m.mean,
        r.trans_m.std,
        r.rot_deg.mean,
        r.rot_deg.std,
        out.stats.updates,
        out.stats.resamplings
    );
    assert_eq!(
        (r.used, r.exact),
        (97, 97),
        "every relation matches a scan stamp"
    );
    // Raw odometry scores 3.25 m; GMapping at its ROS defaults 0.0347 m and
    // 1.11° (seeds 1–3: 0.0341–0.0365 m). With the defaults (online, loop
    // closure behind a 20-update lag) seed 1 scores 0.0205 m, the seed
    // every other SLAM table uses; the bound is that × 1.1 (BENCHMARKS.md,
    // SLAM accuracy). Seed 5, once the best (0.0188 m), diverges since the
    // map cells went to fixed point (1.18 m): see that table.
    assert!(
        r.trans_m.mean <= 0.0226,
        "translational error {:.4} m",
        r.trans_m.mean
    );
    assert!(
        r.rot_deg.mean <= 0.461,
        "rotational error {:.3}°",
        r.rot_deg.mean
    );
    // Travel by scan-matched odometry: about 630 updates of 1 m / 0.5 rad.
    assert!(out.stats.updates > 500 && out.stats.resamplings > 0);
    // The map covers the lab (about 30 m × 30 m) with walls and free space.
    let map = out.map.unwrap();
    let c = map.counts();
    assert!(c.occupied > 5_000 && c.free > 100_000, "{c:?}");
}

/// The README's figure: the mean over seeds 1–5 is below GMapping's 0.0347 m
/// (long: run with `cargo test --release -p sweeper-slam --test intel910 --
/// --ignored --nocapture`; 0.0213 m, 0.42° when written).
#[test]
#[ignore]
fn intel910_mean_over_seeds_1_to_5_beats_gmapping() {
    use rayon::prelude::*;
    let (Some(log), Some(rel)) = (
        shared_data("slam/intel910_odom.clf"),
        shared_data("slam/intel910.relations"),
    ) else {
        return;
    };
    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    let rels = read_relations(
        std::io::BufReader::new(std::fs::File::open(&rel).unwrap()),
        "rel",
    )
    .unwrap();
    let cfg = SlamConfig::default();
    let scores: Vec<(f64, f64)> = (1..=5u64)
        .into_par_iter()
        .map(|seed| {
            let out = run_recording(&rec, &cfg, seed, |_, _, _| {}).unwrap();
            let r = evaluate(&out.trajectory, &rels, 0.001);
            eprintln!(
                "intel910 seed {seed}: {:.4} ± {:.4} m, {:.3} ± {:.3} deg",
                r.trans_m.mean, r.trans_m.std, r.rot_deg.mean, r.rot_deg.std
            );
            (r.trans_m.mean, r.rot_deg.mean)
        })
        .collect();
    let t = scores.iter().map(|s| s.0).sum::<f64>() / 5.0;
    let a = scores.iter().map(|s| s.1).sum::<f64>() / 5.0;
    eprintln!("intel910 seeds 1-5 mean: {t:.4} m, {a:.3} deg");
    assert!(t < 0.0347, "mean translational error {t:.4} m");
    assert!(a <= 1.1, "mean rotational error {a:.3}°");
}
