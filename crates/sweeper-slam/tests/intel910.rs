//! The filter on real data: the Intel Research Lab log GMapping's authors
//! used (910 scans, raw odometry), scored with Kümmerle's relations.
//! Data: ../shared/data/slam (see its README). Runs in release builds only
//! (CI runs `cargo test --release`); a debug build would take many minutes.

use sweeper_testkit::shared_data;

use sweeper_slam::driver::run_recording;
use sweeper_slam::{evaluate, read_relations, ScanGeometry, SlamConfig};

/// One run at the defaults, scored: (translation m, rotation °, the run).
fn score(
    rec: &sweeper_log::Recording,
    rels: &[sweeper_slam::Relation],
    seed: u64,
) -> (f64, f64, sweeper_slam::SlamResult) {
    let cfg = SlamConfig::default();
    let out = run_recording(rec, &cfg, seed, |_, _, _| {}).unwrap();
    // One pose for every scan, at the scan's time stamp.
    assert_eq!(out.trajectory.len(), 910);
    let r = evaluate(&out.trajectory, rels, 0.001);
    assert_eq!(
        (r.used, r.exact),
        (97, 97),
        "every relation matches a scan stamp"
    );
    eprintln!(
        "intel910 seed {seed}: {:.4} ± {:.4} m, {:.3} ± {:.3} deg, {} updates, {} resamplings",
        r.trans_m.mean,
        r.trans_m.std,
        r.rot_deg.mean,
        r.rot_deg.std,
        out.stats.updates,
        out.stats.resamplings
    );
    (r.trans_m.mean, r.rot_deg.mean, out)
}

#[test]
fn intel910_beats_gmapping_at_seeds_1_3_5() {
    use rayon::prelude::*;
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
    // The 180° laser changes none of the one default.
    let cfg = SlamConfig::default().adapted_to(&ScanGeometry::of_recording(&rec).unwrap());
    assert_eq!(cfg, SlamConfig::default());
    // Seed 5 diverged (1.18 m) while each particle was matched from its
    // motion sample only (the odomStart parameter).
    let runs: Vec<(u64, (f64, f64, sweeper_slam::SlamResult))> = [1u64, 3, 5]
        .into_par_iter()
        .map(|seed| (seed, score(&rec, &rels, seed)))
        .collect();
    for (seed, (t, a, out)) in &runs {
        // Raw odometry scores 3.25 m; GMapping at its ROS defaults 0.0347 m
        // and 1.11° (seeds 1–3: 0.0341–0.0365 m). BENCHMARKS.md, SLAM
        // accuracy, row intel910, gives the same figures.
        assert!(
            *t <= TRANS_BOUND_M,
            "seed {seed}: translational error {t:.4} m"
        );
        assert!(*a <= ROT_BOUND_DEG, "seed {seed}: rotational error {a:.3}°");
        // Travel by scan-matched odometry: about 630 updates of 1 m / 0.5 rad.
        assert!(out.stats.updates > 500 && out.stats.resamplings > 0);
        // The map covers the lab (about 30 m × 30 m) with walls and free space.
        let c = out.map.as_ref().unwrap().counts();
        assert!(c.occupied > 5_000 && c.free > 100_000, "{c:?}");
    }
}

/// Translation and rotation bounds of [`intel910_beats_gmapping_at_seeds_1_3_5`]:
/// seeds 1 / 3 / 5 scored 0.0201 / 0.0211 / 0.0231 m and 0.428 / 0.432 /
/// 0.412° when written, the bounds the worst × 1.1; since the two starts
/// share a coarse climb (`odomStart`), 0.0197 / 0.0217 / 0.0189 m and
/// 0.447 / 0.385 / 0.405°.
const TRANS_BOUND_M: f64 = 0.0254;
const ROT_BOUND_DEG: f64 = 0.475;

/// The README's figure: every seed of 1–5 below GMapping's 0.0347 m
/// (long: run with `cargo test --release -p sweeper-slam --test intel910 --
/// --ignored --nocapture`; 0.0187–0.0217 m, mean 0.0197 m; 0.0180–0.0279 m,
/// mean 0.0220 m, when written).
#[test]
#[ignore]
fn intel910_every_seed_1_to_5_beats_gmapping() {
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
    let scores: Vec<(u64, f64, f64)> = (1..=5u64)
        .into_par_iter()
        .map(|seed| {
            let (t, a, _) = score(&rec, &rels, seed);
            (seed, t, a)
        })
        .collect();
    for &(seed, t, a) in &scores {
        assert!(t < 0.0347, "seed {seed}: translational error {t:.4} m");
        assert!(a <= 1.11, "seed {seed}: rotational error {a:.3}°");
    }
    let t = scores.iter().map(|s| s.1).sum::<f64>() / 5.0;
    let a = scores.iter().map(|s| s.2).sum::<f64>() / 5.0;
    eprintln!("intel910 seeds 1-5 mean: {t:.4} m, {a:.3} deg");
}
