//! The one ray walk under both simulated sensors: Amanatides & Woo's cell
//! walk (1987), jumping across uniform space.
//!
//! A ray is walked in grid units. From a cell of clearance R
//! ([`World::clearance`]: every cell within R − 1 cells, Chebyshev, holds the
//! same extent) the ray leaves the square [col ± (R − 1)] × [row ± (R − 1)]
//! in one step: its exit is the nearer of the square's far column and far
//! row, each the current cell's exit plus R − 1 cell lengths along that axis.
//! With R = 1 this is exactly Amanatides & Woo's step. The next cell is the
//! one the ray is in just past the exit (nudged [`NUDGE_CELLS`] along the
//! ray, so the face is passed for certain and no axis goes backwards). Open
//! floor costs a handful of steps instead of one per cell; the crossings
//! reported are the same stretches a cell-by-cell walk would report, joined
//! where neighbouring cells hold the same extent (tested).

use crate::world::{Extent, World};

/// A stretch of a ray inside one uniform square of cells: the cell where the
/// ray entered it, and the distances (metres from the ray start, along the
/// ray) where the ray enters and leaves the square.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CellCrossing {
    pub col: i64,
    pub row: i64,
    pub enter_m: f64,
    pub exit_m: f64,
}

/// How far along the ray (cells) the walk looks for the next cell past a
/// square's face: far above rounding (~1e-13 cells in grids of thousands of
/// cells), far below anything the sensors resolve (5e-11 m in 5 cm cells).
const NUDGE_CELLS: f64 = 1e-9;

/// Where rays start: a world point in the grid's frame (cells), with the
/// grid's rotation, computed once for all the rays of a scan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RayStart {
    gx: f64,
    gy: f64,
    /// Sine and cosine of the grid origin's yaw.
    sin: f64,
    cos: f64,
}

impl RayStart {
    pub fn new(world: &World, (x, y): (f64, f64)) -> RayStart {
        let (gx, gy) = world.grid().world_to_grid_f(x, y);
        let (sin, cos) = world.grid().origin().yaw.sin_cos();
        RayStart { gx, gy, sin, cos }
    }
}

/// Walks the ray from `from` along the world-frame unit vector `dir` for
/// `max_m` metres, appending to `out` every non-empty stretch it crosses,
/// in order, with its extent; the walk ends at `max_m`, at the grid's edge,
/// or after the first stretch whose extent `stop` accepts. A start outside
/// the grid, or a direction that is zero or not finite, gives no stretch.
/// `jump` = false walks cell by cell (the reference the jumping walk is
/// tested against).
pub(crate) fn walk_hits(
    world: &World,
    from: &RayStart,
    dir: (f64, f64),
    max_m: f64,
    stop: impl Fn(&Extent) -> bool,
    jump: bool,
    out: &mut Vec<(CellCrossing, Extent)>,
) {
    let res = world.resolution_m();
    // The direction in the grid's frame.
    let RayStart { gx, gy, sin, cos } = *from;
    let (dx, dy) = (cos * dir.0 + sin * dir.1, cos * dir.1 - sin * dir.0);
    if !(gx.is_finite() && gy.is_finite() && dx.is_finite() && dy.is_finite())
        || (dx == 0.0 && dy == 0.0)
    {
        return;
    }
    let (w, h) = (world.width() as i64, world.height() as i64);
    // The cell of grid point (x, y), if inside the grid (truncation is the
    // floor for x, y ≥ 0).
    let cell = |x: f64, y: f64| -> Option<(i64, i64)> {
        let (c, r) = (x as i64, y as i64);
        (x >= 0.0 && y >= 0.0 && c < w && r < h).then_some((c, r))
    };
    let Some((mut col, mut row)) = cell(gx, gy) else {
        return;
    };
    // The ray leaves column c at ray parameter (cells) (c − ox)·ax:
    // (c + 1 − gx)/dx going right, (gx − c)/|dx| going left, so ox is gx − 1
    // or gx and ax = 1/dx either way; each further column crossed adds
    // jx = 1/|dx|. An axis the ray runs along is never left (ox = −∞).
    let axis = |g: f64, d: f64| -> (f64, f64, f64) {
        match d {
            d if d > 0.0 => (g - 1.0, 1.0 / d, 1.0 / d),
            d if d < 0.0 => (g, 1.0 / d, -1.0 / d),
            _ => (f64::NEG_INFINITY, 1.0, 0.0),
        }
    };
    let (ox, ax, jx) = axis(gx, dx);
    let (oy, ay, jy) = axis(gy, dy);
    let sign = |d: f64| match d {
        d if d > 0.0 => 1.0,
        d if d < 0.0 => -1.0,
        _ => 0.0,
    };
    let (px, py) = (gx + NUDGE_CELLS * sign(dx), gy + NUDGE_CELLS * sign(dy));
    let max_cells = max_m / res;
    let (clear, ext) = (world.clearance(), world.extents());
    let mut t = 0.0f64;
    loop {
        let i = (row * w + col) as usize;
        let e = ext.get(i).copied().unwrap_or(Extent::EMPTY);
        let k = if jump {
            f64::from(clear.get(i).copied().unwrap_or(1).max(1) - 1)
        } else {
            0.0
        };
        let t_exit = ((col as f64 - ox) * ax + k * jx).min((row as f64 - oy) * ay + k * jy);
        let t_out = t_exit.max(t);
        if !e.is_empty() {
            out.push((
                CellCrossing {
                    col,
                    row,
                    enter_m: t * res,
                    exit_m: t_out.min(max_cells) * res,
                },
                e,
            ));
            if stop(&e) {
                return;
            }
        }
        if t_out >= max_cells || !t_out.is_finite() {
            return;
        }
        t = t_out;
        match cell(px + t_exit * dx, py + t_exit * dy) {
            Some(c) => (col, row) = c,
            None => return,
        }
    }
}

/// Distance along the ray to the first cell whose obstacle contains
/// `height_m` (where the ray enters it), within `max_m`.
pub(crate) fn cast_at_height(
    world: &World,
    from: &RayStart,
    dir: (f64, f64),
    height_m: f64,
    max_m: f64,
    out: &mut Vec<(CellCrossing, Extent)>,
) -> Option<f64> {
    out.clear();
    let hit = |e: &Extent| e.contains_height(height_m);
    walk_hits(world, from, dir, max_m, hit, true, out);
    out.last().filter(|(_, e)| hit(e)).map(|(c, _)| c.enter_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use sweeper_map::{CellState, OccupancyGrid, Pose2};

    /// A random world: boxes of random extents (walls, low blocks,
    /// overhangs) on a random grid (size, origin, sometimes rotated).
    fn random_world(rng: &mut ChaCha8Rng) -> World {
        let (w, h) = (rng.random_range(20..200), rng.random_range(20..200));
        let yaw = if rng.random_bool(0.25) {
            rng.random_range(-3.0..3.0)
        } else {
            0.0
        };
        let origin = Pose2::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
            yaw,
        );
        let grid = OccupancyGrid::new(w, h, 0.05, origin, CellState::Free).unwrap();
        let mut e = vec![Extent::EMPTY; w * h];
        for _ in 0..rng.random_range(0..40) {
            let (c0, r0) = (rng.random_range(0..w), rng.random_range(0..h));
            let (c1, r1) = (
                (c0 + rng.random_range(1..30)).min(w),
                (r0 + rng.random_range(1..30)).min(h),
            );
            let ext = match rng.random_range(0..3) {
                0 => Extent::WALL,
                1 => Extent::block(rng.random_range(0.05..1.5)),
                _ => Extent {
                    bottom_m: rng.random_range(0.3..0.8),
                    top_m: rng.random_range(0.8..2.0),
                },
            };
            for r in r0..r1 {
                for c in c0..c1 {
                    e[r * w + c] = ext;
                }
            }
        }
        e[0] = Extent::EMPTY;
        World::from_extents(grid, e, None).unwrap()
    }

    /// Joins neighbouring stretches of one extent (as the sensors do).
    fn joined(hits: &[(CellCrossing, Extent)]) -> Vec<(f64, f64, Extent)> {
        let mut out: Vec<(f64, f64, Extent)> = Vec::new();
        for (c, e) in hits {
            match out.last_mut() {
                Some(last) if last.2 == *e && (c.enter_m - last.1).abs() < 1e-9 => {
                    last.1 = c.exit_m
                }
                _ => out.push((c.enter_m, c.exit_m, *e)),
            }
        }
        out
    }

    #[test]
    fn jumping_walk_crosses_the_same_solids_as_the_cell_walk() {
        let mut rng = ChaCha8Rng::seed_from_u64(32);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let (mut rays, mut solids, mut stopped, mut jumps) = (0usize, 0usize, 0usize, 0usize);
        for _ in 0..40 {
            let world = random_world(&mut rng);
            let g = world.grid();
            let o = g.origin();
            let (wm, hm) = (g.width_m(), g.height_m());
            let band = (rng.random_range(0.0..0.5), rng.random_range(0.5..2.6));
            for i in 0..200 {
                let (u, v) = (
                    rng.random_range(-0.05..1.05) * wm,
                    rng.random_range(-0.05..1.05) * hm,
                );
                let (sy, cy) = o.yaw.sin_cos();
                let ang = if i % 20 == 0 {
                    o.yaw + f64::from(rng.random_range(0..4)) * std::f64::consts::FRAC_PI_2
                } else {
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
                };
                let from = (o.x + cy * u - sy * v, o.y + sy * u + cy * v);
                let dir = (ang.cos(), ang.sin());
                let max_m = rng.random_range(0.1..12.0);
                let stop = |e: &Extent| e.bottom_m as f64 <= band.0 && e.top_m as f64 >= band.1;
                a.clear();
                b.clear();
                walk_hits(
                    &world,
                    &RayStart::new(&world, from),
                    dir,
                    max_m,
                    stop,
                    true,
                    &mut a,
                );
                walk_hits(
                    &world,
                    &RayStart::new(&world, from),
                    dir,
                    max_m,
                    stop,
                    false,
                    &mut b,
                );
                jumps += b.len().saturating_sub(a.len());
                let (ja, jb) = (joined(&a), joined(&b));
                // Grazing a corner, the jump may pass diagonally where the
                // cell walk touches a corner cell for ~1e-9 m.
                let ja: Vec<_> = ja.into_iter().filter(|s| s.1 - s.0 > 1e-6).collect();
                let jb: Vec<_> = jb.into_iter().filter(|s| s.1 - s.0 > 1e-6).collect();
                assert_eq!(ja.len(), jb.len(), "{from:?} {dir:?} {max_m}");
                for (j, (x, y)) in ja.iter().zip(&jb).enumerate() {
                    assert_eq!(x.2, y.2);
                    assert!((x.0 - y.0).abs() < 1e-6, "{from:?} {dir:?}: {x:?} {y:?}");
                    // A stopping solid ends where its first square ends: the
                    // jump's square is larger than the cell.
                    if j + 1 < ja.len() || !stop(&x.2) {
                        assert!((x.1 - y.1).abs() < 1e-6, "{from:?} {dir:?}: {x:?} {y:?}");
                    }
                }
                rays += 1;
                solids += ja.len();
                stopped += a.last().is_some_and(|(_, e)| stop(e)) as usize;
            }
        }
        assert!(rays == 8_000 && solids > 5_000 && stopped > 1_000 && jumps > 10_000);
    }

    #[test]
    fn a_wall_at_a_known_distance_is_hit_where_it_starts() {
        // A 10 × 4 m room of 5 cm cells with a wall from x = 7.0 m.
        let grid = OccupancyGrid::new(200, 80, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        let mut e = vec![Extent::EMPTY; 200 * 80];
        for r in 0..80 {
            for c in 140..200 {
                e[r * 200 + c] = Extent::WALL;
            }
        }
        let world = World::from_extents(grid, e, None).unwrap();
        let mut buf = Vec::new();
        let d = cast_at_height(
            &world,
            &RayStart::new(&world, (1.0, 2.0)),
            (1.0, 0.0),
            0.3,
            12.0,
            &mut buf,
        );
        assert!((d.unwrap() - 6.0).abs() < 1e-9, "{d:?}");
        let (s, c) = 0.3f64.sin_cos();
        let d = cast_at_height(
            &world,
            &RayStart::new(&world, (1.0, 1.0)),
            (c, s),
            0.3,
            12.0,
            &mut buf,
        );
        assert!((d.unwrap() - 6.0 / c).abs() < 1e-9, "{d:?}");
        // Looking away, and too short a ray: nothing.
        assert!(cast_at_height(
            &world,
            &RayStart::new(&world, (1.0, 2.0)),
            (-1.0, 0.0),
            0.3,
            12.0,
            &mut buf
        )
        .is_none());
        assert!(cast_at_height(
            &world,
            &RayStart::new(&world, (1.0, 2.0)),
            (1.0, 0.0),
            0.3,
            5.9,
            &mut buf
        )
        .is_none());
        // Outside the grid or without a direction: nothing.
        assert!(cast_at_height(
            &world,
            &RayStart::new(&world, (-1.0, 2.0)),
            (1.0, 0.0),
            0.3,
            12.0,
            &mut buf
        )
        .is_none());
        assert!(cast_at_height(
            &world,
            &RayStart::new(&world, (1.0, 2.0)),
            (0.0, 0.0),
            0.3,
            12.0,
            &mut buf
        )
        .is_none());
    }
}
