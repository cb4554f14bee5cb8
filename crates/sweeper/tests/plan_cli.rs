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
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("x_m,y_m,yaw_rad,col_px,row_px\n"));
    assert_eq!(
        text.lines().count() - 1,
        v["path_px"].as_array().unwrap().len()
    );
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
fn bench_scen_checks_lengths_and_compares_with_pathfinding() {
    let Some(d) = movingai() else { return };
    let scen = d.join("scen/arena.map.scen");
    let o = sweeper(&[
        "bench",
        "scen",
        scen.to_str().unwrap(),
        "--algo",
        "astar,dijkstra,jps",
        "--vs",
        "pathfinding",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["queries"].as_u64(), Some(160));
    let rows = v["results"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        assert_eq!(r["mismatches"].as_u64(), Some(0), "{r}");
        assert!(r["expanded"].as_u64().unwrap() > 0);
        assert!(r.get("speedup_vs_peer").is_some());
    }

    // A malformed scenario file and one whose map size disagrees.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.map.scen");
    std::fs::write(&bad, "version 1\n0\tarena.map\t49\t49\t1\n").unwrap();
    let maps = d.join("maps");
    let o = sweeper(&[
        "bench",
        "scen",
        bad.to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
    ]);
    assert_fails(&o, &["bad.map.scen", "line 2"]);
    std::fs::write(&bad, "version 1\n0\tarena.map\t50\t49\t1\t1\t2\t2\t1\n").unwrap();
    let o = sweeper(&[
        "bench",
        "scen",
        bad.to_str().unwrap(),
        "--maps",
        maps.to_str().unwrap(),
    ]);
    assert_fails(&o, &["50×49", "49×49"]);
    // A scenario whose stated optimum is wrong is reported as a mismatch.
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
