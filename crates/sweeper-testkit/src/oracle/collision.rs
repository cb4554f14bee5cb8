//! Collision, exactly: a robot disc centred at p collides when some obstacle
//! cell centre lies within the robot radius of p (distance ≤ radius). A path
//! collides where any point of its polyline does.

use super::{point_segment_distance, Grid};

/// Smallest distance (metres) from point `p` to an obstacle cell centre, or
/// infinity without obstacles. Brute force over every obstacle cell.
pub fn clearance_m(grid: &Grid, obstacle: &[bool], p: (f64, f64)) -> f64 {
    assert_eq!(obstacle.len(), grid.len(), "obstacle mask size");
    let mut best = f64::INFINITY;
    for (i, &o) in obstacle.iter().enumerate() {
        if o {
            let (x, y) = grid.centre(i);
            best = best.min((x - p.0).hypot(y - p.1));
        }
    }
    best
}

/// True when a disc of `radius_m` at `p` collides.
pub fn collides(grid: &Grid, obstacle: &[bool], p: (f64, f64), radius_m: f64) -> bool {
    clearance_m(grid, obstacle, p) <= radius_m
}

/// Indices of the poses at which the robot collides.
pub fn colliding_poses(
    grid: &Grid,
    obstacle: &[bool],
    poses: &[(f64, f64)],
    radius_m: f64,
) -> Vec<usize> {
    poses
        .iter()
        .enumerate()
        .filter(|(_, &p)| collides(grid, obstacle, p, radius_m))
        .map(|(i, _)| i)
        .collect()
}

/// Indices `k` of the segments `path[k]`–`path[k + 1]` that pass within
/// `radius_m` of an obstacle cell centre (exact point–segment distance; a
/// path of one point is one degenerate segment).
pub fn colliding_segments(
    grid: &Grid,
    obstacle: &[bool],
    path: &[(f64, f64)],
    radius_m: f64,
) -> Vec<usize> {
    assert_eq!(obstacle.len(), grid.len(), "obstacle mask size");
    let segs: Vec<((f64, f64), (f64, f64))> = match path.len() {
        0 => vec![],
        1 => vec![(path[0], path[0])],
        _ => path.windows(2).map(|w| (w[0], w[1])).collect(),
    };
    let res = grid.resolution_m;
    let col = |x: f64| ((x - grid.origin.0) / res).floor() as i64;
    let row = |y: f64| ((y - grid.origin.1) / res).floor() as i64;
    let mut out = Vec::new();
    for (k, &(a, b)) in segs.iter().enumerate() {
        // Every obstacle centre within the radius of the segment lies in its
        // bounding box grown by the radius (and a cell of margin); test them all.
        let c0 = (col(a.0.min(b.0) - radius_m) - 1).max(0);
        let c1 = (col(a.0.max(b.0) + radius_m) + 1).min(grid.width as i64 - 1);
        let r0 = (row(a.1.min(b.1) - radius_m) - 1).max(0);
        let r1 = (row(a.1.max(b.1) + radius_m) + 1).min(grid.height as i64 - 1);
        let hit = (r0..=r1).any(|r| {
            (c0..=c1).any(|c| {
                let i = r as usize * grid.width + c as usize;
                obstacle[i] && point_segment_distance(grid.centre(i), a, b) <= radius_m
            })
        });
        if hit {
            out.push(k);
        }
    }
    out
}

/// Smallest distance (metres) from any point of the polyline `path` to an
/// obstacle cell centre, looking no farther than `reach_m` (infinity when no
/// obstacle centre is that close).
pub fn path_clearance_m(grid: &Grid, obstacle: &[bool], path: &[(f64, f64)], reach_m: f64) -> f64 {
    assert_eq!(obstacle.len(), grid.len(), "obstacle mask size");
    let segs: Vec<((f64, f64), (f64, f64))> = match path.len() {
        0 => vec![],
        1 => vec![(path[0], path[0])],
        _ => path.windows(2).map(|w| (w[0], w[1])).collect(),
    };
    let res = grid.resolution_m;
    let col = |x: f64| ((x - grid.origin.0) / res).floor() as i64;
    let row = |y: f64| ((y - grid.origin.1) / res).floor() as i64;
    let mut best = f64::INFINITY;
    for &(a, b) in &segs {
        let c0 = (col(a.0.min(b.0) - reach_m) - 1).max(0);
        let c1 = (col(a.0.max(b.0) + reach_m) + 1).min(grid.width as i64 - 1);
        let r0 = (row(a.1.min(b.1) - reach_m) - 1).max(0);
        let r1 = (row(a.1.max(b.1) + reach_m) + 1).min(grid.height as i64 - 1);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = r as usize * grid.width + c as usize;
                if obstacle[i] {
                    let d = point_segment_distance(grid.centre(i), a, b);
                    if d <= reach_m {
                        best = best.min(d);
                    }
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 5 × 5 cells of 1 m, one obstacle at cell (2, 2) (centre (2.5, 2.5)).
    fn one_block() -> (Grid, Vec<bool>) {
        let g = Grid {
            width: 5,
            height: 5,
            resolution_m: 1.0,
            origin: (0.0, 0.0),
        };
        let mut o = vec![false; 25];
        o[2 * 5 + 2] = true;
        (g, o)
    }

    #[test]
    fn clearance_is_the_distance_to_the_obstacle_centre() {
        let (g, o) = one_block();
        assert!((clearance_m(&g, &o, (0.5, 2.5)) - 2.0).abs() < 1e-12);
        assert!((clearance_m(&g, &o, (0.5, 0.5)) - 8f64.sqrt()).abs() < 1e-12);
        assert_eq!(clearance_m(&g, &[false; 25], (0.5, 0.5)), f64::INFINITY);
    }

    #[test]
    fn touching_at_exactly_the_radius_collides() {
        let (g, o) = one_block();
        assert!(collides(&g, &o, (0.5, 2.5), 2.0));
        assert!(!collides(&g, &o, (0.5, 2.5), 1.999));
        assert_eq!(
            colliding_poses(&g, &o, &[(0.5, 0.5), (1.5, 2.5), (4.5, 4.5)], 1.0),
            vec![1]
        );
    }

    #[test]
    fn a_segment_collides_where_it_passes_an_obstacle_between_its_ends() {
        let (g, o) = one_block();
        // Both ends 2 m from the obstacle, the middle 0.5 m from it.
        let path = [(0.5, 3.0), (4.5, 3.0), (4.5, 4.9)];
        assert_eq!(colliding_segments(&g, &o, &path, 0.6), vec![0]);
        assert_eq!(colliding_segments(&g, &o, &path, 0.4), Vec::<usize>::new());
        assert_eq!(colliding_segments(&g, &o, &[(2.5, 2.0)], 0.5), vec![0]);
        assert!((path_clearance_m(&g, &o, &path, 1.0) - 0.5).abs() < 1e-12);
        assert_eq!(path_clearance_m(&g, &o, &path, 0.4), f64::INFINITY);
    }
}
