//! Whole-map coverage on the ipa_coverage_planning test maps (Bormann et al.
//! ICRA 2018) at ipa's evaluation settings (robot and tool radius 0.3 m):
//! coverage ≥ 0.995 of the coverable floor (issue 15, item 6: the map as
//! given, no smoothing), every segment collision-free, and paths no longer
//! than ipa's boustrophedon explorer's where ../shared/README.md lists them
//! — all checked by a brute-force oracle (tests/oracle), independently of the
//! planner's own metrics.

mod oracle;

use std::path::{Path, PathBuf};
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::{CellState, OccupancyGrid};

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
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps/ipa");
    if d.is_dir() {
        Some(d)
    } else {
        eprintln!("SKIP: {} not found", d.display());
        None
    }
}

/// Independent collision check: samples every segment every 0.1 cell and
/// tests, by brute force over the neighbourhood, that no non-free cell centre
/// is within `radius_m` of the sample's cell centre. Returns the first bad
/// segment.
pub fn first_collision(grid: &OccupancyGrid, pts: &[(f64, f64)], radius_m: f64) -> Option<usize> {
    let res = grid.resolution_m();
    let reach = (radius_m / res).ceil() as i64 + 1;
    let mut memo = vec![0u8; grid.width() * grid.height()]; // 0 unknown, 1 ok, 2 bad
    let mut ok_cell = |col: usize, row: usize| -> bool {
        let i = row * grid.width() + col;
        if memo[i] == 0 {
            let mut good = grid.cells()[i] == CellState::Free;
            'outer: for dr in -reach..=reach {
                for dc in -reach..=reach {
                    let (c, r) = (col as i64 + dc, row as i64 + dr);
                    let blocked = !grid.contains(c, r)
                        || grid.cells()[r as usize * grid.width() + c as usize] != CellState::Free;
                    let d_m = ((dc * dc + dr * dr) as f64).sqrt() * res;
                    if blocked && d_m <= radius_m + 1e-9 {
                        good = false;
                        break 'outer;
                    }
                }
            }
            memo[i] = if good { 1 } else { 2 };
        }
        memo[i] == 1
    };
    for (s, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let len_cells = ((b.0 - a.0).hypot(b.1 - a.1)) / res;
        let n = (len_cells / 0.1).ceil().max(1.0) as usize;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            match grid.world_to_cell(x, y) {
                Some(c) if ok_cell(c.col, c.row) => {}
                _ => return Some(s),
            }
        }
    }
    None
}

fn check_map(dir: &Path, name: &str) {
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
    let o = oracle::score(&grid, &pts, cfg.robot_radius_m, cfg.tool_radius_m);
    eprintln!(
        "    oracle: coverage {:.4} of {} cells, {} segments within the robot radius of an obstacle",
        o.coverage, o.coverable, o.colliding_segments
    );
    eprintln!(
        "    library coverable {} cells",
        plan.space.coverable.count()
    );
    if let Some(s) = first_collision(&grid, &pts, cfg.robot_radius_m) {
        panic!(
            "{name}: segment {s} {:?} -> {:?} ({:?}) collides",
            pts[s],
            pts[s + 1],
            plan.kinds[s + 1]
        );
    }
    assert_eq!(o.colliding_segments, 0, "{name}: segments near obstacles");
    assert_eq!(m.segments_in_collision, 0, "{name}");
    assert!(
        o.coverage >= 0.995,
        "{name}: oracle coverage {}",
        o.coverage
    );
    assert!(
        (m.coverage - o.coverage).abs() < 1e-3,
        "{name}: planner reports {}, oracle {}",
        m.coverage,
        o.coverage
    );
    if let Some(&(_, peer)) = PEER_LENGTH_M.iter().find(|(n, _)| *n == name) {
        assert!(
            m.path_length_m <= peer,
            "{name}: {:.1} m, ipa_coverage_planning {peer} m",
            m.path_length_m
        );
    }
}

#[test]
fn ipa_floor_plans_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    for name in MAPS {
        check_map(&dir, name);
    }
}

#[test]
fn ipa_furnished_maps_are_covered_without_collisions() {
    let Some(dir) = ipa_dir() else { return };
    for name in MAPS {
        check_map(&dir, &format!("{name}_furnitures"));
    }
}
