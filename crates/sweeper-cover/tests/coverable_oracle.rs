//! The coverable floor and the coverage of a plan, against sweeper-testkit's
//! brute-force oracle, on rooms made here whose walls no smoothing changes
//! (a rectangle, and a rectangle with a square pillar and an alcove): there
//! the library and the oracle must agree cell for cell, whatever the
//! definition's fine print (issue 15) says about smoothed maps.

use sweeper_cover::cspace::build_space;
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};
use sweeper_testkit::oracle::coverage::{coverable, coverage, Start};
use sweeper_testkit::oracle::Grid;

/// A `w` × `h` grid of 5 cm cells, occupied except the given free
/// rectangles (columns c0..c1, rows r0..r1) minus the occupied ones.
fn room(w: usize, h: usize, free: &[[usize; 4]], blocks: &[[usize; 4]]) -> OccupancyGrid {
    let mut g =
        OccupancyGrid::new(w, h, 0.05, Pose2::new(-1.0, 2.0, 0.0), CellState::Occupied).unwrap();
    for (rects, state) in [(free, CellState::Free), (blocks, CellState::Occupied)] {
        for &[c0, c1, r0, r1] in rects {
            for row in r0..r1 {
                for col in c0..c1 {
                    g.set(GridCell { col, row }, state);
                }
            }
        }
    }
    g
}

fn plain(g: &OccupancyGrid) -> (Grid, Vec<bool>) {
    let o = g.origin();
    let grid = Grid {
        width: g.width(),
        height: g.height(),
        resolution_m: g.resolution_m(),
        origin: (o.x, o.y),
    };
    (
        grid,
        g.cells().iter().map(|&c| c == CellState::Free).collect(),
    )
}

fn rooms() -> Vec<(&'static str, OccupancyGrid)> {
    vec![
        ("rectangle", room(100, 70, &[[3, 97, 3, 67]], &[])),
        (
            "pillar and alcove",
            room(
                120,
                90,
                &[[3, 117, 3, 70], [40, 70, 70, 87]],
                &[[55, 65, 30, 40]],
            ),
        ),
    ]
}

#[test]
fn coverable_floor_equals_the_oracles_cell_for_cell() {
    for (name, grid) in rooms() {
        let cfg = CoverConfig::default();
        let space = build_space(&grid, &cfg, None).unwrap();
        let (g, free) = plain(&grid);
        let o = coverable(
            &g,
            &free,
            cfg.robot_radius_m,
            cfg.tool_radius_m,
            Start::Largest,
        );
        assert_eq!(
            space.cspace.data, o.reachable,
            "{name}: configuration space"
        );
        let diff = (0..g.len())
            .filter(|&i| space.coverable.data[i] != o.coverable[i])
            .count();
        let show: Vec<(usize, usize, bool)> = (0..g.len())
            .filter(|&i| space.coverable.data[i] != o.coverable[i])
            .take(12)
            .map(|i| (i % g.width, i / g.width, space.coverable.data[i]))
            .collect();
        assert_eq!(
            diff, 0,
            "{name}: {diff} coverable cells differ, first (col, row, library says coverable): {show:?}"
        );
    }
}

#[test]
fn plan_coverage_reports_the_oracles_coverage_of_its_path() {
    for (name, grid) in rooms() {
        let cfg = CoverConfig::default();
        let plan = plan_coverage(&grid, &cfg, None).unwrap();
        let pts: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
        let (g, free) = plain(&grid);
        let o = coverage(
            &g,
            &free,
            cfg.robot_radius_m,
            cfg.tool_radius_m,
            Start::Largest,
            &pts,
        );
        let m = &plan.metrics;
        assert!(
            (m.coverage - o.fraction()).abs() <= 1e-9,
            "{name}: library {:.5}, oracle {:.5}",
            m.coverage,
            o.fraction()
        );
        assert!(
            o.fraction() >= 0.998,
            "{name}: oracle coverage {:.4}",
            o.fraction()
        );
    }
}
