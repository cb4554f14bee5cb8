//! Whole-map coverage on the ipa_coverage_planning test maps (Bormann et al.
//! ICRA 2018) at ipa's evaluation settings (robot and tool radius 0.3 m):
//! coverage ≥ 0.995 of the coverable floor (issue 15, item 6: the map as
//! given, no smoothing), every segment collision-free, and paths no longer
//! than ipa's boustrophedon explorer's where ../shared/README.md lists them
//! — all checked by the testkit's brute-force oracles, independently of the
//! planner's own metrics.

use std::path::{Path, PathBuf};
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::{CellState, OccupancyGrid};
use sweeper_testkit::oracle::collision::colliding_segments;
use sweeper_testkit::oracle::coverage::{coverage, Start};
use sweeper_testkit::oracle::Grid;

const MAPS: [&str; 10] = [
    "lab_ipa",
    "lab_a_scan",
    "lab_b_scan",
    "lab_c_scan",
    "Freiburg52_scan",
    "Freiburg79_scan",
    "office_a",
    "office_b",
    "office_c",
    "office_d",
];

/// ipa_coverage_planning's boustrophedon path lengths (m) measured at its
/// default parameters (../shared/README.md).
const PEER_LENGTH_M: [(&str, f64); 3] = [
    ("lab_ipa", 976.0),
    ("lab_c_scan", 1033.0),
    ("Freiburg52_scan", 1042.0),
];

fn ipa_dir() -> Option<PathBuf> {
    sweeper_testkit::shared_data("maps/ipa")
}

/// The map as the oracles take it: plain geometry and a free mask, cropped
/// to the free cells' bounding box plus a margin wider than the robot
/// radius (nothing outside can be covered or come within the radius of a
/// path through free cells; the brute-force oracles cost in proportion to
/// the area).
fn plain(grid: &OccupancyGrid, robot_radius_m: f64) -> (Grid, Vec<bool>) {
    let o = grid.origin();
    assert_eq!(o.yaw, 0.0, "the oracles take unrotated grids");
    let (w, h) = (grid.width(), grid.height());
    let res = grid.resolution_m();
    let is_free = |i: usize| grid.cells()[i] == CellState::Free;
    let (mut c0, mut r0, mut c1, mut r1) = (w, h, 0, 0);
    for i in (0..w * h).filter(|&i| is_free(i)) {
        c0 = c0.min(i % w);
        c1 = c1.max(i % w);
        r0 = r0.min(i / w);
        r1 = r1.max(i / w);
    }
    let m = (robot_radius_m / res).ceil() as usize + 2;
    let (c0, r0) = (c0.saturating_sub(m), r0.saturating_sub(m));
    let (c1, r1) = ((c1 + m).min(w - 1), (r1 + m).min(h - 1));
    let g = Grid {
        width: c1 - c0 + 1,
        height: r1 - r0 + 1,
        resolution_m: res,
        origin: (o.x + c0 as f64 * res, o.y + r0 as f64 * res),
    };
    let mut free = Vec::with_capacity(g.len());
    for r in r0..=r1 {
        free.extend((c0..=c1).map(|c| is_free(r * w + c)));
    }
    (g, free)
}

/// Plans on one map and returns what is wrong with the plan (empty: all
/// checks pass).
fn check_map(dir: &Path, name: &str) -> Vec<String> {
    let path = dir.join(format!("{name}.png"));
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let cfg = CoverConfig::default();
    let plan = plan_coverage(&grid, &cfg, None).unwrap();
    let m = &plan.metrics;
    eprintln!(
        "{name:28} cells {:3} coverage {:.4} repeat {:.3} overlap {:.3} length {:7.1} m turns {:5} {:6.1} ms",
        m.cells, m.coverage, m.repeat_fraction, m.overlap_ratio, m.path_length_m, m.turns, m.compute_ms
    );
    let pts: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    let (g, free) = plain(&grid, cfg.robot_radius_m);
    let obstacle: Vec<bool> = free.iter().map(|&f| !f).collect();
    let cov = coverage(
        &g,
        &free,
        cfg.robot_radius_m,
        cfg.tool_radius_m,
        Start::Near(pts[0].0, pts[0].1),
        &pts,
    );
    let hits = colliding_segments(&g, &obstacle, &pts, cfg.robot_radius_m);
    eprintln!(
        "    oracle: coverage {:.4} of {} cells, {} segments within the robot radius of an obstacle",
        cov.fraction(),
        cov.coverable_cells(),
        hits.len()
    );
    let mut bad = Vec::new();
    if !hits.is_empty() {
        bad.push(format!("{name}: segments {hits:?} near obstacles"));
    }
    if m.segments_in_collision != 0 {
        bad.push(format!(
            "{name}: {} segments leave the configuration space",
            m.segments_in_collision
        ));
    }
    let lib_cells = m.coverable_m2 / (g.resolution_m * g.resolution_m);
    if (lib_cells - cov.coverable_cells() as f64).abs() > 0.001 * lib_cells {
        bad.push(format!(
            "{name}: library counts {lib_cells:.0} coverable cells, oracle {}",
            cov.coverable_cells()
        ));
    }
    let o = cov.fraction();
    if o < 0.995 {
        bad.push(format!("{name}: oracle coverage {o:.4}"));
    }
    if (m.coverage - o).abs() >= 1e-3 {
        bad.push(format!(
            "{name}: planner reports {:.4}, oracle {o:.4}",
            m.coverage
        ));
    }
    if let Some(&(_, peer)) = PEER_LENGTH_M.iter().find(|(n, _)| *n == name) {
        if m.path_length_m > peer {
            bad.push(format!(
                "{name}: {:.1} m, ipa_coverage_planning {peer} m",
                m.path_length_m
            ));
        }
    }
    bad
}

#[test]
fn ipa_floor_plans_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    let bad: Vec<String> = MAPS.iter().flat_map(|name| check_map(&dir, name)).collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn ipa_furnished_maps_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    let bad: Vec<String> = MAPS
        .iter()
        .flat_map(|name| check_map(&dir, &format!("{name}_furnitures")))
        .collect();
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
