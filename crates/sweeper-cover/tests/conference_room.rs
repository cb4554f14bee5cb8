//! The thesis-like conference room (maps/conference_room.yaml) with the
//! Kobuki (radius 0.177 m, Kobuki datasheet): a handful of cells (≤ 8; the
//! thesis got 4), coverage
//! ≥ 0.99 of the coverable floor, collision-free, repeat fraction reported.

use std::path::Path;
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::io::{load_map, LoadOptions};

#[test]
fn conference_room_with_the_kobuki() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let grid = load_map(&path, &LoadOptions::default()).unwrap();
    let cfg = CoverConfig {
        robot_radius_m: 0.177,
        tool_radius_m: 0.177,
        ..Default::default()
    };
    let plan = plan_coverage(&grid, &cfg, None).unwrap();
    let m = &plan.metrics;
    eprintln!(
        "conference room: cells {} coverage {:.4} repeat_fraction {:.3} length {:.1} m turns {}",
        m.cells, m.coverage, m.repeat_fraction, m.path_length_m, m.turns
    );
    assert!(m.coverage >= 0.99, "{}", m.coverage);
    assert_eq!(m.segments_in_collision, 0);
    // A handful of cells (the thesis got 4): table and chair legs are
    // islands the lanes go around, not critical points splitting cells, and
    // cells merge across critical points while they stay monotone.
    assert!(m.cells >= 2 && m.cells <= 8, "{} cells", m.cells);
    assert!(m.repeat_fraction > 0.0 && m.repeat_fraction < 1.0);
}

#[test]
fn conference_room_spiral_pattern() {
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
