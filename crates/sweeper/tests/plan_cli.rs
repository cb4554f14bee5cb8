//! `sweeper plan` and `sweeper bench scen` run as a user would.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sweeper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(args)
        .output()
        .expect("run sweeper")
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn movingai() -> Option<PathBuf> {
    sweeper_testkit::shared_data("movingai")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Exit 2 with exactly one error line mentioning every word of `want`.
fn assert_fails(o: &Output, want: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e:?}");
    assert!(!e.contains("panicked"), "{e}");
    for w in want {
        assert!(e.contains(w), "{e:?} should mention {w:?}");
    }
}

#[test]
fn json_reproduces_a_moving_ai_optimal_length() {
    let Some(d) = movingai() else { return };
    // arena.map.scen line 10: 0 maps/dao/arena.map 49 49 ... — read one from the file.
    let scen = std::fs::read_to_string(d.join("scen/arena.map.scen")).unwrap();
    let line = scen.lines().nth(120).unwrap();
    let f: Vec<&str> = line.split('\t').collect();
    let optimal: f64 = f[8].trim().parse().unwrap();
    let map = d.join("maps/arena.map");
    for algo in ["astar", "dijkstra", "jps"] {
        let o = sweeper(&[
            "plan",
            map.to_str().unwrap(),
            "--from-px",
            &format!("{},{}", f[4], f[5]),
            "--to-px",
            &format!("{},{}", f[6], f[7]),
            "--algo",
            algo,
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let len = v["length_cells"].as_f64().unwrap();
        assert!((len - optimal).abs() < 1e-4, "{algo}: {len} vs {optimal}");
        // 1 m per cell on Moving AI maps.
        assert!((v["length_m"].as_f64().unwrap() - len).abs() < 1e-9);
        assert!(v["expanded"].as_u64().unwrap() > 0);
        let px = v["path_px"].as_array().unwrap();
        let pm = v["path_m"].as_array().unwrap();
        assert_eq!(px.len(), pm.len());
        assert_eq!(px[0][0].as_u64().unwrap().to_string(), f[4]);
        assert_eq!(px[0][1].as_u64().unwrap().to_string(), f[5]);
        let last = &px[px.len() - 1];
        assert_eq!(last[0].as_u64().unwrap().to_string(), f[6]);
        assert_eq!(last[1].as_u64().unwrap().to_string(), f[7]);
    }
}

#[test]
fn thesis_experiment_is_planned_and_drawn() {
    let map = repo().join("maps/conference_room.yaml");
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("path.png");
    let csv = dir.path().join("path.csv");
    let o = sweeper(&[
        "plan",
        map.to_str().unwrap(),
        "--from-px",
        "100,50",
        "--to-px",
        "200,150",
        "--heuristic",
        "thesis",
        "-o",
        png.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // 5 cm cells: at least the straight line of 100·√2 cells.
    let len_m = v["length_m"].as_f64().unwrap();
    assert!(len_m >= 100.0 * 2f64.sqrt() * 0.05 - 1e-9, "{len_m}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // The path CSV: header, then one x,y,yaw line per pose of the path,
    // the same poses as the JSON's path_m.
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("x,y,yaw\n"));
    assert_eq!(
        text.lines().count() - 1,
        v["path_px"].as_array().unwrap().len()
    );
    for (line, p) in text.lines().skip(1).zip(v["path_m"].as_array().unwrap()) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f.len(), 3, "{line}");
        assert!((f[0] - p[0].as_f64().unwrap()).abs() < 1e-6, "{line}");
        assert!((f[1] - p[1].as_f64().unwrap()).abs() < 1e-6, "{line}");
    }
    // `eval coverage` reads what `plan --csv` wrote: the same path, so the
    // same length (the JSON's length_m, to the CSV's micrometres).
    let ev = sweeper(&[
        "eval",
        "coverage",
        map.to_str().unwrap(),
        csv.to_str().unwrap(),
        "--robot-radius",
        "0.15",
        "--json",
    ]);
    assert!(ev.status.success(), "{}", stderr(&ev));
    let e: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    let planned = v["length_m"].as_f64().unwrap();
    let read_back = e["path_length_m"].as_f64().unwrap();
    assert!(
        (read_back - planned).abs() < 1e-4,
        "{read_back} vs {planned}"
    );
    assert!(e["coverage"].as_f64().unwrap() > 0.0);
    // World coordinates: pixel (100, 50) is x = 5.025 m.
    assert!((v["path_m"][0][0].as_f64().unwrap() - 5.025).abs() < 1e-9);

    // The same end points in world metres, for a robot of 0.18 m radius on
    // the inflated costmap, shortened: found, and not shorter than the
    // grid path on the bare map (clearance costs length).
    let pm = v["path_m"].as_array().unwrap();
    let xy =
        |p: &serde_json::Value| format!("{},{}", p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    let o = sweeper(&[
        "plan",
        map.to_str().unwrap(),
        "--from",
        &xy(&pm[0]),
        "--to",
        &xy(&pm[pm.len() - 1]),
        "--robot-radius",
        "0.18",
        "--snap",
        "0.5",
        "--shorten",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(r["path_px"].as_array().unwrap().len() >= 2);
    assert!(r["length_m"].as_f64().unwrap() >= 100.0 * 2f64.sqrt() * 0.05 - 0.1);
}

#[test]
fn bad_requests_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("wall.map");
    std::fs::write(
        &map,
        "type octile\nheight 3\nwidth 5\nmap\n..@..\n..@..\n..@..\n",
    )
    .unwrap();
    let m = map.to_str().unwrap();
    // Goal inside the wall: named, with where, and --snap suggested.
    let o = sweeper(&["plan", m, "--from-px", "0,0", "--to-px", "2,1"]);
    assert_fails(&o, &["goal", "pixel (2, 1)", "--snap"]);
    // Snapping moves it out of the wall.
    let o = sweeper(&[
        "plan",
        m,
        "--from-px",
        "0,0",
        "--to-px",
        "2,1",
        "--snap",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Unreachable: the wall splits the map.
    let o = sweeper(&["plan", m, "--from-px", "0,0", "--to-px", "4,2"]);
    assert_fails(&o, &["no path"]);
    // Outside the map, and NaN.
    let o = sweeper(&["plan", m, "--from-px", "9,0", "--to-px", "4,2"]);
    assert_fails(&o, &["outside"]);
    let o = sweeper(&["plan", m, "--from", "NaN,1", "--to-px", "4,2"]);
    assert_fails(&o, &["finite"]);
    let o = sweeper(&["plan", m, "--from", "-3,1", "--to-px", "4,2"]);
    assert_fails(&o, &["outside"]);
    // JPS on a costmap is refused clearly.
    let o = sweeper(&[
        "plan",
        m,
        "--from-px",
        "0,0",
        "--to-px",
        "1,2",
        "--algo",
        "jps",
        "--robot-radius",
        "0.1",
        "--cost-weight",
        "2",
    ]);
    assert_fails(&o, &["jump point search"]);
    // A missing map file is named.
    let o = sweeper(&[
        "plan",
        "/nonexistent/x.map",
        "--from-px",
        "0,0",
        "--to-px",
        "1,1",
    ]);
    assert_fails(&o, &["/nonexistent/x.map"]);
}

#[test]
fn bench_scen_reads_the_2011_format_and_compares_at_two_decimals() {
    // A 6 × 5 map with a wall; lengths from the cost model of the benchmark
    // (straight 1, diagonal √2, no corner cutting), printed to two decimals
    // as the 2011 release prints them.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tiny.map"),
        "type octile\nheight 5\nwidth 6\nmap\n......\n..@...\n..@...\n..@...\n......\n",
    )
    .unwrap();
    let scen = dir.path().join("tiny.map.scen");
    let write = |lines: &[(usize, usize, usize, usize, f64)]| {
        let mut t = String::from("version 1.0\n");
        for (i, &(sx, sy, gx, gy, l)) in lines.iter().enumerate() {
            t += &format!("{i} maps/tiny.map 6 5 {sx} {sy} {gx} {gy} {l:.2}\n");
        }
        std::fs::write(&scen, t).unwrap();
    };
    // (1,2) -> (3,2) goes round the wall's end through (2,0): no diagonal
    // may cut the wall's corner, so 6 straight steps.
    let good = [
        (0, 0, 5, 0, 5.0),
        (0, 0, 0, 4, 4.0),
        (0, 0, 1, 1, std::f64::consts::SQRT_2),
        (1, 2, 3, 2, 6.0),
    ];
    write(&good);
    let o = sweeper(&[
        "bench",
        "scen",
        scen.to_str().unwrap(),
        "--algo",
        "astar,jps",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["queries"].as_u64(), Some(4));
    for r in v["results"].as_array().unwrap() {
        assert_eq!(r["mismatches"].as_u64(), Some(0), "{r}");
    }
    // One hundredth off is still a match at two decimals; two are not.
    let mut off = good;
    off[3].4 += 0.01;
    write(&off);
    let o = sweeper(&["bench", "scen", scen.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    off[3].4 += 0.01;
    write(&off);
    let o = sweeper(&["bench", "scen", scen.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("mismatch"), "{}", stderr(&o));
}

#[test]
fn bench_scen_checks_lengths_and_compares_with_pathfinding() {
    let Some(d) = movingai() else { return };
    let scen = d.join("scen/arena.map.scen");
    let mut args = vec![
        "bench",
        "scen",
        scen.to_str().unwrap(),
        "--algo",
        "astar,dijkstra,jps",
        "--json",
    ];
    if cfg!(feature = "bench-peers") {
        args.extend(["--vs", "pathfinding"]);
    }
    let o = sweeper(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["queries"].as_u64(), Some(160));
    let rows = v["results"].as_array().unwrap();
    assert_eq!(
        rows.len(),
        if cfg!(feature = "bench-peers") { 4 } else { 3 }
    );
    for r in rows {
        assert_eq!(r["mismatches"].as_u64(), Some(0), "{r}");
        assert!(r["expanded"].as_u64().unwrap() > 0);
        if cfg!(feature = "bench-peers") {
            assert!(r.get("speedup_vs_peer").is_some());
        }
    }

    // A scenario whose stated optimum is wrong is reported as a mismatch.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.map.scen");
    let maps = d.join("maps");
    std::fs::write(&bad, "version 1\n0\tarena.map\t49\t49\t1\t11\t1\t12\t2\n").unwrap();
    let o = sweeper(&[
        "bench",
        "scen",
        bad.to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mismatch"), "{}", stderr(&o));
}

/// Argument and file errors of `bench scen`, on a map made here (they need
/// no ../shared data): the peer without the feature that builds it in, a
/// malformed scenario line, a scenario whose map size disagrees with the map.
#[test]
fn bench_scen_refuses_a_missing_peer_a_malformed_line_and_a_size_mismatch() {
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    std::fs::write(
        maps.join("tiny.map"),
        "type octile\nheight 5\nwidth 6\nmap\n......\n..@...\n..@...\n..@...\n......\n",
    )
    .unwrap();
    let scen = dir.path().join("tiny.map.scen");
    let run = |text: &str, extra: &[&str]| {
        std::fs::write(&scen, text).unwrap();
        let mut args = vec![
            "bench",
            "scen",
            scen.to_str().unwrap(),
            "--maps",
            maps.to_str().unwrap(),
        ];
        args.extend(extra);
        sweeper(&args)
    };
    let good = "version 1\n0\ttiny.map\t6\t5\t0\t0\t5\t0\t5.00\n";
    let o = run(good, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The peer is in the binary only with the `bench-peers` feature
    // (`cargo test --release -p sweeper --features bench-peers`); without
    // it, asking for it is one clear error.
    if !cfg!(feature = "bench-peers") {
        let o = run(good, &["--vs", "pathfinding"]);
        assert_fails(&o, &["--vs pathfinding", "--features bench-peers"]);
    }
    let o = run("version 1\n0\ttiny.map\t6\t5\t1\n", &[]);
    assert_fails(&o, &["tiny.map.scen", "line 2"]);
    let o = run("version 1\n0\ttiny.map\t7\t5\t0\t0\t5\t0\t5.00\n", &[]);
    assert_fails(&o, &["7×5", "6×5"]);
}
