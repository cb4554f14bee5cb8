//! Obstacles the map does not know: seeded boxes, chairs and low objects
//! put into a world after it was mapped, to test how a robot copes with
//! what it meets while cleaning.
//!
//! Each obstacle stands on free floor the robot can reach from its start,
//! keeps clear of given points (the start, the way home) and never seals
//! floor off: every cell the robot could reach before is either under the
//! new obstacle's reach or still reachable after. Boxes and chairs reach
//! through the Kinect's scan plane, so the robot sees them; low objects
//! stay below it, so only the bumper finds them.

use crate::route::clearance_mask;
use crate::world::{Extent, World, WorldError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sweeper_map::grid_algo::{label_components, Connectivity};

/// What kind of hidden obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HiddenKind {
    /// A solid box from the floor up, taller than the scan plane.
    Box,
    /// Four legs under a seat: the scan sees the legs.
    Chair,
    /// A flat object below the scan plane (a shoe, a toy, a cable box).
    Low,
}

impl HiddenKind {
    /// Its name in reports.
    pub fn label(self) -> &'static str {
        match self {
            HiddenKind::Box => "box",
            HiddenKind::Chair => "chair",
            HiddenKind::Low => "low",
        }
    }
}

/// One placed obstacle: axis-aligned in the grid, metres in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HiddenObstacle {
    pub kind: HiddenKind,
    pub x_m: f64,
    pub y_m: f64,
    pub size_x_m: f64,
    pub size_y_m: f64,
    pub height_m: f64,
}

/// Options for [`place_hidden`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HiddenConfig {
    /// Boxes and chairs, seen by the scan (issue 15: 3 by default).
    pub count: usize,
    /// Low objects only the bumper finds (0 by default).
    pub low_count: usize,
    /// Height of the scan plane, m: boxes and chairs reach above it, low
    /// objects stay below it. Default 0.287 (TurtleBot 2's Kinect).
    pub scan_height_m: f64,
    /// Radius of the robot that must stay able to move, m (Kobuki 0.177).
    pub robot_radius_m: f64,
    /// Free distance kept between an obstacle and each keep-clear point
    /// beyond the robot's radius, m. Default 0.5.
    pub clear_of_m: f64,
    /// Random placements tried per obstacle before it is given up. Default 200.
    pub tries: usize,
}

impl Default for HiddenConfig {
    fn default() -> Self {
        HiddenConfig {
            count: 3,
            low_count: 0,
            scan_height_m: crate::kinect::KinectConfig::default().height_m,
            robot_radius_m: crate::RobotParams::KOBUKI.body_radius_m,
            clear_of_m: 0.5,
            tries: 200,
        }
    }
}

/// A world with hidden obstacles put in.
#[derive(Debug, Clone)]
pub struct HiddenWorld {
    /// The world with every hidden obstacle: what the simulator runs.
    pub world: World,
    /// The same without the low objects: the obstacles at the scan's height
    /// or on the map, which a robot must never touch.
    pub seen: World,
    /// Per cell (grid order): a low object stands there.
    pub low_cells: Vec<bool>,
    /// The obstacles placed (fewer than asked when the floor has no room
    /// for more).
    pub obstacles: Vec<HiddenObstacle>,
}

/// Puts `cfg.count` boxes or chairs and `cfg.low_count` low objects into
/// `world`, seeded. `keep_clear[0]` is where the robot starts; the floor it
/// can reach from there is where obstacles go, and every point of
/// `keep_clear` stays reachable with `cfg.clear_of_m` to spare. `allowed`
/// (grid order), when given, limits the cells an obstacle may cover.
pub fn place_hidden(
    world: &World,
    cfg: &HiddenConfig,
    seed: u64,
    keep_clear: &[(f64, f64)],
    allowed: Option<&[bool]>,
) -> Result<HiddenWorld, WorldError> {
    let (w, h) = (world.width(), world.height());
    let r = cfg.robot_radius_m;
    if !(r.is_finite() && r > 0.0 && cfg.clear_of_m.is_finite() && cfg.clear_of_m >= 0.0) {
        return Err(WorldError::BadParams(
            "robot radius and clearance must be non-negative metres".into(),
        ));
    }
    if allowed.is_some_and(|a| a.len() != w * h) {
        return Err(WorldError::BadParams(
            "allowed mask of the wrong size".into(),
        ));
    }
    let Some(&start) = keep_clear.first() else {
        return Err(WorldError::BadParams("no start point given".into()));
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut extents = world.extents().to_vec();
    let mut low_cells = vec![false; w * h];
    let mut obstacles = Vec::new();
    let mut current = world.clone();
    let mut reach = reachable(&current, r, start).ok_or(WorldError::NoFreeSpace)?;
    let kinds =
        std::iter::repeat_n(false, cfg.count).chain(std::iter::repeat_n(true, cfg.low_count));
    for low in kinds {
        let candidates: Vec<usize> = (0..w * h).filter(|&i| reach[i]).collect();
        if candidates.is_empty() {
            break;
        }
        for _ in 0..cfg.tries {
            let at = candidates[rng.random_range(0..candidates.len())];
            let ob = draw(&mut rng, low, cfg, &current, at);
            let cells = footprint(&current, &ob);
            let fits = !cells.is_empty()
                && cells
                    .iter()
                    .all(|&(i, _)| !current.blocked()[i] && allowed.is_none_or(|a| a[i]));
            let far = keep_clear.iter().all(|p| {
                let dx = ((p.0 - ob.x_m).abs() - ob.size_x_m / 2.0).max(0.0);
                let dy = ((p.1 - ob.y_m).abs() - ob.size_y_m / 2.0).max(0.0);
                dx.hypot(dy) > r + cfg.clear_of_m
            });
            if !(fits && far) {
                continue;
            }
            let mut trial = extents.clone();
            for &(i, e) in &cells {
                trial[i] = e;
            }
            let next = World::from_extents(world.grid().clone(), trial.clone(), world.start())?;
            let Some(after) = reachable(&next, r, start) else {
                continue;
            };
            // Nothing reachable before may be cut off: what is still free
            // for the robot is still reachable, and so is every keep-clear point.
            let free_after = clearance_mask(&next, r);
            let sealed = (0..w * h).any(|i| reach[i] && free_after[i] && !after[i]);
            let points_ok = keep_clear
                .iter()
                .all(|&p| reachable(&next, r, p).is_some_and(|m| m == after));
            if sealed || !points_ok {
                continue;
            }
            extents = trial;
            if low {
                for &(i, _) in &cells {
                    low_cells[i] = true;
                }
            }
            current = next;
            reach = after;
            obstacles.push(ob);
            break;
        }
    }
    let seen_extents: Vec<Extent> = extents
        .iter()
        .zip(world.extents())
        .zip(&low_cells)
        .map(|((&e, &orig), &l)| if l { orig } else { e })
        .collect();
    let seen = World::from_extents(world.grid().clone(), seen_extents, world.start())?;
    Ok(HiddenWorld {
        world: current,
        seen,
        low_cells,
        obstacles,
    })
}

/// Cells a disc of `radius_m` can reach from `start` (grid order), or None
/// when it cannot stand there.
fn reachable(world: &World, radius_m: f64, start: (f64, f64)) -> Option<Vec<bool>> {
    let (w, h) = (world.width(), world.height());
    let mask = clearance_mask(world, radius_m);
    let labels = label_components(w, h, &mask, true, Connectivity::Four).labels;
    // The robot may stand free while its cell's centre is not (closer than
    // half a cell to an obstacle): take the nearest free cell centre within
    // a cell and a half.
    let (gx, gy) = world.grid().world_to_grid_f(start.0, start.1);
    let (c0, r0) = (gx.floor() as i64, gy.floor() as i64);
    let mut best: Option<(f64, u32)> = None;
    for r in r0 - 2..=r0 + 2 {
        for c in c0 - 2..=c0 + 2 {
            if !world.grid().contains(c, r) {
                continue;
            }
            let l = labels[r as usize * w + c as usize];
            let d = (c as f64 + 0.5 - gx).hypot(r as f64 + 0.5 - gy);
            if l != 0 && d <= 1.5 && best.is_none_or(|b| d < b.0) {
                best = Some((d, l));
            }
        }
    }
    let (_, l) = best?;
    Some(labels.iter().map(|&x| x == l).collect())
}

/// A random obstacle of the kind centred on cell `at`.
fn draw(
    rng: &mut ChaCha8Rng,
    low: bool,
    cfg: &HiddenConfig,
    world: &World,
    at: usize,
) -> HiddenObstacle {
    let (x_m, y_m) = world.cell_center(at % world.width(), at / world.width());
    let top = cfg.scan_height_m;
    let (kind, sx, sy, height_m) = if low {
        (
            HiddenKind::Low,
            rng.random_range(0.2..0.4),
            rng.random_range(0.2..0.4),
            rng.random_range(0.3..0.6) * top,
        )
    } else if rng.random_bool(0.5) {
        (
            HiddenKind::Box,
            rng.random_range(0.3..0.6),
            rng.random_range(0.3..0.6),
            rng.random_range(1.4..2.8) * top,
        )
    } else {
        // A chair: 0.45 m square, seat at 0.45 m (EN 1335 office chairs).
        (HiddenKind::Chair, 0.45, 0.45, 0.45)
    };
    HiddenObstacle {
        kind,
        x_m,
        y_m,
        size_x_m: sx,
        size_y_m: sy,
        height_m,
    }
}

/// The cells an obstacle covers and what stands in each (grid order).
fn footprint(world: &World, ob: &HiddenObstacle) -> Vec<(usize, Extent)> {
    let (w, h) = (world.width() as i64, world.height() as i64);
    let res = world.resolution_m();
    let (gx, gy) = world.grid().world_to_grid_f(ob.x_m, ob.y_m);
    let (hx, hy) = (ob.size_x_m / res / 2.0, ob.size_y_m / res / 2.0);
    let (c0, c1) = ((gx - hx).round() as i64, (gx + hx).round() as i64 - 1);
    let (r0, r1) = ((gy - hy).round() as i64, (gy + hy).round() as i64 - 1);
    if c0 < 0 || r0 < 0 || c1 >= w || r1 >= h || c1 < c0 || r1 < r0 {
        return Vec::new();
    }
    let solid = Extent::block(ob.height_m as f32);
    let seat = Extent {
        bottom_m: (ob.height_m - 0.04) as f32,
        top_m: ob.height_m as f32,
    };
    let mut out = Vec::new();
    for r in r0..=r1 {
        for c in c0..=c1 {
            let corner = (c == c0 || c == c1) && (r == r0 || r == r1);
            let e = match ob.kind {
                HiddenKind::Chair if !corner => seat,
                _ => solid,
            };
            out.push(((r * w + c) as usize, e));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};

    /// Two 3 m × 3 m rooms at 0.05 m joined by a 0.5 m door.
    fn two_rooms() -> World {
        let (w, h) = (125, 62);
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::default(), CellState::Free).unwrap();
        for r in 0..h {
            for c in 0..w {
                let edge = r == 0 || c == 0 || r == h - 1 || c == w - 1;
                let wall = c == 62 && !(28..38).contains(&r);
                if edge || wall {
                    g.set(GridCell { col: c, row: r }, CellState::Occupied);
                }
            }
        }
        World::from_grid(&g, None).unwrap()
    }

    #[test]
    fn obstacles_stand_on_free_floor_away_from_the_start_and_seal_nothing() {
        let world = two_rooms();
        let start = (1.0, 1.5);
        let far = (5.0, 1.5);
        for seed in 0..20 {
            let cfg = HiddenConfig {
                count: 3,
                low_count: 2,
                ..HiddenConfig::default()
            };
            let hw = place_hidden(&world, &cfg, seed, &[start, far], None).unwrap();
            assert!(!hw.obstacles.is_empty(), "seed {seed}");
            // The door is never closed: the far room stays reachable.
            assert!(
                crate::route::all_connected(&hw.world, &[start, far], cfg.robot_radius_m),
                "seed {seed}"
            );
            for ob in &hw.obstacles {
                for p in [start, far] {
                    assert!((ob.x_m - p.0).hypot(ob.y_m - p.1) > cfg.robot_radius_m + 0.5);
                }
                let high = ob.height_m > cfg.scan_height_m;
                assert_eq!(high, ob.kind != HiddenKind::Low, "{ob:?}");
            }
            // Low objects are blocked cells of the full world only.
            let low = hw.low_cells.iter().filter(|&&l| l).count();
            assert_eq!(
                low > 0,
                hw.obstacles.iter().any(|o| o.kind == HiddenKind::Low)
            );
            for (i, &l) in hw.low_cells.iter().enumerate() {
                if l {
                    assert!(hw.world.blocked()[i] && !hw.seen.blocked()[i]);
                    assert!(!world.blocked()[i]);
                }
            }
            let added = hw
                .world
                .blocked()
                .iter()
                .zip(world.blocked())
                .filter(|(a, b)| **a && !**b)
                .count();
            assert!(added > low, "seed {seed}: boxes or chairs added");
        }
    }

    #[test]
    fn same_seed_same_obstacles() {
        let world = two_rooms();
        let cfg = HiddenConfig::default();
        let a = place_hidden(&world, &cfg, 7, &[(1.0, 1.5)], None).unwrap();
        let b = place_hidden(&world, &cfg, 7, &[(1.0, 1.5)], None).unwrap();
        assert_eq!(a.obstacles, b.obstacles);
        assert_eq!(a.obstacles.len(), 3);
    }

    #[test]
    fn a_start_in_a_wall_is_refused() {
        let world = two_rooms();
        let err = place_hidden(&world, &HiddenConfig::default(), 1, &[(0.0, 0.0)], None);
        assert!(matches!(err, Err(WorldError::NoFreeSpace)));
    }
}
