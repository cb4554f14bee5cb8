//! The `kobuki` preset's odometry drift against the drift of real robots'
//! wheel odometry, measured on the classic SLAM logs.
//!
//! Source of the real figures: the ground-truth relations of Kümmerle et al.
//! 2009 ("On measuring the accuracy of SLAM algorithms", Autonomous Robots
//! 27(4)): pairs (t1, t2) with the true relative motion from the robot's
//! pose at t1 to its pose at t2, in the frame of t1. For each relation whose
//! odometry path between t1 and t2 is at least 5 m, the odometry's own
//! relative motion (from the raw odometry of the logs' FLASER lines) errs by
//! some translation; that error over the path length is a drift rate.
//! Measured by this test (nearest-rank quantiles): Intel 1206 relations,
//! median 5.80 % (p10 1.87 %, p90 22.0 %); FR079 698, median 11.4 % (p10
//! 2.78 %, p90 21.7 %); MIT CSAIL 128, median 6.12 % (p10 4.97 %, p90
//! 12.0 %) — Pioneer-class robots with wheel odometry and no gyro. (An
//! independent Python computation gave the same medians and p90s, p10s of
//! 1.86, 2.76 and 4.25 % with another quantile rule.)
//!
//! One test asserts the real figures as BENCHMARKS.md states them; the
//! other that one simulated lap of the conference room with the `kobuki`
//! preset drifts (final position error over distance driven) within the
//! range BENCHMARKS.md claims for seeds 0–2 (2.5–3.3 %), which lies inside
//! the span of the three logs (lowest p10 to highest p90). The preset has
//! no gyro (heading from the wheels, as on those robots); a real
//! Kobuki fuses its factory-calibrated gyro, which would put it at the low
//! end of that range.

use std::path::Path;
use sweeper_map::Pose2;
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::worlds::builtin;
use sweeper_sim::{NoiseConfig, SensorConfig, SimConfig};
use sweeper_testkit::shared_data;

/// Shortest odometry path of a relation that counts, m.
const MIN_PATH_M: f64 = 5.0;
/// Largest time difference between a relation's stamp and a scan's, s.
const MATCH_S: f64 = 0.001;

/// Drift rates (translation error / odometry path) of one log's relations.
fn drift_rates(log: &Path, relations: &Path) -> Vec<f64> {
    let rec =
        sweeper_log::carmen::read_carmen(log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    // FLASER frames: (time, raw odometry), in log order.
    let scans: Vec<(f64, Pose2)> = rec
        .frames
        .iter()
        .filter(|f| f.scan.is_some())
        .map(|f| (f.time_s, f.odom))
        .collect();
    assert!(
        scans.len() > 1000,
        "{}: {} scans",
        log.display(),
        scans.len()
    );
    assert!(
        scans.windows(2).all(|w| w[0].0 <= w[1].0),
        "{}: scans out of time order",
        log.display()
    );
    // Odometry path length up to each scan.
    let mut path = Vec::with_capacity(scans.len());
    let mut acc = 0.0;
    for (i, s) in scans.iter().enumerate() {
        if i > 0 {
            let p = &scans[i - 1].1;
            acc += (s.1.x - p.x).hypot(s.1.y - p.y);
        }
        path.push(acc);
    }
    let find = |t: f64| {
        let i = scans.partition_point(|s| s.0 < t - MATCH_S);
        scans
            .get(i)
            .filter(|s| (s.0 - t).abs() <= MATCH_S)
            .map(|_| i)
    };
    let text = std::fs::read_to_string(relations)
        .unwrap_or_else(|e| panic!("{}: {e}", relations.display()));
    let mut rates = Vec::new();
    for line in text.lines() {
        let v: Vec<f64> = line
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        // t1 t2 dx dy dz droll dpitch dyaw
        let [t1, t2, dx, dy, ..] = v[..] else {
            continue;
        };
        let (Some(i), Some(j)) = (find(t1), find(t2)) else {
            continue;
        };
        let len = (path[j] - path[i]).abs();
        if len < MIN_PATH_M {
            continue;
        }
        let odo = scans[i].1.between(&scans[j].1);
        rates.push((odo.x - dx).hypot(odo.y - dy) / len);
    }
    rates.sort_by(f64::total_cmp);
    rates
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// Position error after one lap of the conference room, per metre driven.
fn lap_drift(seed: u64) -> f64 {
    let world = builtin("conference_room").unwrap();
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let cfg = SimConfig {
        noise: NoiseConfig::preset("kobuki").unwrap(),
        sensor: SensorConfig::None,
        seed,
        ..SimConfig::default()
    };
    let run = record(world, route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    assert!(run.distance_m > 25.0, "lap of {} m", run.distance_m);
    run.final_position_error_m() / run.distance_m
}

/// Real wheel-odometry drift of the three logs, as BENCHMARKS.md
/// ("Simulated odometry against real robots") states it: (log, median,
/// p10, p90) in percent, each to the precision printed there.
const REAL_DRIFT_PCT: [(&str, f64, f64, f64); 3] = [
    ("intel", 5.8, 1.9, 22.0),
    ("fr079", 11.4, 2.8, 21.7),
    ("mit-csail", 6.1, 5.0, 12.0),
];

/// The lap's drift range BENCHMARKS.md claims for seeds 0–2, in percent.
const LAP_DRIFT_PCT: (f64, f64) = (2.5, 3.3);

/// BENCHMARKS.md, "Simulated odometry against real robots": one lap with
/// the `kobuki` preset drifts 2.5–3.3 % of the distance driven over seeds
/// 0–2. Each seed must lie in that range (± 0.05 points, the claim's
/// rounding). Needs no ../shared data.
#[test]
fn kobuki_lap_drifts_2_5_to_3_3_percent_over_seeds_0_to_2() {
    let (lo, hi) = LAP_DRIFT_PCT;
    for seed in 0..3 {
        let d = lap_drift(seed) * 100.0;
        eprintln!("kobuki preset, lap seed {seed}: drift {d:.2} % (claimed {lo}–{hi} %)");
        assert!(
            d >= lo - 0.05 && d <= hi + 0.05,
            "seed {seed}: simulated lap drift {d:.2} % outside the claimed {lo}–{hi} % \
             (BENCHMARKS.md, Simulated odometry against real robots)"
        );
    }
}

/// BENCHMARKS.md, "Simulated odometry against real robots": the real logs'
/// raw wheel odometry drifts Intel 5.8 % (1.9–22 %), FR079 11.4 %
/// (2.8–21.7 %), MIT CSAIL 6.1 % (5.0–12 %) (median, p10–p90, relations of
/// ≥ 5 m). Each figure must match to the claim's printed precision, and
/// the simulated lap's claimed range must lie inside the real robots' span.
#[test]
fn real_wheel_odometry_drifts_as_benchmarks_states() {
    for (name, med_c, p10_c, p90_c) in REAL_DRIFT_PCT {
        let (Some(log), Some(rel)) = (
            shared_data(&format!("slam/{name}.clf.gz")),
            shared_data(&format!("slam/{name}.relations")),
        ) else {
            return;
        };
        let r = drift_rates(&log, &rel);
        assert!(r.len() >= 50, "{name}: only {} relations of ≥ 5 m", r.len());
        let pct = |q| quantile(&r, q) * 100.0;
        let (p10, med, p90) = (pct(0.1), pct(0.5), pct(0.9));
        eprintln!(
            "{name}: {} relations of ≥ {MIN_PATH_M} m odometry path, drift median {med:.2} % \
             (p10 {p10:.2} %, p90 {p90:.2} %)",
            r.len(),
        );
        // Claims are printed to 0.1 point (two significant figures for 22).
        for (what, got, claimed) in [
            ("median", med, med_c),
            ("p10", p10, p10_c),
            ("p90", p90, p90_c),
        ] {
            assert!(
                (got - claimed).abs() <= 0.051,
                "{name}: {what} drift {got:.2} %, BENCHMARKS.md claims {claimed} %"
            );
        }
    }
    let lo = REAL_DRIFT_PCT
        .iter()
        .map(|r| r.2)
        .fold(f64::INFINITY, f64::min);
    let hi = REAL_DRIFT_PCT.iter().map(|r| r.3).fold(0.0, f64::max);
    assert!(lo <= LAP_DRIFT_PCT.0 && LAP_DRIFT_PCT.1 <= hi);
}
