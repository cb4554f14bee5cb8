//! `--route around` in rooms whose pillars pinch the space at the loop's
//! offset: the loop must still go around the room, not around one pocket.

use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::{NoiseConfig, SensorConfig, SimConfig, World};

const RES: f64 = 0.05;

/// A regular hexagonal room (circumradius `r_m`, flat top and bottom) with a
/// 3 × 3 grid of square pillars (`pillar_m` wide, `spacing_m` apart) in its
/// middle. Returns the world and a test for "inside the hexagon".
fn hex_room(r_m: f64, spacing_m: f64, pillar_m: f64) -> (World, impl Fn(f64, f64) -> bool) {
    let n = ((2.0 * r_m + 1.0) / RES).ceil() as usize;
    let c = n as f64 * RES / 2.0;
    let in_hex = move |x: f64, y: f64| {
        let (dx, dy) = ((x - c).abs(), (y - c).abs());
        dy <= r_m * 3f64.sqrt() / 2.0 && 3f64.sqrt() * dx + dy <= 3f64.sqrt() * r_m
    };
    let mut g = OccupancyGrid::new(n, n, RES, Pose2::IDENTITY, CellState::Occupied).unwrap();
    for row in 0..n {
        for col in 0..n {
            let (x, y) = ((col as f64 + 0.5) * RES, (row as f64 + 0.5) * RES);
            let pillar = [-1.0, 0.0, 1.0].iter().any(|&i| {
                [-1.0, 0.0, 1.0].iter().any(|&j| {
                    (x - c - i * spacing_m).abs() < pillar_m / 2.0
                        && (y - c - j * spacing_m).abs() < pillar_m / 2.0
                })
            });
            if in_hex(x, y) && !pillar {
                g.cells_mut()[row * n + col] = CellState::Free;
            }
        }
    }
    (World::from_grid(&g, None).unwrap(), in_hex)
}

/// Distance from (x, y) inside the hexagon to its boundary.
fn to_hex_edge(x: f64, y: f64, c: f64, r_m: f64) -> f64 {
    let (dx, dy) = ((x - c).abs(), (y - c).abs());
    let apothem = r_m * 3f64.sqrt() / 2.0;
    // Flat top/bottom edge, and the slanted edges (normal (√3/2, 1/2)).
    (apothem - dy).min(apothem - (3f64.sqrt() / 2.0 * dx + 0.5 * dy))
}

#[test]
fn around_a_pillared_hexagonal_room_drives_its_perimeter() {
    // 6 m across, pillars 0.3 m wide every 1.5 m: pillar to pillar and
    // pillar to wall are under twice the 0.6 m offset, so no space at the
    // offset goes around the room (the old loop drove 2 m around a pocket).
    let r_m = 3.0;
    let (world, in_hex) = hex_room(r_m, 1.5, 0.3);
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    assert!(route.closed);
    // The hexagon at 0.6 m inside the walls has a perimeter of
    // 6 · (r − 0.6 / (√3/2)) ≈ 13.8 m.
    let inner_perimeter = 6.0 * (r_m - AROUND_OFFSET_M / (3f64.sqrt() / 2.0));
    let len = route.length_m();
    assert!(
        len > 0.8 * inner_perimeter && len < 2.0 * inner_perimeter,
        "loop of {len:.1} m, the room's offset perimeter is {inner_perimeter:.1} m"
    );
    let cfg = SimConfig {
        noise: NoiseConfig::preset("kobuki").unwrap(),
        sensor: SensorConfig::None,
        ..SimConfig::default()
    };
    let run = record(world.clone(), route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    assert_eq!(run.bumps, 0, "the loop hits a pillar or a wall");
    assert!(
        run.distance_m > 0.8 * inner_perimeter,
        "drove {:.1} m",
        run.distance_m
    );
    // The perimeter band: floor cells between the body radius and 1 m from
    // the walls, clear of the pillars. Most must be passed within 0.6 m.
    let c = world.width() as f64 * RES / 2.0;
    let mut band = 0usize;
    let mut passed = 0usize;
    for row in 0..world.height() {
        for col in 0..world.width() {
            let (x, y) = world.cell_center(col, row);
            let d = to_hex_edge(x, y, c, r_m);
            if !in_hex(x, y) || !(0.2..=1.0).contains(&d) || !world.disc_is_free(x, y, 0.2) {
                continue;
            }
            band += 1;
            if run
                .truth
                .iter()
                .any(|(_, p)| (p.x - x).hypot(p.y - y) < AROUND_OFFSET_M)
            {
                passed += 1;
            }
        }
    }
    let share = passed as f64 / band as f64;
    assert!(
        share > 0.8,
        "passed {:.0} % of the perimeter band",
        100.0 * share
    );
}

#[test]
fn pillars_far_from_the_walls_keep_the_full_offset() {
    // 10 m across with pillars every 2 m: the space at the offset already
    // goes around the room, so the loop keeps 0.6 m from everything.
    let (world, _) = hex_room(5.0, 2.0, 0.3);
    let route = plan_around(&world, AROUND_OFFSET_M).unwrap();
    for &(x, y) in &route.points {
        assert!(
            world.disc_is_free(x, y, AROUND_OFFSET_M - 0.05),
            "({x}, {y})"
        );
    }
    assert!(route.length_m() > 0.8 * 6.0 * (5.0 - AROUND_OFFSET_M / (3f64.sqrt() / 2.0)));
}
