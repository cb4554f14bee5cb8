//! Walking a ray through the grid cell by cell (Amanatides & Woo 1987), the
//! primitive under both simulated sensors.

use crate::world::{Extent, World};
use std::ops::ControlFlow;

/// One cell a ray crosses: its indices and the distances (metres from the ray
/// start, along the ray) where the ray enters and leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellCrossing {
    pub col: i64,
    pub row: i64,
    pub enter_m: f64,
    pub exit_m: f64,
}

/// A ray in grid units (cells), set up for a cell-by-cell walk.
#[derive(Debug, Clone, Copy)]
struct Ray {
    res: f64,
    /// Start, in cells (fractional).
    gx: f64,
    gy: f64,
    /// Unit direction in the grid frame.
    dx: f64,
    dy: f64,
    w: i64,
    h: i64,
    /// The start cell.
    col0: i64,
    row0: i64,
    max_cells: f64,
    step_c: i64,
    step_r: i64,
    /// Ray length per column / row crossed.
    t_dx: f64,
    t_dy: f64,
}

impl Ray {
    /// None when the start is not finite or outside the grid.
    fn new(world: &World, x: f64, y: f64, angle_rad: f64, max_m: f64) -> Option<Ray> {
        let (dy, dx) = (angle_rad - world.grid().origin().yaw).sin_cos();
        Ray::with_grid_dir(world, x, y, (dx, dy), max_m)
    }

    /// The ray along the world-frame unit vector `dir` (turned into the
    /// grid's frame here; no trigonometry when the grid is not rotated).
    fn with_dir(world: &World, x: f64, y: f64, dir: (f64, f64), max_m: f64) -> Option<Ray> {
        let yaw = world.grid().origin().yaw;
        let d = if yaw == 0.0 {
            dir
        } else {
            let (s, c) = yaw.sin_cos();
            (c * dir.0 + s * dir.1, c * dir.1 - s * dir.0)
        };
        Ray::with_grid_dir(world, x, y, d, max_m)
    }

    fn with_grid_dir(
        world: &World,
        x: f64,
        y: f64,
        (dx, dy): (f64, f64),
        max_m: f64,
    ) -> Option<Ray> {
        let grid = world.grid();
        let res = grid.resolution_m();
        // An unrotated grid's transform, exactly as world_to_grid_f computes
        // it (cos 0 = 1, sin 0 = 0) but without its two sincos calls: the
        // Kinect starts 640 rays per frame.
        let o = grid.origin();
        let (gx, gy) = if o.yaw == 0.0 {
            ((x - o.x) / res, (y - o.y) / res)
        } else {
            grid.world_to_grid_f(x, y)
        };
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        let col0 = floor_i64(gx);
        let row0 = floor_i64(gy);
        if !(gx.is_finite() && gy.is_finite()) || col0 < 0 || row0 < 0 || col0 >= w || row0 >= h {
            return None;
        }
        let inv = |d: f64| {
            if d != 0.0 {
                1.0 / d.abs()
            } else {
                f64::INFINITY
            }
        };
        Some(Ray {
            res,
            gx,
            gy,
            dx,
            dy,
            w,
            h,
            col0,
            row0,
            max_cells: max_m / res,
            step_c: if dx > 0.0 { 1 } else { -1 },
            step_r: if dy > 0.0 { 1 } else { -1 },
            t_dx: inv(dx),
            t_dy: inv(dy),
        })
    }

    /// Ray parameter (cells from the start) where the ray leaves column `c`.
    fn exit_x(&self, c: f64) -> f64 {
        if self.dx > 0.0 {
            (c + 1.0 - self.gx) * self.t_dx
        } else if self.dx < 0.0 {
            (self.gx - c) * self.t_dx
        } else {
            f64::INFINITY
        }
    }

    /// Ray parameter where the ray leaves row `r`.
    fn exit_y(&self, r: f64) -> f64 {
        if self.dy > 0.0 {
            (r + 1.0 - self.gy) * self.t_dy
        } else if self.dy < 0.0 {
            (self.gy - r) * self.t_dy
        } else {
            f64::INFINITY
        }
    }
}

/// Visits the cells the ray from world point (x, y) along world heading
/// `angle_rad` crosses, in order, until `max_m`, the grid's edge, or the
/// visitor breaks. Returns the visitor's break value, if any.
pub fn walk<B>(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    max_m: f64,
    mut visit: impl FnMut(CellCrossing) -> ControlFlow<B>,
) -> Option<B> {
    let ray = Ray::new(world, x, y, angle_rad, max_m)?;
    let Ray {
        res,
        w,
        h,
        max_cells,
        step_c,
        step_r,
        t_dx,
        t_dy,
        ..
    } = ray;
    let (mut col, mut row) = (ray.col0, ray.row0);
    let mut t_max_x = ray.exit_x(col as f64);
    let mut t_max_y = ray.exit_y(row as f64);
    let mut t = 0.0f64;
    loop {
        let t_next = t_max_x.min(t_max_y);
        let crossing = CellCrossing {
            col,
            row,
            enter_m: t * res,
            exit_m: t_next.min(max_cells) * res,
        };
        if let ControlFlow::Break(b) = visit(crossing) {
            return Some(b);
        }
        if t_next >= max_cells {
            return None;
        }
        t = t_next;
        if t_max_x < t_max_y {
            col += step_c;
            t_max_x += t_dx;
        } else {
            row += step_r;
            t_max_y += t_dy;
        }
        if col < 0 || row < 0 || col >= w || row >= h {
            return None;
        }
    }
}

/// Where a jumping walk stands: the cell, the ray parameter where it entered
/// it, and where the ray leaves the current column and row.
#[derive(Clone, Copy)]
struct WalkState {
    col: i64,
    row: i64,
    t: f64,
    t_max_x: f64,
    t_max_y: f64,
}

impl WalkState {
    fn start(ray: &Ray) -> WalkState {
        WalkState {
            col: ray.col0,
            row: ray.row0,
            t: 0.0,
            t_max_x: ray.exit_x(ray.col0 as f64),
            t_max_y: ray.exit_y(ray.row0 as f64),
        }
    }
}

/// One step of the jumping walk ([`walk_hits`]): the non-empty crossing
/// met (with its cell's extent), if any, and whether the walk goes on.
#[inline(always)]
fn advance(
    ray: &Ray,
    s: &mut WalkState,
    clear: &[u8],
    ext: &[Extent],
) -> (Option<(CellCrossing, Extent)>, bool) {
    let Ray {
        res,
        gx,
        gy,
        dx,
        dy,
        w,
        h,
        max_cells,
        step_c,
        step_r,
        t_dx,
        t_dy,
        ..
    } = *ray;
    let (col, row, t) = (s.col, s.row, s.t);
    let i = (row * w + col) as usize;
    let r = clear.get(i).copied().unwrap_or(1);
    let e = ext.get(i).copied().unwrap_or(Extent::EMPTY);
    // The crossing of this cell (or square) when it is not empty, leaving at t_out.
    let crossing = |t_out: f64| {
        (!e.is_empty()).then_some((
            CellCrossing {
                col,
                row,
                enter_m: t * res,
                exit_m: t_out.min(max_cells) * res,
            },
            e,
        ))
    };
    if r >= 2 {
        // Leave the square of cells [col ± k] × [row ± k] in one step.
        let k = (r - 1) as f64;
        let tx = ray.exit_x(col as f64 + k * step_c as f64);
        let ty = ray.exit_y(row as f64 + k * step_r as f64);
        let t_exit = tx.min(ty);
        let hit = crossing(t_exit);
        if t_exit >= max_cells {
            return (hit, false);
        }
        s.t = t_exit;
        s.col = floor_i64(gx + t_exit * dx);
        s.row = floor_i64(gy + t_exit * dy);
        if s.col < 0 || s.row < 0 || s.col >= w || s.row >= h {
            return (hit, false);
        }
        s.t_max_x = ray.exit_x(s.col as f64).max(t_exit);
        s.t_max_y = ray.exit_y(s.row as f64).max(t_exit);
        return (hit, true);
    }
    let t_next = s.t_max_x.min(s.t_max_y);
    let hit = crossing(t_next);
    if t_next >= max_cells {
        return (hit, false);
    }
    s.t = t_next;
    if s.t_max_x < s.t_max_y {
        s.col += step_c;
        s.t_max_x += t_dx;
    } else {
        s.row += step_r;
        s.t_max_y += t_dy;
    }
    let more = !(s.col < 0 || s.row < 0 || s.col >= w || s.row >= h);
    (hit, more)
}

/// Visits, in order, the non-empty stretches of the ray (same arguments and
/// stopping rules as [`walk`]), jumping across uniform space by the world's
/// [`World::clearance`]: from a cell of clearance R ≥ 2 the ray leaves the
/// (2R − 1)-cell square of one extent around it in one step. Empty squares
/// are skipped; a non-empty one is visited as one crossing from where the
/// ray entered the cell to where it leaves the square (its `col`/`row` are
/// the entry cell's), so consecutive crossings of one extent join up
/// exactly. Distances after a jump are recomputed from the ray's origin, so
/// they agree with [`walk`]'s to rounding.
pub fn walk_hits<B>(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    max_m: f64,
    mut visit: impl FnMut(CellCrossing) -> ControlFlow<B>,
) -> Option<B> {
    let ray = Ray::new(world, x, y, angle_rad, max_m)?;
    let (clear, ext) = (world.clearance(), world.extents());
    let mut s = WalkState::start(&ray);
    loop {
        let (hit, more) = advance(&ray, &mut s, clear, ext);
        if let Some((c, _)) = hit {
            if let ControlFlow::Break(b) = visit(c) {
                return Some(b);
            }
        }
        if !more {
            return None;
        }
    }
}

/// One ray of [`walk_hits_lanes`]: start (x, y), world-frame unit
/// direction (cos, sin of its heading), length.
#[derive(Debug, Clone, Copy)]
pub struct RaySpec {
    pub x: f64,
    pub y: f64,
    pub dir: (f64, f64),
    pub max_m: f64,
}

/// [`walk_hits`] for `L` rays at once, in lockstep, so their (serial,
/// latency-bound) walks overlap in the processor: lane j's non-empty
/// crossings, with their cells' extents, are appended to `out[j]` in order,
/// exactly as [`walk_hits`] would visit them, until the ray's end or the
/// first crossing whose extent satisfies `stop` (appended too).
pub fn walk_hits_lanes<const L: usize>(
    world: &World,
    rays: &[RaySpec; L],
    stop: impl Fn(&Extent) -> bool,
    out: &mut [Vec<(CellCrossing, Extent)>; L],
) {
    let (clear, ext) = (world.clearance(), world.extents());
    let mut lanes: [Option<(Ray, WalkState)>; L] = [None; L];
    for (lane, r) in lanes.iter_mut().zip(rays) {
        *lane = Ray::with_dir(world, r.x, r.y, r.dir, r.max_m).map(|ray| {
            let s = WalkState::start(&ray);
            (ray, s)
        });
    }
    for o in out.iter_mut() {
        o.clear();
    }
    let mut live = lanes.iter().filter(|l| l.is_some()).count();
    while live > 0 {
        for (lane, o) in lanes.iter_mut().zip(out.iter_mut()) {
            let Some((ray, s)) = lane else { continue };
            let (hit, mut more) = advance(ray, s, clear, ext);
            if let Some((c, e)) = hit {
                o.push((c, e));
                more &= !stop(&e);
            }
            if !more {
                *lane = None;
                live -= 1;
            }
        }
    }
}

/// ⌊x⌋ without a libm call (x well inside the i64 range).
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    i - ((i as f64) > x) as i64
}

/// Distance to the first cell whose obstacle contains `height_m`, or `None`
/// within `max_m`.
pub fn cast_at_height(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    height_m: f64,
    max_m: f64,
) -> Option<f64> {
    let w = world.width();
    let ext = world.extents();
    walk(world, x, y, angle_rad, max_m, |c| {
        if ext[c.row as usize * w + c.col as usize].contains_height(height_m) {
            ControlFlow::Break(c.enter_m)
        } else {
            ControlFlow::Continue(())
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Extent;
    use sweeper_map::{CellState, OccupancyGrid, Pose2};

    fn boxed() -> World {
        let g =
            OccupancyGrid::new(40, 40, 0.1, Pose2::new(-2.0, -2.0, 0.0), CellState::Free).unwrap();
        let mut e = vec![Extent::EMPTY; 1600];
        for i in 0..40 {
            e[i] = Extent::WALL;
            e[39 * 40 + i] = Extent::WALL;
            e[i * 40] = Extent::WALL;
            e[i * 40 + 39] = Extent::WALL;
        }
        World::from_extents(g, e, None).unwrap()
    }

    #[test]
    fn hits_walls_at_their_faces() {
        let w = boxed();
        // Inner faces at ±1.9 m.
        let r = cast_at_height(&w, 0.0, 0.0, 0.0, 0.3, 10.0).unwrap();
        assert!((r - 1.9).abs() < 1e-9, "{r}");
        let r = cast_at_height(&w, 0.0, 0.0, std::f64::consts::PI, 0.3, 10.0).unwrap();
        assert!((r - 1.9).abs() < 1e-9, "{r}");
        let r = cast_at_height(&w, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.3, 10.0).unwrap();
        assert!((r - 1.9 * 2f64.sqrt()).abs() < 1e-9, "{r}");
        assert!(cast_at_height(&w, 0.0, 0.0, 0.0, 0.3, 1.0).is_none());
    }

    #[test]
    fn jumping_walk_crosses_the_same_solids() {
        // Stretches of consecutive cells with one non-empty extent, as
        // (extent, enter, exit): cell by cell and with jumps.
        fn solids(world: &World, cells: &[CellCrossing]) -> Vec<(crate::world::Extent, f64, f64)> {
            let mut out: Vec<(crate::world::Extent, f64, f64)> = Vec::new();
            for c in cells {
                let e = world.extent(c.col, c.row).unwrap();
                match out.last_mut() {
                    Some(last) if last.0 == e && (last.2 - c.enter_m).abs() < 1e-9 => {
                        last.2 = c.exit_m
                    }
                    _ => out.push((e, c.enter_m, c.exit_m)),
                }
            }
            out
        }
        let world = crate::worlds::builtin("conference_room").unwrap();
        let mut compared = 0;
        for i in 0..2000 {
            let (x, y) = (0.5 + (i % 37) as f64 * 0.26, 2.1 + (i % 29) as f64 * 0.27);
            let a = i as f64 * 0.7311;
            let mut all = Vec::new();
            walk(&world, x, y, a, 8.0, |c| {
                if !world.extent(c.col, c.row).unwrap().is_empty() {
                    all.push(c);
                }
                ControlFlow::<()>::Continue(())
            });
            let mut hits = Vec::new();
            walk_hits(&world, x, y, a, 8.0, |c| {
                hits.push(c);
                ControlFlow::<()>::Continue(())
            });
            let (sa, sh) = (solids(&world, &all), solids(&world, &hits));
            // A jump may land exactly on a corner and skip a corner-touching
            // cell; otherwise the solids agree to rounding.
            if sa.len() != sh.len() {
                assert!(
                    sa.len().abs_diff(sh.len()) <= 1,
                    "ray {i}: {sa:?} vs {sh:?}"
                );
                continue;
            }
            for (p, q) in sa.iter().zip(&sh) {
                assert_eq!(p.0, q.0, "ray {i}");
                assert!(
                    (p.1 - q.1).abs() < 1e-9 && (p.2 - q.2).abs() < 1e-9,
                    "ray {i}: {p:?} vs {q:?}"
                );
            }
            compared += sh.len();
        }
        assert!(compared > 3_000, "{compared}");
    }

    #[test]
    fn lanes_walk_exactly_as_single_rays() {
        let world = crate::worlds::builtin("conference_room").unwrap();
        let mut out: [Vec<(CellCrossing, Extent)>; 4] = Default::default();
        for i in 0..500 {
            let (x, y) = (0.5 + (i % 37) as f64 * 0.26, 2.1 + (i % 29) as f64 * 0.27);
            let specs: [RaySpec; 4] = std::array::from_fn(|j| {
                let a = i as f64 * 0.7311 + j as f64 * 0.9;
                RaySpec {
                    x,
                    y,
                    dir: (a.cos(), a.sin()),
                    max_m: 3.0 + j as f64 * 2.0,
                }
            });
            // Stop at walls in lanes 0 and 1 only.
            let wall = |e: &Extent| e.top_m == f32::INFINITY;
            walk_hits_lanes(&world, &specs, wall, &mut out);
            for (j, (s, got)) in specs.iter().zip(&out).enumerate() {
                let mut want = Vec::new();
                let ray = Ray::with_dir(&world, s.x, s.y, s.dir, s.max_m).unwrap();
                let mut st = WalkState::start(&ray);
                loop {
                    let (hit, more) = advance(&ray, &mut st, world.clearance(), world.extents());
                    if let Some(h) = hit {
                        want.push(h);
                        if wall(&h.1) {
                            break;
                        }
                    }
                    if !more {
                        break;
                    }
                }
                assert_eq!(got, &want, "ray {i} lane {j}");
                // And the extents are the cells' own.
                for (c, e) in got {
                    assert_eq!(world.extent(c.col, c.row), Some(*e));
                }
            }
            // walk_hits visits the same crossings as the lane walk without a stop.
            let a = i as f64 * 0.7311;
            let spec = [RaySpec {
                x,
                y,
                dir: (a.cos(), a.sin()),
                max_m: 8.0,
            }];
            let mut one: [Vec<(CellCrossing, Extent)>; 1] = Default::default();
            walk_hits_lanes(&world, &spec, |_| false, &mut one);
            let mut cells = Vec::new();
            walk_hits(&world, x, y, a, 8.0, |c| {
                cells.push(c);
                ControlFlow::<()>::Continue(())
            });
            assert_eq!(one[0].len(), cells.len(), "ray {i}");
            for ((c, _), d) in one[0].iter().zip(&cells) {
                assert_eq!((c.col, c.row), (d.col, d.row), "ray {i}");
                assert!((c.enter_m - d.enter_m).abs() < 1e-9 && (c.exit_m - d.exit_m).abs() < 1e-9);
            }
        }
    }
}
