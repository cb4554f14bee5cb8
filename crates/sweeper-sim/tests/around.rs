//! `--route around` in rooms whose pillars pinch the space at the loop's
//! offset (the loop must still go around the room, not around one pocket),
//! and through doors narrower than twice the offset into the rooms behind.

use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sim::record::{record, RecordConfig, Run};
use sweeper_sim::route::{plan_around, plan_around_floor, AROUND_OFFSET_M};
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

/// Share of the cells picked by `band` (by centre) that the run's true
/// trajectory passed within the offset.
fn passed_share(world: &World, run: &Run, band: impl Fn(f64, f64) -> bool) -> f64 {
    let (mut cells, mut passed) = (0usize, 0usize);
    for row in 0..world.height() {
        for col in 0..world.width() {
            let (x, y) = world.cell_center(col, row);
            if !band(x, y) {
                continue;
            }
            cells += 1;
            if run
                .truth
                .iter()
                .any(|(_, p)| (p.x - x).hypot(p.y - y) < AROUND_OFFSET_M)
            {
                passed += 1;
            }
        }
    }
    passed as f64 / cells as f64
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
    let share = passed_share(&world, &run, |x, y| {
        let d = to_hex_edge(x, y, c, r_m);
        in_hex(x, y) && (0.2..=1.0).contains(&d) && world.disc_is_free(x, y, 0.2)
    });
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

/// Two 4 m × 3 m rooms side by side, the wall between them 0.1 m thick
/// with a door `door_m` wide in its middle. Returns the world and the door's
/// centre.
fn two_rooms(door_m: f64) -> (World, (f64, f64)) {
    let (room, wall) = (80usize, 2usize); // cells: 4 m and 0.1 m
    let (w, h) = (2 * room + 3 * wall, 60 + 2 * wall);
    let door = (door_m / RES).round() as usize;
    let (door_r0, door_r1) = (h / 2 - door / 2, h / 2 - door / 2 + door);
    let mut g = OccupancyGrid::new(w, h, RES, Pose2::IDENTITY, CellState::Occupied).unwrap();
    for row in wall..h - wall {
        for col in wall..w - wall {
            let in_wall = (wall + room..2 * wall + room).contains(&col);
            if !in_wall || (door_r0..door_r1).contains(&row) {
                g.cells_mut()[row * w + col] = CellState::Free;
            }
        }
    }
    let door_x = (wall + room + 1) as f64 * RES;
    (
        World::from_grid(&g, None).unwrap(),
        (door_x, h as f64 * RES / 2.0),
    )
}

#[test]
fn around_the_floor_goes_through_a_narrow_door_into_the_next_room() {
    // A 0.8 m door: narrower than twice the 0.6 m offset, so no space at the
    // offset joins the rooms; the room loop alone never enters the second.
    let (world, door) = two_rooms(0.8);
    let one_room = plan_around(&world, AROUND_OFFSET_M).unwrap();
    assert!(
        one_room.points.iter().all(|p| p.0 < door.0)
            || one_room.points.iter().all(|p| p.0 > door.0)
    );
    let route = plan_around_floor(&world, AROUND_OFFSET_M).unwrap();
    assert!(route.closed);
    assert_eq!(route.points.first(), route.points.last());
    // The offset is kept where there is room: only near the door does the
    // route come closer to a wall, and never closer than the body radius
    // plus the margin.
    for &(x, y) in &route.points {
        assert!(
            world.disc_is_free(x, y, 0.2),
            "({x:.2}, {y:.2}) hits the door jamb"
        );
        if !world.disc_is_free(x, y, AROUND_OFFSET_M - 0.05) {
            let to_door = (x - door.0).hypot(y - door.1);
            assert!(
                to_door < 1.0,
                "({x:.2}, {y:.2}) is off the offset {to_door:.2} m from the door"
            );
        }
    }
    let cfg = SimConfig {
        noise: NoiseConfig::preset("kobuki").unwrap(),
        sensor: SensorConfig::None,
        ..SimConfig::default()
    };
    let run = record(world.clone(), route, cfg, &RecordConfig::default(), |_| {}).unwrap();
    assert_eq!(run.bumps, 0, "the route hits the door or a wall");
    // Both rooms are driven around: each room's perimeter band (floor
    // between the body radius and 1 m from its walls) is mostly passed
    // within the offset.
    for (name, left) in [("first", true), ("second", false)] {
        let share = passed_share(&world, &run, |x, y| {
            (x < door.0) == left && world.disc_is_free(x, y, 0.2) && !world.disc_is_free(x, y, 1.0)
        });
        assert!(
            share > 0.8,
            "{name} room: passed {:.0} % of its perimeter band",
            100.0 * share
        );
    }
    let (first, last) = (run.truth[0].1, run.truth.last().unwrap().1);
    assert!(
        first.distance(&last) < 0.1,
        "the tour ends {} m from its start",
        first.distance(&last)
    );
}

#[test]
fn around_the_floor_in_one_room_is_the_room_loop() {
    // Nothing behind a door: the floor tour is the room's loop, at the offset.
    let (world, _) = hex_room(5.0, 2.0, 0.3);
    let room = plan_around(&world, AROUND_OFFSET_M).unwrap();
    let floor = plan_around_floor(&world, AROUND_OFFSET_M).unwrap();
    assert!(
        (room.length_m() - floor.length_m()).abs() < 0.5,
        "{} vs {}",
        room.length_m(),
        floor.length_m()
    );
    for &(x, y) in &floor.points {
        assert!(
            world.disc_is_free(x, y, AROUND_OFFSET_M - 0.05),
            "({x}, {y})"
        );
    }
}

#[test]
fn around_the_floor_of_random_worlds_visits_every_room() {
    // Seeded random floors: a corridor, rooms off it, 0.9 m doors (under
    // twice the offset), furniture. Every region of the floor at the offset
    // (a room, the corridor's middle, the space between furniture) larger
    // than 1 m² must be passed within the offset, without a bump.
    for name in ["random-3", "random-7"] {
        let world = sweeper_sim::worlds::builtin(name).unwrap();
        let route = plan_around_floor(&world, AROUND_OFFSET_M).unwrap();
        assert!(route.closed, "{name}");
        let cfg = SimConfig {
            noise: NoiseConfig::preset("kobuki").unwrap(),
            sensor: SensorConfig::None,
            ..SimConfig::default()
        };
        let run = record(world.clone(), route, cfg, &RecordConfig::default(), |_| {}).unwrap();
        assert_eq!(run.bumps, 0, "{name}: the tour hits something");
        let (w, h) = (world.width(), world.height());
        let at_offset: Vec<bool> = (0..w * h)
            .map(|i| {
                let (x, y) = world.cell_center(i % w, i / w);
                world.disc_is_free(x, y, AROUND_OFFSET_M)
            })
            .collect();
        let regions = sweeper_map::grid_algo::label_components(
            w,
            h,
            &at_offset,
            true,
            sweeper_map::grid_algo::Connectivity::Four,
        );
        // The cells the robot's centre passed over.
        let mut passed = vec![false; regions.sizes.len()];
        for (_, p) in &run.truth {
            let (c, r) = world.cell_of(p.x, p.y);
            if c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h {
                passed[regions.labels[r as usize * w + c as usize] as usize] = true;
            }
        }
        let min_cells = (1.0 / (RES * RES)) as usize;
        for (l, (&size, &visited)) in regions.sizes.iter().zip(&passed).enumerate().skip(1) {
            assert!(
                visited || size < min_cells,
                "{name}: the region of {size} cells (label {l}) is not visited"
            );
        }
    }
}
