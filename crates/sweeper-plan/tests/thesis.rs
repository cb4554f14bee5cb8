//! The thesis experiment: A* from pixel (100, 50) to (200, 150) on the
//! conference-room map the simulator ships (maps/conference_room.yaml, 5 cm
//! cells), with the default octile heuristic and with the thesis's eq. 3.16.

use std::path::Path;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::Pixel;
use sweeper_plan::{Algorithm, GridPlanner, Heuristic, PlannerConfig};

#[test]
fn conference_room_100_50_to_200_150() {
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let grid = load_map(&map, &LoadOptions::default()).unwrap();
    let a = grid.pixel_to_cell(Pixel { col: 100, row: 50 }).unwrap();
    let b = grid.pixel_to_cell(Pixel { col: 200, row: 150 }).unwrap();

    // On the map as is.
    let mut p = GridPlanner::from_grid(&grid, PlannerConfig::default()).unwrap();
    let astar = p.plan(a, b, Algorithm::AStar(Heuristic::Octile)).unwrap();
    let dijkstra = p.plan(a, b, Algorithm::Dijkstra).unwrap();
    let jps = p.plan(a, b, Algorithm::Jps).unwrap();
    let thesis = p.plan(a, b, Algorithm::AStar(Heuristic::Thesis)).unwrap();
    assert!((astar.length_cells - dijkstra.length_cells).abs() < 1e-9);
    assert!((astar.length_cells - jps.length_cells).abs() < 1e-9);
    // Never shorter than the straight line, never shorter than optimal.
    assert!(astar.length_cells >= 100.0 * std::f64::consts::SQRT_2 - 1e-9);
    assert!(thesis.length_cells >= astar.length_cells - 1e-9);
    assert!(astar.expanded < dijkstra.expanded);
    eprintln!(
        "thesis experiment: A* {:.3} m ({} expanded), Dijkstra {} expanded, JPS {} expanded, eq. 3.16 {:.3} m ({} expanded)",
        astar.length_cells * grid.resolution_m(),
        astar.expanded,
        dijkstra.expanded,
        jps.expanded,
        thesis.length_cells * grid.resolution_m(),
        thesis.expanded
    );

    // For the Kobuki on the inflated costmap: clear of walls, not shorter.
    let cm = Costmap::from_grid(&grid, &CostmapConfig::default()).unwrap();
    let mut rp = GridPlanner::from_costmap(&cm, PlannerConfig::default()).unwrap();
    assert!(
        rp.is_passable(a) && rp.is_passable(b),
        "both ends clear of walls"
    );
    let robot = rp.plan(a, b, Algorithm::AStar(Heuristic::Octile)).unwrap();
    assert!(robot.length_cells >= astar.length_cells - 1e-9);
    for c in &robot.cells {
        assert!(
            cm.get(*c).unwrap() < 253,
            "robot path enters inscribed cell {c:?}"
        );
    }
}
