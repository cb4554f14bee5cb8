//! The full classic logs against Kümmerle's complete relation files. Long:
//! run with `cargo test --release -p sweeper-slam --test full_logs -- --ignored`.
//! Data: ../shared/data/slam (see its README).

use sweeper_testkit::shared_data;

use sweeper_slam::driver::{laser_trajectory, run_recording};
use sweeper_slam::{evaluate, read_relations, RelationReport, SlamConfig};

/// Runs the filter (seed 1) with `params` on `name.clf.gz`; None if absent.
fn score(name: &str, params: &[&str]) -> Option<RelationReport> {
    let log = shared_data(&format!("slam/{name}.clf.gz"))?;
    let rel = shared_data(&format!("slam/{name}.relations"))?;
    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    let rels = read_relations(
        std::io::BufReader::new(std::fs::File::open(&rel).unwrap()),
        name,
    )
    .unwrap();
    let mut cfg = SlamConfig::default();
    for p in params {
        cfg.set_pair(p).unwrap();
    }
    let out = run_recording(&rec, &cfg, 1, |_, _, _| {});
    assert_eq!(out.trajectory.len(), rec.scan_count());
    // Kümmerle's relations describe the laser pose (the first FLASER triple).
    let r = evaluate(&laser_trajectory(&rec, &out.trajectory), &rels, 0.001);
    eprintln!(
        "{name}: {:.4} ± {:.4} m, {:.3} ± {:.3} deg over {} relations",
        r.trans_m.mean, r.trans_m.std, r.rot_deg.mean, r.rot_deg.std, r.used
    );
    assert_eq!(r.used, r.total);
    Some(r)
}

// Every test runs the defaults: scan-matched odometry, updates every 1 m /
// 0.5 rad, GMapping's motion noise, loop-closure back end.

#[test]
#[ignore]
fn intel_full_beats_gmapping_published_and_measured() {
    let Some(r) = score("intel", &[]) else {
        return;
    };
    // GMapping: published 0.070 m (Kümmerle 2009); measured here 0.0473 m,
    // 1.89°. Seeds 1–3 scored 0.0388 / 0.0328 / 0.0304 m when written.
    assert!(r.trans_m.mean < 0.0473, "{:.4}", r.trans_m.mean);
    assert!(r.rot_deg.mean < 1.89, "{:.3}", r.rot_deg.mean);
}

#[test]
#[ignore]
fn mit_csail_full_beats_gmapping_published() {
    let Some(r) = score("mit-csail", &[]) else {
        return;
    };
    // Published GMapping 0.049 ± 0.049 m (Kümmerle 2009); seeds 1–3 scored
    // 0.0394 / 0.0327 / 0.0340 m when written.
    assert!(r.trans_m.mean < 0.049, "{:.4}", r.trans_m.mean);
}

#[test]
#[ignore]
fn fr079_full_beats_gmapping_published() {
    // GMapping measured here diverges (1.91 m); so does this filter when
    // poses between updates ride on the wheel odometry
    // (`scanOdometry=false`: 4.0 m even with loop closure).
    let Some(r) = score("fr079", &[]) else {
        return;
    };
    // Published GMapping 0.061 ± 0.044 m (Kümmerle 2009); seeds 1–3 scored
    // 0.0512 / 0.0486 / 0.0489 m when written.
    assert!(r.trans_m.mean < 0.061, "{:.4}", r.trans_m.mean);
}
