//! Optimal lengths on the Moving AI benchmark scenarios in ../shared: the
//! README's "every optimal length reproduced" and BENCHMARKS.md's "every
//! query's length is checked against the scenario file's optimal length".
//! Each path is also walked cell by cell under the benchmark's cost model
//! (no blocked cell, no corner cutting, single moves) and its walked length
//! must be the optimal one too.
//!
//! The default run checks all of lak303d and den312d plus every 25th
//! scenario of every other map with A*, Dijkstra and JPS. The full 12 000+
//! queries run with
//! `cargo test -p sweeper-plan --release --test movingai -- --ignored`.

use std::path::{Path, PathBuf};
use sweeper_map::movingai::read_movingai;
use sweeper_map::{GridCell, OccupancyGrid};
use sweeper_plan::scen::read_scen;
use sweeper_plan::{Algorithm, GridPlanner, Heuristic, PlannerConfig};

fn data() -> Option<PathBuf> {
    sweeper_testkit::shared_data("movingai/scen")?;
    sweeper_testkit::shared_data("movingai")
}

const MAPS: [&str; 8] = [
    "arena",
    "den312d",
    "lak303d",
    "brc202d",
    "Berlin_0_256",
    "maze512-32-0",
    "random512-10-0",
    "8room_000",
];

/// Length of `cells` walked step by step under the benchmark's cost model
/// (../shared/README.md: 8-connected, straight 1, diagonal √2, a diagonal
/// only when both orthogonal neighbours are passable), or why it is not a
/// legal path. Written here, independently of the planner's own count.
fn walk_length(grid: &OccupancyGrid, cells: &[GridCell]) -> Result<f64, String> {
    let mut len = 0.0;
    for (i, w) in cells.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        if !grid.is_free(a) || !grid.is_free(b) {
            return Err(format!("step {i} touches a blocked cell {a:?} -> {b:?}"));
        }
        let dc = b.col as i64 - a.col as i64;
        let dr = b.row as i64 - a.row as i64;
        match (dc.abs(), dr.abs()) {
            (1, 0) | (0, 1) => len += 1.0,
            (1, 1) => {
                let side1 = GridCell {
                    col: b.col,
                    row: a.row,
                };
                let side2 = GridCell {
                    col: a.col,
                    row: b.row,
                };
                if !grid.is_free(side1) || !grid.is_free(side2) {
                    return Err(format!("step {i} cuts a corner {a:?} -> {b:?}"));
                }
                len += std::f64::consts::SQRT_2;
            }
            _ => return Err(format!("step {i} is not a single move {a:?} -> {b:?}")),
        }
    }
    Ok(len)
}

/// Runs every `stride`-th scenario of `map` with the three optimal searches;
/// returns how many queries were checked.
fn check_map(dir: &Path, map: &str, stride: usize) -> usize {
    let grid = read_movingai(&dir.join("maps").join(format!("{map}.map"))).unwrap();
    let scen = read_scen(&dir.join("scen").join(format!("{map}.map.scen"))).unwrap();
    let mut planner = GridPlanner::from_grid(&grid, PlannerConfig::default()).unwrap();
    let mut n = 0;
    for s in scen.iter().step_by(stride) {
        s.check_map(&grid).unwrap();
        let a = grid.pixel_to_cell(s.start).unwrap();
        let b = grid.pixel_to_cell(s.goal).unwrap();
        for algo in [
            Algorithm::AStar(Heuristic::Octile),
            Algorithm::Dijkstra,
            Algorithm::Jps,
        ] {
            let p = planner
                .plan(a, b, algo)
                .unwrap_or_else(|e| panic!("{map} line {}: {algo:?}: {e}", s.line));
            assert!(
                (p.length_cells - s.optimal_length).abs() <= s.tolerance + 1e-9,
                "{map} line {}: {algo:?} length {} but optimal is {}",
                s.line,
                p.length_cells,
                s.optimal_length
            );
            assert!((p.cost - p.length_cells).abs() < 1e-6);
            assert_eq!(p.cells.first(), Some(&a));
            assert_eq!(p.cells.last(), Some(&b));
            let walked = walk_length(&grid, &p.cells)
                .unwrap_or_else(|e| panic!("{map} line {}: {algo:?}: {e}", s.line));
            assert!(
                (walked - s.optimal_length).abs() <= s.tolerance + 1e-9,
                "{map} line {}: {algo:?} walks {walked} but optimal is {}",
                s.line,
                s.optimal_length
            );
        }
        n += 1;
    }
    n
}

#[test]
fn whole_maps_and_a_sample_of_every_other_are_optimal() {
    let Some(dir) = data() else { return };
    let mut total = 0;
    for map in MAPS {
        let stride = if map == "lak303d" || map == "den312d" {
            1
        } else {
            25
        };
        total += check_map(&dir, map, stride);
    }
    assert!(total > 1500, "only {total} scenarios checked");
}

#[test]
#[ignore = "all 12 000+ scenarios; run in --release"]
fn every_scenario_of_every_map_is_optimal() {
    let Some(dir) = data() else { return };
    let total: usize = MAPS.iter().map(|m| check_map(&dir, m, 1)).sum();
    assert!(total > 12_000, "only {total} scenarios checked");
}
