//! The mission's map agreement against sweeper-testkit's independent
//! oracle: the same counts (cells both maps call known, falsely occupied,
//! falsely free) on maps that match the true room, and on a coarser,
//! shifted, partly unknown and partly wrong map reaching past the world.

use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};
use sweeper_mission::eval::map_agreement;
use sweeper_sim::worlds::builtin;
use sweeper_sim::World;
use sweeper_testkit::oracle::agreement::{agreement, Agreement, Known};
use sweeper_testkit::oracle::Grid;

fn plain(g: &OccupancyGrid) -> (Grid, Vec<Known>) {
    let o = g.origin();
    assert_eq!(o.yaw, 0.0, "the oracle takes unrotated grids");
    let grid = Grid {
        width: g.width(),
        height: g.height(),
        resolution_m: g.resolution_m(),
        origin: (o.x, o.y),
    };
    let cells = g
        .cells()
        .iter()
        .map(|c| match c {
            CellState::Free => Known::Free,
            CellState::Occupied => Known::Occupied,
            CellState::Unknown => Known::Unknown,
        })
        .collect();
    (grid, cells)
}

/// The oracle's counts; the simulator counts cells beyond its grid as
/// blocked, so the oracle is told the same.
fn oracle(map: &OccupancyGrid, world: &World) -> Agreement {
    let (eg, e) = plain(map);
    let (tg, t) = plain(world.grid());
    agreement(&eg, &e, &tg, &t, Known::Occupied)
}

#[test]
fn the_shipped_map_agrees_with_the_room_on_every_cell_as_the_oracle_counts() {
    let world = builtin("conference_room").unwrap();
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../maps/conference_room.yaml"
    );
    let map = load_map(std::path::Path::new(path), &LoadOptions::default()).unwrap();
    let lib = map_agreement(&map, &world);
    let o = oracle(&map, &world);
    assert_eq!(o.both_known, map.len());
    assert_eq!(o.equal, map.len());
    assert_eq!(
        (lib.both_known, lib.false_occupied, lib.false_free),
        (o.both_known, o.false_occupied, o.false_free)
    );
    assert_eq!(lib.fraction(), 1.0);
}

#[test]
fn a_shifted_coarse_partly_wrong_map_gets_the_oracles_counts() {
    let world = builtin("conference_room").unwrap();
    let truth = world.grid();
    // 7 cm cells from (-0.37, -0.21): not aligned with the world's 5 cm
    // grid, and reaching 0.5 m past it on every side.
    let (res, ox, oy) = (0.07, -0.37, -0.21);
    let w = ((truth.width_m() + 0.87) / res).ceil() as usize;
    let h = ((truth.height_m() + 0.71) / res).ceil() as usize;
    let mut map =
        OccupancyGrid::new(w, h, res, Pose2::new(ox, oy, 0.0), CellState::Unknown).unwrap();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % 100
    };
    for row in 0..h {
        for col in 0..w {
            let cell = GridCell { col, row };
            let (x, y) = map.cell_center(cell);
            let t = truth
                .world_to_cell(x, y)
                .and_then(|c| truth.get(c))
                .unwrap_or(CellState::Occupied);
            let s = match next() {
                0..=19 => CellState::Unknown,
                20..=27 => CellState::Free,
                28..=33 => CellState::Occupied,
                _ => t,
            };
            map.set(cell, s);
        }
    }
    let lib = map_agreement(&map, &world);
    let o = oracle(&map, &world);
    eprintln!("library {lib:?}, oracle {o:?}");
    assert!(o.false_free > 100 && o.false_occupied > 100, "{o:?}");
    assert!(o.both_known > w * h / 2, "{o:?}");
    assert_eq!(
        (lib.both_known, lib.false_occupied, lib.false_free),
        (o.both_known, o.false_occupied, o.false_free)
    );
    assert!((lib.fraction() - o.fraction()).abs() < 1e-12);
}
