//! The SLAM accuracy table in CI: the full Intel, FR079 and MIT CSAIL logs
//! at the defaults (seed 1 each), scored with Kümmerle's relation metric
//! against their complete relation files, with bounds on the mean
//! translation and rotation errors and on the tail (the worst relation and
//! the count off by more than 0.5 m). Each bound sits near the value
//! measured when it was set (mean ≤ measured × 1.1, worst ≤ measured ×
//! 1.25, count over 0.5 m ≤ measured + 25 %); BENCHMARKS.md's accuracy
//! table ("SLAM accuracy", rows "… (test `slam_table`)") gives the same
//! figures. The
//! library's metric is checked against the testkit's independent oracle on
//! every log. The table's last row, FR079 with `scanOdometry=false` (the
//! filter on wheel odometry alone), is run too: it shows why scan odometry
//! is the default, and its bounds keep that row true. About 150 s of CPU in
//! all; the four runs go in parallel.
//! Data: ../shared/data/slam (see its README).

use sweeper_slam::driver::{laser_trajectory, run_recording};
use sweeper_slam::{evaluate, read_relations, ScanGeometry, SlamConfig};
use sweeper_testkit::oracle::relations::relation_errors;
use sweeper_testkit::shared_data;

/// What a log scored when its bounds were set (seed 1, defaults).
struct Measured {
    name: &'static str,
    /// `--param` pairs on top of the defaults (none for the default rows).
    params: &'static [&'static str],
    trans_mean_m: f64,
    rot_mean_deg: f64,
    worst_m: f64,
    over_half_m: usize,
}

fn check(m: &Measured) {
    let (Some(log), Some(rel)) = (
        shared_data(&format!("slam/{}.clf.gz", m.name)),
        shared_data(&format!("slam/{}.relations", m.name)),
    ) else {
        return;
    };
    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    let rels = read_relations(
        std::io::BufReader::new(std::fs::File::open(&rel).unwrap()),
        m.name,
    )
    .unwrap();
    // One default for every input: the log's laser changes none of it
    // (`sweeper slam` adapts the default to the scans' geometry).
    let mut cfg = SlamConfig::default().adapted_to(&ScanGeometry::of_recording(&rec).unwrap());
    assert_eq!(cfg, SlamConfig::default(), "{}", m.name);
    for p in m.params {
        cfg.set_pair(p).unwrap();
    }
    let out = run_recording(&rec, &cfg, 1, |_, _, _| {}).unwrap();
    assert_eq!(out.trajectory.len(), rec.scan_count());
    // Kümmerle's relations describe the laser pose (the first FLASER triple).
    let laser = laser_trajectory(&rec, &out.trajectory);
    let r = evaluate(&laser, &rels, 0.001);
    assert_eq!(r.used, r.total, "{}: relations without poses", m.name);
    let worst = r.errors.iter().map(|e| e.trans_m).fold(0.0, f64::max);
    let over = r.errors.iter().filter(|e| e.trans_m > 0.5).count();
    eprintln!(
        "{} {:?}: {:.4} ± {:.4} m, {:.3} ± {:.3} deg over {} relations; worst {:.3} m, {} over 0.5 m",
        m.name, m.params, r.trans_m.mean, r.trans_m.std, r.rot_deg.mean, r.rot_deg.std, r.used, worst, over
    );

    // The oracle: a direct loop over the relations, sharing no code.
    let o_rel: Vec<(f64, f64, (f64, f64, f64))> = rels
        .iter()
        .map(|q| (q.t1, q.t2, (q.delta.x, q.delta.y, q.delta.yaw)))
        .collect();
    let o_traj: Vec<(f64, (f64, f64, f64))> = laser
        .poses
        .iter()
        .map(|p| (p.time_s, (p.pose.x, p.pose.y, p.pose.yaw)))
        .collect();
    let o = relation_errors(&o_rel, &o_traj, 0.001);
    assert_eq!(o.missing, 0, "{}", m.name);
    assert!(
        (o.mean_trans_m() - r.trans_m.mean).abs() < 1e-9
            && (o.mean_rot_rad().to_degrees() - r.rot_deg.mean).abs() < 1e-7,
        "{}: library {} m / {}° against oracle {} m / {}°",
        m.name,
        r.trans_m.mean,
        r.rot_deg.mean,
        o.mean_trans_m(),
        o.mean_rot_rad().to_degrees()
    );

    assert!(
        r.trans_m.mean <= m.trans_mean_m * 1.1,
        "{}: mean translation error {:.4} m, measured {:.4} m",
        m.name,
        r.trans_m.mean,
        m.trans_mean_m
    );
    assert!(
        r.rot_deg.mean <= m.rot_mean_deg * 1.1,
        "{}: mean rotation error {:.3}°, measured {:.3}°",
        m.name,
        r.rot_deg.mean,
        m.rot_mean_deg
    );
    assert!(
        worst <= m.worst_m * 1.25,
        "{}: worst relation {worst:.3} m, measured {:.3} m",
        m.name,
        m.worst_m
    );
    assert!(
        over as f64 <= m.over_half_m as f64 * 1.25,
        "{}: {over} relations off by more than 0.5 m, measured {}",
        m.name,
        m.over_half_m
    );
}

#[test]
fn intel_full_log_at_the_defaults() {
    check(&Measured {
        name: "intel",
        params: &[],
        trans_mean_m: 0.0300,
        rot_mean_deg: 0.387,
        worst_m: 0.629,
        over_half_m: 2,
    });
}

#[test]
fn fr079_full_log_at_the_defaults() {
    check(&Measured {
        name: "fr079",
        params: &[],
        trans_mean_m: 0.0432,
        rot_mean_deg: 0.503,
        worst_m: 0.285,
        over_half_m: 0,
    });
}

#[test]
fn mit_csail_full_log_at_the_defaults() {
    check(&Measured {
        name: "mit-csail",
        params: &[],
        trans_mean_m: 0.0320,
        rot_mean_deg: 0.542,
        worst_m: 0.294,
        over_half_m: 0,
    });
}

/// BENCHMARKS.md's row "FR079, `--param scanOdometry=false`": on its wheel
/// odometry alone the filter bends the building by tens of degrees.
#[test]
fn fr079_on_wheel_odometry_alone_keeps_its_benchmarks_row() {
    check(&Measured {
        name: "fr079",
        params: &["scanOdometry=false"],
        trans_mean_m: 4.43,
        rot_mean_deg: 16.3,
        worst_m: 47.9,
        over_half_m: 374,
    });
}
