//! The thesis-like conference room (maps/conference_room.yaml) with the
//! Kobuki (radius 0.177 m, Kobuki datasheet): the boustrophedon plan keeps
//! BENCHMARKS.md's coverage-table row (6 cells, coverage 1.000 by the
//! testkit's oracle, 335.3 m, 712 turns, repeat 0.315) and is collision-free
//! by the oracle; the spiral pattern covers it too.

mod common;

use common::{check_plan, Claim};
use std::path::Path;
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::io::{load_map, LoadOptions};

/// BENCHMARKS.md's coverage table, the conference-room row.
const CLAIM: Claim = Claim {
    map: "conference room",
    cells: 6,
    coverage: 1.000,
    repeat: 0.315,
    length_m: 335.3,
    turns: 712,
};

/// BENCHMARKS.md's coverage table, conference-room row: 6 cells, oracle
/// coverage 1.000 (≥ 0.998), 335.3 m (± 2 %), 712 turns (± 5 %), repeat
/// 0.315 (± 0.02), no segment within the robot radius of an obstacle.
#[test]
fn conference_room_plan_keeps_its_benchmarks_row() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let cfg = CoverConfig {
        robot_radius_m: 0.177,
        tool_radius_m: 0.177,
        ..Default::default()
    };
    let (m, oracle, mut bad) = check_plan(CLAIM.map, &grid, &cfg, 0.998);
    bad.extend(CLAIM.broken_by(&m, oracle));
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

/// The spiral pattern (`--pattern spiral`) covers the room (≥ 0.99 by the
/// planner's own metric), stays in its configuration space, and
/// over a third of its path points are cleaning rings (not detours).
#[test]
fn conference_room_spiral_covers_it_without_collisions() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let cfg = CoverConfig {
        robot_radius_m: 0.177,
        tool_radius_m: 0.177,
        pattern: sweeper_cover::Pattern::Spiral,
        ..Default::default()
    };
    let plan = plan_coverage(&grid, &cfg, None).unwrap();
    let m = &plan.metrics;
    assert!(m.coverage >= 0.99, "{}", m.coverage);
    assert_eq!(m.segments_in_collision, 0);
    // The cleaning rings make up a large share of the path (not only
    // sweep-up detours).
    let lane_pts = plan
        .kinds
        .iter()
        .filter(|k| **k == sweeper_cover::SegmentKind::Lane)
        .count();
    assert!(
        lane_pts > plan.kinds.len() / 3,
        "{lane_pts} of {}",
        plan.kinds.len()
    );
}
