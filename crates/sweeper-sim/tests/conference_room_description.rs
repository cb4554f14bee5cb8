//! The built-in conference room against its own description: the geometry
//! in maps/conference_room.world.yaml (walls, door, table tops and legs,
//! cabinet, chairs; metres) is rasterised here, by this file's own code, and
//! must give exactly the cells of the shipped map maps/conference_room.pgm
//! and the extents the simulator senses and collides with
//! (`sweeper_sim::worlds::builtin("conference_room")`). A bug in the world
//! generator would otherwise move the simulation and its "truth" together.

use serde::Deserialize;
use std::path::{Path, PathBuf};
use sweeper_sim::worlds::builtin;
use sweeper_sim::RobotParams;

#[derive(Debug, Deserialize)]
struct Description {
    resolution_m: f64,
    size_m: [f64; 2],
    start: [f64; 3],
    free: Vec<FreeBox>,
    furniture: Vec<Furniture>,
}

#[derive(Debug, Deserialize)]
struct FreeBox {
    name: String,
    x: [f64; 2],
    y: [f64; 2],
}

#[derive(Debug, Deserialize)]
struct Furniture {
    name: String,
    x: [f64; 2],
    y: [f64; 2],
    bottom_m: f64,
    top_m: f64,
}

/// What stands in a cell: nothing, or a box from `bottom` to `top` metres.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stand {
    Nothing,
    Box { bottom: f64, top: f64 },
}

const WALL: Stand = Stand::Box {
    bottom: 0.0,
    top: f64::INFINITY,
};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn description() -> Description {
    let p = repo().join("maps/conference_room.world.yaml");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_saphyr::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The description drawn on its grid: `(width, height, cells)`, row 0 at
/// y = 0, a cell taken by a box when its centre lies in the box.
fn rasterise(d: &Description) -> (usize, usize, Vec<Stand>) {
    let res = d.resolution_m;
    let w = (d.size_m[0] / res).round() as usize;
    let h = (d.size_m[1] / res).round() as usize;
    let mut cells = vec![WALL; w * h];
    let mut draw = |x: [f64; 2], y: [f64; 2], s: Stand| {
        for r in 0..h {
            for c in 0..w {
                let (cx, cy) = ((c as f64 + 0.5) * res, (r as f64 + 0.5) * res);
                if x[0] <= cx && cx <= x[1] && y[0] <= cy && cy <= y[1] {
                    cells[r * w + c] = s;
                }
            }
        }
    };
    for f in &d.free {
        assert!(f.x[0] < f.x[1] && f.y[0] < f.y[1], "{}", f.name);
        draw(f.x, f.y, Stand::Nothing);
    }
    for f in &d.furniture {
        assert!(f.bottom_m < f.top_m, "{}", f.name);
        let s = Stand::Box {
            bottom: f.bottom_m,
            top: f.top_m,
        };
        draw(f.x, f.y, s);
    }
    (w, h, cells)
}

/// True when what stands in the cell reaches below `height_m` above the
/// floor (it stops a robot that tall).
fn stops(s: Stand, height_m: f64) -> bool {
    matches!(s, Stand::Box { bottom, .. } if bottom < height_m)
}

/// Reads a binary PGM (P5, 8-bit) with its own small parser: (width,
/// height, pixels with row 0 at the top).
fn read_pgm(p: &Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(p).unwrap();
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 {
        if bytes[i] == b'#' {
            while bytes[i] != b'\n' {
                i += 1;
            }
        } else if bytes[i].is_ascii_whitespace() {
            i += 1;
        } else {
            let s = i;
            while !bytes[i].is_ascii_whitespace() {
                i += 1;
            }
            fields.push(String::from_utf8(bytes[s..i].to_vec()).unwrap());
        }
    }
    assert_eq!(fields[0], "P5");
    assert_eq!(fields[3], "255");
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    let pixels = bytes[i + 1..].to_vec();
    assert_eq!(pixels.len(), w * h);
    (w, h, pixels)
}

#[test]
fn the_description_is_a_10_by_8_m_room_with_a_door_14_legs_and_9_chairs() {
    let d = description();
    // 10 m × 8 m room, 0.9 m door, start inside the room.
    let room = d.free.iter().find(|f| f.name == "room").unwrap();
    assert!((room.x[1] - room.x[0] - 10.0).abs() < 1e-9);
    assert!((room.y[1] - room.y[0] - 8.0).abs() < 1e-9);
    let door = d.free.iter().find(|f| f.name == "door").unwrap();
    assert!((door.x[1] - door.x[0] - 0.9).abs() < 1e-9);
    let legs = d
        .furniture
        .iter()
        .filter(|f| f.name.contains("leg"))
        .count();
    assert_eq!(legs, 6 + 4 + 4);
    let chairs = d
        .furniture
        .iter()
        .filter(|f| f.name.contains("chair"))
        .count();
    assert_eq!(chairs, 9);
    let (x, y) = (d.start[0], d.start[1]);
    assert!(room.x[0] < x && x < room.x[1] && room.y[0] < y && y < room.y[1]);
}

#[test]
fn shipped_map_is_the_description_at_the_robots_body_height() {
    let d = description();
    let (w, h, cells) = rasterise(&d);
    let (pw, ph, pixels) = read_pgm(&repo().join("maps/conference_room.pgm"));
    assert_eq!((pw, ph), (w, h));
    let body = RobotParams::KOBUKI.body_height_m;
    let mut wrong = Vec::new();
    for r in 0..h {
        for c in 0..w {
            // Image row 0 is the top of the map (largest y).
            let px = pixels[(h - 1 - r) * w + c];
            let expected = if stops(cells[r * w + c], body) {
                0
            } else {
                254
            };
            if px != expected {
                wrong.push((c, r, px, expected));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} cells differ from the description, first (col, row, pgm, expected): {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(10)]
    );
}

#[test]
fn simulated_room_senses_and_collides_with_the_described_geometry() {
    let d = description();
    let (w, h, cells) = rasterise(&d);
    let world = builtin("conference_room").unwrap();
    assert_eq!((world.width(), world.height()), (w, h));
    assert!((world.resolution_m() - d.resolution_m).abs() < 1e-12);
    let o = world.grid().origin();
    assert_eq!((o.x, o.y, o.yaw), (0.0, 0.0, 0.0));
    let mut wrong_extent = Vec::new();
    let mut wrong_blocked = Vec::new();
    for r in 0..h {
        for c in 0..w {
            let want = cells[r * w + c];
            let e = world.extent(c as i64, r as i64).unwrap();
            let got = if e.is_empty() {
                Stand::Nothing
            } else {
                Stand::Box {
                    bottom: e.bottom_m as f64,
                    top: e.top_m as f64,
                }
            };
            let same = match (want, got) {
                (Stand::Nothing, Stand::Nothing) => true,
                (
                    Stand::Box {
                        bottom: b0,
                        top: t0,
                    },
                    Stand::Box {
                        bottom: b1,
                        top: t1,
                    },
                ) => (b0 - b1).abs() < 1e-6 && (t0 == t1 || (t0 - t1).abs() < 1e-6),
                _ => false,
            };
            if !same {
                wrong_extent.push((c, r, want, got));
            }
            let body = RobotParams::KOBUKI.body_height_m;
            if world.is_blocked(c as i64, r as i64) != stops(want, body) {
                wrong_blocked.push((c, r));
            }
        }
    }
    assert!(
        wrong_extent.is_empty(),
        "{} cells differ, first: {:?}",
        wrong_extent.len(),
        &wrong_extent[..wrong_extent.len().min(5)]
    );
    assert!(
        wrong_blocked.is_empty(),
        "{} cells block differently, first: {:?}",
        wrong_blocked.len(),
        &wrong_blocked[..wrong_blocked.len().min(5)]
    );
    let s = world.start().unwrap();
    assert!((s.x - d.start[0]).abs() < 1e-9 && (s.y - d.start[1]).abs() < 1e-9);
    assert!((s.yaw - d.start[2]).abs() < 1e-9);
}
