//! `sweeper slam` and `sweeper eval relations` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::Command;
use sweeper_testkit::oracle::relations::{relation_errors, RelationErrors};

fn data(file: &str) -> Option<PathBuf> {
    sweeper_testkit::shared_data(&format!("slam/{file}"))
}

fn sweeper(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(args)
        .output()
        .unwrap()
}

/// The first `n` scans of intel910 (plus its PARAM line) in `dir`.
fn short_intel(dir: &Path, n: usize) -> Option<PathBuf> {
    let src = data("intel910_odom.clf")?;
    let text = std::fs::read_to_string(&src).unwrap();
    let mut out = String::new();
    let mut scans = 0;
    for l in text.lines() {
        if l.starts_with("FLASER") {
            if scans == n {
                break;
            }
            scans += 1;
        }
        out.push_str(l);
        out.push('\n');
    }
    let p = dir.join("intel_short.clf");
    std::fs::write(&p, out).unwrap();
    Some(p)
}

#[test]
fn slam_writes_every_output_and_eval_scores_it() {
    let dir = tempfile::tempdir().unwrap();
    let Some(log) = short_intel(dir.path(), 120) else {
        return;
    };
    let prefix = dir.path().join("out");
    let o = sweeper(&[
        "slam",
        log.to_str().unwrap(),
        "--particles",
        "8",
        "--seed",
        "3",
        "--param",
        "linearUpdate=1.0",
        "-o",
        prefix.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("slam: 120 scans"), "{stdout}");
    assert!(
        stdout.contains("resamplings") && stdout.contains("CPU"),
        "{stdout}"
    );
    for ext in ["yaml", "pgm", "png", "tum", "clf"] {
        let p = dir.path().join(format!("out.{ext}"));
        assert!(
            p.metadata().is_ok_and(|m| m.len() > 0),
            "{} missing",
            p.display()
        );
    }
    // No temporary files are left behind.
    let leftovers = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0);
    // The map loads as a map_server map.
    let grid =
        sweeper_map::io::load_map(&dir.path().join("out.yaml"), &Default::default()).unwrap();
    assert!(grid.counts().occupied > 100);
    // One TUM pose per scan; the CARMEN output has one FLASER line per scan
    // with the original stamps and the same pose in both triples.
    let tum = std::fs::read_to_string(dir.path().join("out.tum")).unwrap();
    assert_eq!(tum.lines().filter(|l| !l.starts_with('#')).count(), 120);
    let clf = std::fs::read_to_string(dir.path().join("out.clf")).unwrap();
    let lines: Vec<&str> = clf.lines().filter(|l| l.starts_with("FLASER")).collect();
    assert_eq!(lines.len(), 120);
    let f: Vec<&str> = lines[50].split_whitespace().collect();
    let n: usize = f[1].parse().unwrap();
    assert_eq!(f[n + 2..n + 5], f[n + 5..n + 8]);
    let src = std::fs::read_to_string(&log).unwrap();
    let src51: Vec<&str> = src
        .lines()
        .filter(|l| l.starts_with("FLASER"))
        .nth(50)
        .unwrap()
        .split_whitespace()
        .collect();
    let t_src: f64 = src51[n + 8].parse().unwrap();
    let t_out: f64 = f[n + 8].parse().unwrap();
    assert!((t_src - t_out).abs() < 1e-6);

    // Score both outputs; the relations inside the first 120 scans are few
    // but must be matched exactly and score far below raw odometry (3.25 m).
    let Some(rel) = data("intel910.relations") else {
        return;
    };
    for poses in ["out.tum", "out.clf"] {
        let o = sweeper(&[
            "eval",
            "relations",
            dir.path().join(poses).to_str().unwrap(),
            "--relations",
            rel.to_str().unwrap(),
        ]);
        let s = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            s.contains("translational error:") && s.contains("rotational error:"),
            "{s}"
        );
        assert!(s.contains("0 interpolated"), "{s}");
        let mean = |line: &str| -> f64 {
            s.lines()
                .find(|l| l.starts_with(line))
                .and_then(|l| l.split_whitespace().nth(2))
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("no {line} line in {s}"))
        };
        assert!(mean("translational") < 0.2, "{s}");
        // The same score by sweeper-testkit's direct relation loop.
        let o = relation_oracle(&dir.path().join("out.tum"), &rel);
        assert!(!o.errors.is_empty() && o.missing > 0, "{o:?}");
        assert!(
            (mean("translational") - o.mean_trans_m()).abs() <= 0.6e-4,
            "eval says {}, oracle {:.5} m over {} relations",
            mean("translational"),
            o.mean_trans_m(),
            o.errors.len()
        );
        assert!(
            (mean("rotational") - o.mean_rot_rad().to_degrees()).abs() <= 0.6e-3,
            "eval says {}°, oracle {:.4}°",
            mean("rotational"),
            o.mean_rot_rad().to_degrees()
        );
        assert!(
            s.contains(&format!("{} of ", o.errors.len())),
            "eval scored a different number of relations than the oracle's {}: {s}",
            o.errors.len()
        );
    }
}

/// Scores a TUM trajectory (`t x y z qx qy qz qw`) on a Kümmerle relation
/// file (`t1 t2 dx dy dz droll dpitch dyaw`) with the oracle, poses matched
/// within 1 ms.
fn relation_oracle(tum: &Path, relations: &Path) -> RelationErrors {
    let nums = |l: &str| -> Vec<f64> {
        l.split_whitespace()
            .map(|v| v.parse::<f64>().unwrap())
            .collect()
    };
    let traj: Vec<(f64, (f64, f64, f64))> = std::fs::read_to_string(tum)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let v = nums(l);
            let (qz, qw) = (v[6], v[7]);
            (v[0], (v[1], v[2], 2.0 * qz.atan2(qw)))
        })
        .collect();
    let rels: Vec<(f64, f64, (f64, f64, f64))> = std::fs::read_to_string(relations)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let v = nums(l);
            (v[0], v[1], (v[2], v[3], v[7]))
        })
        .collect();
    relation_errors(&rels, &traj, 1e-3)
}

#[test]
fn eval_relations_interpolates_between_poses_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let tum = dir.path().join("p.tum");
    // Straight line along x at 1 m/s, sampled every 2 s.
    std::fs::write(&tum, "0 0 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n4 4 0 0 0 0 0 1\n").unwrap();
    let rel = dir.path().join("r.relations");
    std::fs::write(&rel, "0 2 2.1 0 0 0 0 0\n1 3 2 0 0 0 0 0\n").unwrap();
    let o = sweeper(&[
        "eval",
        "relations",
        tum.to_str().unwrap(),
        "--relations",
        rel.to_str().unwrap(),
    ]);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        s.contains("2 of 2 scored (1 matched") && s.contains("1 interpolated"),
        "{s}"
    );
    // Errors 0.1 and 0: mean 0.05 ± 0.05 m.
    assert!(s.contains("0.0500 ± 0.0500 m"), "{s}");
}

#[test]
fn bad_input_gives_one_line_errors_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let prefix = dir.path().join("o");
    let p = prefix.to_str().unwrap();
    // Missing file.
    let o = sweeper(&["slam", "/nonexistent/log.clf", "-o", p]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/log.clf"));
    // A log with no scans at all.
    let empty = dir.path().join("empty.clf");
    std::fs::write(&empty, "# nothing\nPARAM robot_frontlaser_offset 0.0\n").unwrap();
    let o = sweeper(&["slam", empty.to_str().unwrap(), "-o", p]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.starts_with("error:") && e.contains("empty.clf"), "{e}");
    assert!(!dir.path().join("o.yaml").exists());
    // Unknown parameter.
    let o = sweeper(&[
        "slam",
        empty.to_str().unwrap(),
        "--param",
        "bogus=1",
        "-o",
        p,
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bogus"));
    // A broken line is warned about with its number, a line of an unknown
    // type is counted, the rest is used (a log made here: one comment line,
    // 30 scans, a truncated scan on line 32, an unknown line 33).
    let log = dir.path().join("broken.clf");
    let mut text = sweeper_testkit::carmen::square_room_clf(30);
    text.push_str("FLASER 180 1.0 2.0\nWHATEVER 1 2 3\n");
    std::fs::write(&log, text).unwrap();
    let o = sweeper(&["slam", log.to_str().unwrap(), "--particles", "3", "-o", p]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("warning:") && e.contains("broken.clf: line 32") && e.contains("truncated"),
        "{e}"
    );
    assert!(e.contains("skipped 1 lines of unused message types"), "{e}");
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("slam: 30 scans"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // eval relations on garbage.
    let bad = dir.path().join("bad.tum");
    std::fs::write(&bad, "1 2 3\n").unwrap();
    let o = sweeper(&[
        "eval",
        "relations",
        bad.to_str().unwrap(),
        "--relations",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.tum: line 1"));
}

/// Online equals offline: the first 250 Intel scans pushed message by
/// message into `OnlineSlam` (odometry, then the scan) give, for the same
/// seed, the trajectory `sweeper slam` writes, within 1 mm and 1 mrad at
/// every scan (the back end closes loops in these scans, behind its lag).
#[test]
fn online_api_fed_message_by_message_gives_what_sweeper_slam_writes() {
    let dir = tempfile::tempdir().unwrap();
    let Some(log) = short_intel(dir.path(), 250) else {
        return;
    };
    let prefix = dir.path().join("out");
    let o = sweeper(&[
        "slam",
        log.to_str().unwrap(),
        "--seed",
        "2",
        "-o",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = sweeper_log::tum::read_tum(&dir.path().join("out.tum")).unwrap();

    let rec = sweeper_log::carmen::read_carmen(&log).unwrap();
    let mut slam = sweeper_slam::OnlineSlam::new(sweeper_slam::SlamConfig::default(), 2);
    let mut returned = Vec::new();
    for f in rec.frames.iter() {
        let Some(scan) = &f.scan else { continue };
        slam.set_laser_offset(f.laser_offset);
        slam.push_odometry(f.time_s, f.odom).unwrap();
        returned.push(slam.push_scan(f.time_s, scan).unwrap());
    }
    let r = slam.result();
    let closures = r.loop_closure.map_or(0, |l| l.kept);
    assert!(closures > 0, "no loop closed in the test stretch");
    assert_eq!(r.trajectory.len(), written.len());
    assert_eq!(returned.len(), written.len());
    for (k, (p, (t, w))) in r.trajectory.poses.iter().zip(&written).enumerate() {
        assert!(
            (p.time_s - t).abs() < 1e-6,
            "scan {k}: stamp {} vs {t}",
            p.time_s
        );
        let d = p.pose.distance(w);
        let dyaw = sweeper_map::normalize_angle(p.pose.yaw - w.yaw).abs();
        assert!(d < 1e-3 && dyaw < 1e-3, "scan {k}: {d} m, {dyaw} rad apart");
    }
}
