//! `sweeper slam` and `sweeper eval relations` as a user runs them.

use std::path::{Path, PathBuf};
use std::process::Command;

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
        let mean: f64 = s
            .lines()
            .find(|l| l.starts_with("translational"))
            .and_then(|l| l.split_whitespace().nth(2))
            .and_then(|v| v.parse().ok())
            .unwrap();
        assert!(mean < 0.2, "{s}");
    }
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
    // Broken lines are warned about with line numbers, the rest is used.
    if let Some(log) = short_intel(dir.path(), 30) {
        let mut text = std::fs::read_to_string(&log).unwrap();
        text.push_str("FLASER 180 1.0 2.0\nWHATEVER 1 2 3\n");
        std::fs::write(&log, text).unwrap();
        let o = sweeper(&["slam", log.to_str().unwrap(), "--particles", "3", "-o", p]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{e}");
        assert!(e.contains("warning:") && e.contains("line 33"), "{e}");
        assert!(String::from_utf8_lossy(&o.stdout).contains("slam: 30 scans"));
    }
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
