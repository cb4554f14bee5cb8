//! Routes for the robot to drive: scripted waypoints (joined by shortest
//! paths through the space the robot body fits in, planned by
//! `sweeper-plan`'s [`GridPlanner`]), "around the room once", a closed
//! loop along the walls at a fixed offset, planned for any world (see
//! [`plan_around`]), and "around the floor", that loop in every room the
//! robot can reach, joined through doors and corridors ([`plan_around_floor`]). Raster work (disc clearance, components, contour
//! tracing) is `sweeper_map::grid_algo`'s.
//!
//! Waypoint files hold one `x y` pair per line (metres, map frame); blank
//! lines and lines starting with `#` are ignored; commas may separate the
//! numbers. The robot starts on the first point, facing the second.

use crate::kobuki::RobotParams;
use crate::world::World;
use std::path::Path;
use sweeper_map::distance::squared_distance_transform;
use sweeper_map::grid_algo::{
    dilate, label_components, trace_outer, Components, Connectivity, DiscStencil,
};
use sweeper_map::{GridCell, Pose2};
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};

/// Why a route could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RouteError {
    #[error("line {line}: {message}")]
    Parse { line: usize, message: String },
    #[error("the route needs at least two points, got {0}")]
    TooShort(usize),
    #[error("route point {index} ({x:.3}, {y:.3}) is outside the world")]
    Outside { index: usize, x: f64, y: f64 },
    #[error("route point {index} ({x:.3}, {y:.3}) is inside an obstacle")]
    InObstacle { index: usize, x: f64, y: f64 },
    #[error("route point {index} ({x:.3}, {y:.3}) is closer than the robot's radius {radius_m} m to an obstacle")]
    TooClose {
        index: usize,
        x: f64,
        y: f64,
        radius_m: f64,
    },
    #[error("route point {index} ({x:.3}, {y:.3}) is unreachable from point {from}")]
    Unreachable {
        index: usize,
        x: f64,
        y: f64,
        from: usize,
    },
    #[error("the world has no free space at {offset_m} m from the walls to drive around in")]
    NoLoop { offset_m: f64 },
}

/// Parses a waypoint file's text (see the module doc).
pub fn parse_waypoints(text: &str) -> Result<Vec<(f64, f64)>, RouteError> {
    let mut pts = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let nums: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let bad = |m: String| RouteError::Parse {
            line: i + 1,
            message: m,
        };
        if nums.len() != 2 {
            return Err(bad(format!("expected `x y`, got {line:?}")));
        }
        let mut xy = [0.0; 2];
        for (k, s) in nums.iter().enumerate() {
            let v: f64 = s
                .parse()
                .map_err(|_| bad(format!("{s:?} is not a number")))?;
            if !v.is_finite() {
                return Err(bad(format!("{s:?} is not a finite number")));
            }
            xy[k] = v;
        }
        pts.push((xy[0], xy[1]));
    }
    Ok(pts)
}

/// Reads a waypoint file.
pub fn read_waypoints(path: &Path) -> Result<Vec<(f64, f64)>, std::io::Error> {
    let text = std::fs::read_to_string(path)?;
    parse_waypoints(&text).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Cells where a disc of `radius_m` centred on the cell centre overlaps no
/// blocked cell and stays inside the grid (grid order).
pub fn clearance_mask(world: &World, radius_m: f64) -> Vec<bool> {
    let (w, h) = (world.width(), world.height());
    let r = radius_m / world.resolution_m();
    let near = dilate(w, h, world.blocked(), &DiscStencil::overlapping(r));
    // Cells at the border: the disc would leave the grid.
    let rb = r.ceil() as usize;
    let mut ok: Vec<bool> = near.iter().map(|&n| !n).collect();
    for row in 0..h {
        for col in 0..w {
            if col < rb || row < rb || col + rb >= w || row + rb >= h {
                ok[row * w + col] = false;
            }
        }
    }
    ok
}

/// True when every point is in one component of the space a disc of
/// `radius_m` can move in (8-connected moves without corner cutting, which
/// join exactly the 4-connected cells).
pub fn all_connected(world: &World, points: &[(f64, f64)], radius_m: f64) -> bool {
    let mask = clearance_mask(world, radius_m);
    let (w, h) = (world.width(), world.height());
    let labels = label_components(w, h, &mask, true, Connectivity::Four).labels;
    let label_of = |p: &(f64, f64)| -> u32 {
        let (c, r) = world.cell_of(p.0, p.1);
        if c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h {
            labels[r as usize * w + c as usize]
        } else {
            0
        }
    };
    let Some(first) = points.first().map(label_of).filter(|&l| l != 0) else {
        return false;
    };
    points.iter().all(|p| label_of(p) == first)
}

/// A route: a polyline in world coordinates plus whether it is a closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub points: Vec<(f64, f64)>,
    pub closed: bool,
}

impl Route {
    /// Length of the polyline, m.
    pub fn length_m(&self) -> f64 {
        self.points
            .windows(2)
            .map(|p| (p[1].0 - p[0].0).hypot(p[1].1 - p[0].1))
            .sum()
    }
    /// Pose on the first point facing the second.
    pub fn start_pose(&self) -> Pose2 {
        let (a, b) = (self.points[0], self.points[1]);
        Pose2::new(a.0, a.1, (b.1 - a.1).atan2(b.0 - a.0))
    }
}

/// Margin added to the body radius when planning between waypoints, m
/// (one cell: keeps the planned path off the obstacles' cell edges).
pub const PLAN_MARGIN_M: f64 = 0.05;

/// Checks scripted waypoints against the world and joins them by shortest
/// paths through the space the robot fits in (shortened by line of sight).
pub fn plan_waypoints(
    world: &World,
    pts: &[(f64, f64)],
    body_radius_m: f64,
) -> Result<Route, RouteError> {
    if pts.len() < 2 {
        return Err(RouteError::TooShort(pts.len()));
    }
    let (w, h) = (world.width(), world.height());
    let mask = clearance_mask(world, body_radius_m + PLAN_MARGIN_M);
    // The mask always has w × h cells, so only a degenerate world fails here.
    let mut planner = GridPlanner::new(w, h, &mask, PlannerConfig::default()).map_err(|_| {
        RouteError::NoLoop {
            offset_m: body_radius_m + PLAN_MARGIN_M,
        }
    })?;
    let mut cells = Vec::with_capacity(pts.len());
    for (index, &(x, y)) in pts.iter().enumerate() {
        let (c, r) = world.cell_of(x, y);
        if world.grid().world_to_cell(x, y).is_none() {
            return Err(RouteError::Outside { index, x, y });
        }
        if world.is_blocked(c, r) {
            return Err(RouteError::InObstacle { index, x, y });
        }
        if !world.disc_is_free(x, y, body_radius_m) {
            return Err(RouteError::TooClose {
                index,
                x,
                y,
                radius_m: body_radius_m,
            });
        }
        // Within two cells either way (the 5 × 5 square around the cell).
        cells.push(planner.nearest_passable(c, r, 2.0 * std::f64::consts::SQRT_2));
    }
    let mut out: Vec<(f64, f64)> = vec![pts[0]];
    for k in 1..pts.len() {
        let (Some(a), Some(b)) = (cells[k - 1], cells[k]) else {
            let bad = if cells[k - 1].is_none() { k - 1 } else { k };
            return Err(RouteError::TooClose {
                index: bad,
                x: pts[bad].0,
                y: pts[bad].1,
                radius_m: body_radius_m + PLAN_MARGIN_M,
            });
        };
        let unreachable = RouteError::Unreachable {
            index: k,
            x: pts[k].0,
            y: pts[k].1,
            from: k - 1,
        };
        let plan = planner
            .plan(a, b, Algorithm::default())
            .map_err(|_| unreachable)?;
        // String pulling; the two ends are the waypoints themselves.
        let short = planner.shorten(&plan.cells);
        for c in short.iter().skip(1).take(short.len().saturating_sub(2)) {
            out.push(world.cell_center(c.col, c.row));
        }
        out.push(pts[k]);
    }
    out.dedup_by(|a, b| (a.0 - b.0).hypot(a.1 - b.1) < 1e-9);
    if out.len() < 2 {
        return Err(RouteError::TooShort(out.len()));
    }
    Ok(Route {
        points: out,
        closed: false,
    })
}

/// Default offset of the "around" loop from the walls, m: the body radius
/// plus 0.4 m, so the Kinect (0.8 m minimum range) still sees the near wall
/// ahead at corners and the robot keeps clear of chairs.
pub const AROUND_OFFSET_M: f64 = 0.6;

/// Share of the most floor a loop can enclose that a loop keeping more
/// clearance from islands must still enclose to be preferred (see
/// [`plan_around`]). A loop around one pocket between pillars encloses a
/// small fraction of the room; a loop that only bends around pillars where
/// a lower clearance would run straight encloses most of it.
const AROUND_ENCLOSED_SHARE: f64 = 0.75;

/// Smallest region (cells) worth driving around.
const AROUND_MIN_CELLS: usize = 9;

/// A closed loop once around the largest room, traced counter-clockwise
/// along the outer boundary of the largest connected region of cells at
/// least `offset_m` from the walls and thinned to one point every ~0.25 m.
///
/// Islands are the obstacles that do not touch the grid's edge and are at
/// most twice the offset across (pillars, table legs, chairs, small tables:
/// what the loop can pass on one side while keeping the offset on the
/// other); every other obstacle is a wall, which the loop always keeps
/// `offset_m` from, so it never squeezes through a door. Islands are kept
/// `offset_m` away too unless that cuts the loop short: pillars closer than twice the
/// offset to a wall or to each other split the space at the offset into
/// pockets, and a loop around one pocket drives a few metres and stops. So
/// the clearance kept from islands drops, one cell at a time down to the
/// robot's body radius plus [`PLAN_MARGIN_M`], until the loop encloses at
/// least three quarters of the floor the loop at the lowest clearance
/// encloses: the largest clearance that still goes around the room. Where no island pinches
/// the loop (the conference room) that is `offset_m` itself.
pub fn plan_around(world: &World, offset_m: f64) -> Result<Route, RouteError> {
    let (comps, best) = around_regions(world, offset_m)?;
    let inside: Vec<bool> = comps.labels.iter().map(|&l| l == best).collect();
    trace_loop(world, &inside, offset_m)
}

/// The space the "around" loops run in: the components of the cells
/// `offset_m` from the walls and the chosen clearance from islands (see
/// [`plan_around`]), and the label of the largest.
fn around_regions(world: &World, offset_m: f64) -> Result<(Components, u32), RouteError> {
    let (w, h) = (world.width(), world.height());
    let res = world.resolution_m();
    let no_loop = RouteError::NoLoop { offset_m };
    let walls = wall_cells(world, offset_m / res);
    let near_wall = dilate(w, h, &walls, &DiscStencil::overlapping(offset_m / res));
    // Clearances from islands to try, largest first.
    let min_clear_m = min_clearance_m(offset_m);
    let steps = ((offset_m - min_clear_m) / res).floor().max(0.0) as usize;
    let mut candidates: Vec<(Option<(Components, u32)>, usize)> = Vec::new();
    for k in 0..=steps {
        let clear_m = if k == steps {
            min_clear_m
        } else {
            offset_m - k as f64 * res
        };
        let mut region = clearance_mask(world, clear_m);
        // The grid's edge is a wall too.
        let rb = (offset_m / res).ceil() as usize;
        for (i, (r, &n)) in region.iter_mut().zip(&near_wall).enumerate() {
            let (col, row) = (i % w, i / w);
            *r &= !n && col >= rb && row >= rb && col + rb < w && row + rb < h;
        }
        let comps = label_components(w, h, &region, true, Connectivity::Four);
        let Some(best) = comps
            .largest()
            .filter(|&l| comps.sizes[l as usize] >= AROUND_MIN_CELLS)
        else {
            candidates.push((None, 0));
            continue;
        };
        let inside: Vec<bool> = comps.labels.iter().map(|&l| l == best).collect();
        let enclosed = enclosed_cells(w, h, &inside);
        candidates.push((Some((comps, best)), enclosed));
    }
    let most = candidates.iter().map(|c| c.1).max().unwrap_or(0);
    candidates
        .into_iter()
        .find(|c| c.1 > 0 && c.1 as f64 >= AROUND_ENCLOSED_SHARE * most as f64)
        .and_then(|c| c.0)
        .ok_or(no_loop)
}

/// The least clearance a route keeps from anything: the Kobuki's body
/// radius plus [`PLAN_MARGIN_M`] (never more than the offset asked for).
fn min_clearance_m(offset_m: f64) -> f64 {
    (RobotParams::KOBUKI.body_radius_m + PLAN_MARGIN_M).min(offset_m)
}

/// Weight of the clearance cost on the ways between rooms (see
/// [`plan_around_floor`]): a cell at the least clearance costs this many
/// times more than one at the offset, so a way takes the middle of a door
/// or a corridor, where the clearance is largest (the distance field's
/// ridge), and not the shortest line along a jamb.
const PASSAGE_COST_WEIGHT: f64 = 20.0;

/// Once around every room the robot can reach, in one closed route.
///
/// In each room the route is the loop of [`plan_around`] at `offset_m` from
/// the walls. Rooms behind a door or a corridor narrower than twice the
/// offset are separate regions at the offset; the route leaves a room's
/// loop where it comes nearest to the next room's loop, goes through the
/// passage, drives that room's loop (and, in turn, the rooms behind it),
/// and comes back the same way. The ways between loops are shortest paths
/// through the space at the least clearance ([`PLAN_MARGIN_M`] beyond the
/// body radius) over a cost that rises as the clearance drops below the
/// offset: the offset is kept wherever there is room for it and lowered only
/// where a passage is narrower, down to the body radius plus the margin in
/// the middle of a passage that leaves no more. Rooms are joined nearest
/// first (Prim's order from the largest room); a room with no space at the
/// offset, or reachable only through a passage narrower than twice the
/// least clearance, is not visited.
pub fn plan_around_floor(world: &World, offset_m: f64) -> Result<Route, RouteError> {
    let (w, h) = (world.width(), world.height());
    let res = world.resolution_m();
    let no_loop = || RouteError::NoLoop { offset_m };
    let (comps, best) = around_regions(world, offset_m)?;
    // The loop of every region large enough, the largest first.
    let mut order: Vec<u32> = (1..comps.sizes.len() as u32)
        .filter(|&l| comps.sizes[l as usize] >= AROUND_MIN_CELLS)
        .collect();
    order.sort_by_key(|&l| (l != best, l));
    let mut loops: Vec<Vec<(usize, usize)>> = Vec::new();
    for &l in &order {
        let Some(start) = comps.labels.iter().position(|&x| x == l) else {
            continue;
        };
        let at = |c: i64, r: i64| {
            c >= 0
                && r >= 0
                && (c as usize) < w
                && (r as usize) < h
                && comps.labels[r as usize * w + c as usize] == l
        };
        let cells = trace_outer(at, ((start % w) as i64, (start / w) as i64));
        if cells.len() >= 8 {
            loops.push(
                cells
                    .iter()
                    .map(|&(c, r)| (c as usize, r as usize))
                    .collect(),
            );
        }
    }
    if loops.is_empty() {
        return Err(no_loop());
    }
    // Loop index and position of each loop cell (first pass wins).
    let mut owner: Vec<Option<(usize, usize)>> = vec![None; w * h];
    for (k, lp) in loops.iter().enumerate() {
        for (i, &(c, r)) in lp.iter().enumerate() {
            owner[r * w + c].get_or_insert((k, i));
        }
    }
    let mut planner = passage_planner(world, offset_m).ok_or_else(no_loop)?;
    // Prim: join the nearest loop not yet on the route, until none is
    // reachable.
    let mut on_route = vec![false; loops.len()];
    on_route[0] = true;
    let mut joins: Vec<Vec<Join>> = vec![Vec::new(); loops.len()];
    let cell = |(col, row): (usize, usize)| GridCell { col, row };
    loop {
        let sources: Vec<GridCell> = (0..loops.len())
            .filter(|&k| on_route[k])
            .flat_map(|k| loops[k].iter().map(|&p| cell(p)))
            .filter(|&c| planner.is_passable(c))
            .collect();
        let mut found = None;
        let searched =
            planner.distance_field_until(&sources, |c, _| match owner[c.row * w + c.col] {
                Some((k, _)) if !on_route[k] => {
                    found = Some(c);
                    false
                }
                _ => true,
            });
        let Some(to) = found.filter(|_| searched.is_ok()) else {
            break;
        };
        // The nearest route cell to it, then the way itself.
        let mut from = None;
        let _ = planner.distance_field_until(&[to], |c, _| match owner[c.row * w + c.col] {
            Some((k, _)) if on_route[k] => {
                from = Some(c);
                false
            }
            _ => true,
        });
        let Some(from) = from else { break };
        let Ok(way) = planner.plan(from, to, Algorithm::default()) else {
            break;
        };
        let (Some((kf, pf)), Some((kt, pt))) =
            (owner[from.row * w + from.col], owner[to.row * w + to.col])
        else {
            break;
        };
        on_route[kt] = true;
        joins[kf].push(Join {
            at: pf,
            way: way.cells,
            child: kt,
            entry: pt,
        });
    }
    // The tour: each loop from its entry once around, with the rooms joined
    // to it visited on the way. Ends of ways are kept when thinning.
    let mut tour: Vec<((usize, usize), bool)> = Vec::new();
    emit_loop(0, 0, &loops, &joins, &mut tour);
    tour.dedup_by(|a, b| a.0 == b.0);
    let step = ((0.25 / res).round() as usize).max(1);
    let mut points: Vec<(f64, f64)> = Vec::new();
    let mut since = step;
    for (i, &((c, r), key)) in tour.iter().enumerate() {
        if key || since >= step || i + 1 == tour.len() {
            points.push(world.cell_center(c, r));
            since = 0;
        }
        since += 1;
    }
    if points.len() < 4 {
        return Err(no_loop());
    }
    Ok(Route {
        points,
        closed: true,
    })
}

/// A room's loop joined to another's: leave loop at position `at`, follow
/// `way` (its first cell on this loop, its last on the child's), drive
/// loop `child` from position `entry`, come back.
#[derive(Debug, Clone)]
struct Join {
    at: usize,
    way: Vec<GridCell>,
    child: usize,
    entry: usize,
}

/// Appends loop `k` from position `entry` once around to `tour` (closed:
/// the entry cell again at the end), with the way out to every room joined
/// at a position, that room's tour, and the way back.
fn emit_loop(
    k: usize,
    entry: usize,
    loops: &[Vec<(usize, usize)>],
    joins: &[Vec<Join>],
    tour: &mut Vec<((usize, usize), bool)>,
) {
    let n = loops[k].len();
    for s in 0..=n {
        let i = (entry + s) % n;
        tour.push((loops[k][i], s == 0 || s == n));
        if s == n {
            break;
        }
        for j in joins[k].iter().filter(|j| j.at == i) {
            let cells: Vec<(usize, usize)> = j.way.iter().map(|c| (c.col, c.row)).collect();
            let last = cells.len().saturating_sub(1);
            for (j, &p) in cells.iter().enumerate() {
                tour.push((p, j == 0 || j == last));
            }
            emit_loop(j.child, j.entry, loops, joins, tour);
            for (j, &p) in cells.iter().enumerate().rev() {
                tour.push((p, j == 0 || j == last));
            }
        }
    }
}

/// The planner for the ways between rooms: cells where a disc of the least
/// clearance fits, each costing more the closer it is to an obstacle below
/// the offset ([`PASSAGE_COST_WEIGHT`]).
fn passage_planner(world: &World, offset_m: f64) -> Option<GridPlanner> {
    let (w, h) = (world.width(), world.height());
    let res = world.resolution_m();
    let min_clear_m = min_clearance_m(offset_m);
    let pass = clearance_mask(world, min_clear_m);
    let d2 = squared_distance_transform(w, h, world.blocked());
    let span = (offset_m - min_clear_m).max(res);
    let costs: Vec<u8> = pass
        .iter()
        .zip(&d2)
        .map(|(&ok, &d)| {
            if !ok {
                return 254;
            }
            let d_m = (d as f64).sqrt() * res;
            let t = ((offset_m - d_m) / span).clamp(0.0, 1.0);
            (t * 252.0).round() as u8
        })
        .collect();
    let config = PlannerConfig {
        cost_weight: PASSAGE_COST_WEIGHT,
        ..PlannerConfig::default()
    };
    GridPlanner::from_costs(w, h, &costs, config).ok()
}

/// Obstacle cells of the walls: the 8-connected obstacles that touch the
/// grid's edge or are more than `max_island_cells` across either way. The
/// others are islands.
fn wall_cells(world: &World, max_island_cells: f64) -> Vec<bool> {
    let (w, h) = (world.width(), world.height());
    let obst = label_components(w, h, world.blocked(), true, Connectivity::Eight);
    // Bounding box per obstacle: (c0, r0, c1, r1).
    let mut bbox = vec![(usize::MAX, usize::MAX, 0usize, 0usize); obst.sizes.len()];
    for (i, &l) in obst.labels.iter().enumerate() {
        let (c, r) = (i % w, i / w);
        let b = &mut bbox[l as usize];
        *b = (b.0.min(c), b.1.min(r), b.2.max(c), b.3.max(r));
    }
    let wall: Vec<bool> = bbox
        .iter()
        .enumerate()
        .map(|(l, &(c0, r0, c1, r1))| {
            l != 0
                && (c0 == 0
                    || r0 == 0
                    || c1 + 1 == w
                    || r1 + 1 == h
                    || (c1 - c0 + 1) as f64 > max_island_cells
                    || (r1 - r0 + 1) as f64 > max_island_cells)
        })
        .collect();
    obst.labels.iter().map(|&l| wall[l as usize]).collect()
}

/// Cells of a region plus its holes (what its outer boundary encloses).
fn enclosed_cells(w: usize, h: usize, inside: &[bool]) -> usize {
    let outside = label_components(w, h, inside, false, Connectivity::Four);
    let mut touches_edge = vec![false; outside.sizes.len()];
    for row in 0..h {
        for col in 0..w {
            if col == 0 || row == 0 || col + 1 == w || row + 1 == h {
                touches_edge[outside.labels[row * w + col] as usize] = true;
            }
        }
    }
    let holes: usize = (1..outside.sizes.len())
        .filter(|&l| !touches_edge[l])
        .map(|l| outside.sizes[l])
        .sum();
    inside.iter().filter(|&&b| b).count() + holes
}

/// The outer boundary of the region `inside` (one 8-connected region) as a
/// closed route, one point per ~0.25 m.
fn trace_loop(world: &World, inside: &[bool], offset_m: f64) -> Result<Route, RouteError> {
    let (w, h) = (world.width(), world.height());
    let no_loop = || RouteError::NoLoop { offset_m };
    let start = inside.iter().position(|&b| b).ok_or_else(no_loop)?;
    let at = |c: i64, r: i64| {
        c >= 0
            && r >= 0
            && (c as usize) < w
            && (r as usize) < h
            && inside[r as usize * w + c as usize]
    };
    let cells = trace_outer(at, ((start % w) as i64, (start / w) as i64));
    if cells.len() < 8 {
        return Err(no_loop());
    }
    let step = ((0.25 / world.resolution_m()).round() as usize).max(1);
    let mut points: Vec<(f64, f64)> = cells
        .iter()
        .step_by(step)
        .map(|&(c, r)| world.cell_center(c as usize, r as usize))
        .collect();
    if points.len() < 4 {
        return Err(no_loop());
    }
    // Close the loop.
    points.push(points[0]);
    Ok(Route {
        points,
        closed: true,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn around_the_conference_room_is_one_lap() {
        let world = crate::worlds::builtin("conference_room").unwrap();
        let r = plan_around(&world, AROUND_OFFSET_M).unwrap();
        // Interior 10 × 8 m less 2 × 0.6 m offset: about 2·(8.8 + 6.8) m, a bit more around furniture.
        let l = r.length_m();
        assert!(
            l > 28.0 && l < 40.0,
            "loop of {l} m with {} points",
            r.points.len()
        );
    }
}
