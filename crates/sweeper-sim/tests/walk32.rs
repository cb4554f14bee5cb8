//! The f32 band walk (`walk_hits_many_band32`, the Kinect's) against the
//! f64 band walk on many random rays in random worlds: the same crossed
//! cells and extents, distances within 1e-4 m, except for rays that pass
//! within 1e-4 cells of a cell corner (where the f64 walk may go on
//! diagonally, and the f32 walk, its exit point rounded to ~1e-5 cells,
//! may visit a neighbour of the corner for no length).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::ControlFlow;
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sim::raycast::{
    walk, walk_hits_many_band, walk_hits_many_band32, RayHits, RaySpec, StopBand,
};
use sweeper_sim::world::Extent;
use sweeper_sim::World;

/// A random world: boxes of random extents (walls, low blocks, overhangs)
/// on a random grid (size, origin, sometimes rotated).
fn random_world(rng: &mut ChaCha8Rng) -> World {
    let (w, h) = (rng.random_range(20..300), rng.random_range(20..300));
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

/// True when the ray passes within `tol` cells of a cell corner: at one
/// of the f64 cell walk's face crossings the other coordinate is that
/// close to a grid line.
fn near_corner(world: &World, s: &RaySpec, tol: f64) -> bool {
    let g = world.grid();
    let mut near = false;
    let a = s.dir.1.atan2(s.dir.0);
    walk(world, s.x, s.y, a, s.max_m, |c| {
        let (x, y) = (s.x + c.exit_m * s.dir.0, s.y + c.exit_m * s.dir.1);
        let (gx, gy) = g.world_to_grid_f(x, y);
        let off = |v: f64| (v - v.round()).abs();
        if off(gx) < tol && off(gy) < tol {
            near = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    });
    near
}

#[test]
fn f32_walk_crosses_as_the_f64_walk() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let (mut a, mut b) = (RayHits::default(), RayHits::default());
    let (mut compared, mut skipped, mut crossings, mut stopped) = (0usize, 0usize, 0usize, 0usize);
    let tol_cells = 1e-4;
    for _ in 0..60 {
        let world = random_world(&mut rng);
        let g = world.grid();
        let o = g.origin();
        let (wm, hm) = (g.width_m(), g.height_m());
        // Rays from anywhere in (and a bit around) the grid, in every
        // direction, some along the axes.
        let specs: Vec<RaySpec> = (0..300)
            .map(|i| {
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
                RaySpec {
                    x: o.x + cy * u - sy * v,
                    y: o.y + sy * u + cy * v,
                    dir: (ang.cos(), ang.sin()),
                    max_m: rng.random_range(0.1..12.0),
                }
            })
            .collect();
        let bands = [
            StopBand {
                bottom_m: -1.0,
                top_m: f64::INFINITY,
            },
            StopBand {
                bottom_m: rng.random_range(0.0..0.5),
                top_m: rng.random_range(0.5..2.6),
            },
        ];
        for band in bands {
            walk_hits_many_band(&world, &specs, band, &mut a);
            walk_hits_many_band32(&world, &specs, band, &mut b);
            assert_eq!((a.len(), b.len()), (specs.len(), specs.len()));
            for (j, s) in specs.iter().enumerate() {
                if near_corner(&world, s, tol_cells) {
                    skipped += 1;
                    continue;
                }
                compared += 1;
                let (x, y) = (a.ray(j), b.ray(j));
                assert_eq!(x.len(), y.len(), "ray {j} {s:?}");
                for ((c64, e64), (c32, e32)) in x.iter().zip(y) {
                    assert_eq!(
                        (c64.col, c64.row, e64),
                        (c32.col, c32.row, e32),
                        "ray {j} {s:?}"
                    );
                    assert!(
                        (c64.enter_m - c32.enter_m).abs() < 1e-4
                            && (c64.exit_m - c32.exit_m).abs() < 1e-4,
                        "ray {j} {s:?}: {c64:?} vs {c32:?}"
                    );
                }
                crossings += x.len();
                stopped += x.last().is_some_and(|(_, e)| band.stops(e)) as usize;
            }
        }
    }
    // Not vacuous: most rays compared, many crossings, many stops.
    eprintln!("{compared} rays compared, {skipped} near a corner skipped, {crossings} crossings, {stopped} stops");
    assert!(compared > 25_000, "{compared} compared");
    assert!(skipped * 50 < compared, "{skipped} skipped of {compared}");
    assert!(
        crossings > 50_000 && stopped > 2_000,
        "{crossings} crossings, {stopped} stopped"
    );
}
