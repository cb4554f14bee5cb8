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
    let obstacles: Vec<(f64, f64)> = (0..grid.len())
        .filter(|&i| obstacle[i])
        .map(|i| grid.centre(i))
        .collect();
    let segs: Vec<((f64, f64), (f64, f64))> = match path.len() {
        0 => vec![],
        1 => vec![(path[0], path[0])],
        _ => path.windows(2).map(|w| (w[0], w[1])).collect(),
    };
    let mut out = Vec::new();
    for (k, &(a, b)) in segs.iter().enumerate() {
        let (lo_x, hi_x) = (a.0.min(b.0) - radius_m, a.0.max(b.0) + radius_m);
        let (lo_y, hi_y) = (a.1.min(b.1) - radius_m, a.1.max(b.1) + radius_m);
        let hit = obstacles.iter().any(|&o| {
            // The box test only skips centres that are certainly too far.
            o.0 >= lo_x
                && o.0 <= hi_x
                && o.1 >= lo_y
                && o.1 <= hi_y
                && point_segment_distance(o, a, b) <= radius_m
        });
        if hit {
            out.push(k);
        }
    }
    out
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
    }
}
