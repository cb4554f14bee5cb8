//! The supercover cell walk of a segment (Amanatides & Woo, "A fast voxel
//! traversal algorithm for ray tracing", Eurographics 1987) and the line of
//! sight built on it.
//!
//! Points are continuous cell coordinates: (0.5, 0.5) is the centre of cell
//! (0, 0). Every cell the segment touches is visited, in order; where the
//! segment passes exactly through a grid corner both cells beside the
//! corner are visited too, so a line of sight never slips between two
//! diagonal obstacles.

/// A point in continuous cell coordinates.
pub type Pt = (f64, f64);

/// Relative tolerance under which the crossings of a vertical and a
/// horizontal grid line count as one corner.
const CORNER_TIE: f64 = 1e-9;

/// Calls `visit(col, row, t_in, t_out)` for every cell the segment a→b
/// touches, in order, with the parameter interval [t_in, t_out] ⊂ [0, 1]
/// spent in it (both side cells of an exactly-hit corner get an empty
/// interval). Stops early, returning false, when `visit` returns false.
pub fn walk_cells(a: Pt, b: Pt, mut visit: impl FnMut(i64, i64, f64, f64) -> bool) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut ix, mut iy) = (a.0.floor() as i64, a.1.floor() as i64);
    let (ex, ey) = (b.0.floor() as i64, b.1.floor() as i64);
    let sx: i64 = if dx > 0.0 { 1 } else { -1 };
    let sy: i64 = if dy > 0.0 { 1 } else { -1 };
    // Parameter step per crossed column / row, and the parameter of the
    // first crossing of each kind.
    let step = |d: f64| {
        if d != 0.0 {
            1.0 / d.abs()
        } else {
            f64::INFINITY
        }
    };
    let first = |d: f64, p: f64, i: i64, t: f64| {
        if d > 0.0 {
            (i as f64 + 1.0 - p) * t
        } else if d < 0.0 {
            (p - i as f64) * t
        } else {
            f64::INFINITY
        }
    };
    let (tdx, tdy) = (step(dx), step(dy));
    let (mut tmx, mut tmy) = (first(dx, a.0, ix, tdx), first(dy, a.1, iy, tdy));
    let mut t = 0.0;
    let limit = (ex - ix).abs() + (ey - iy).abs() + 2;
    for _ in 0..=limit {
        let tn = tmx.min(tmy).min(1.0);
        if !visit(ix, iy, t, tn) {
            return false;
        }
        if (ix, iy) == (ex, ey) || tn >= 1.0 {
            return true;
        }
        if (tmx - tmy).abs() <= CORNER_TIE {
            if !visit(ix + sx, iy, tn, tn) || !visit(ix, iy + sy, tn, tn) {
                return false;
            }
            ix += sx;
            iy += sy;
            t = tn;
            tmx += tdx;
            tmy += tdy;
        } else if tmx < tmy {
            ix += sx;
            t = tmx;
            tmx += tdx;
        } else {
            iy += sy;
            t = tmy;
            tmy += tdy;
        }
    }
    true
}

/// True when every cell the segment a→b touches is `passable` (see the
/// module doc for corners).
pub fn line_of_sight(a: Pt, b: Pt, passable: impl Fn(i64, i64) -> bool) -> bool {
    walk_cells(a, b, |c, r, _, _| passable(c, r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::collections::BTreeSet;

    /// Brute force: does the closed segment a→b meet the closed unit square
    /// of cell (c, r)? (Liang–Barsky clipping.)
    fn touches(a: Pt, b: Pt, c: i64, r: i64) -> bool {
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let d = (b.0 - a.0, b.1 - a.1);
        for (p, q) in [
            (-d.0, a.0 - c as f64),
            (d.0, c as f64 + 1.0 - a.0),
            (-d.1, a.1 - r as f64),
            (d.1, r as f64 + 1.0 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        t0 <= t1
    }

    #[test]
    fn visits_exactly_the_cells_a_segment_touches() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let a = (rng.random_range(0.0..20.0), rng.random_range(0.0..20.0));
            let b = (rng.random_range(0.0..20.0), rng.random_range(0.0..20.0));
            let mut seen = Vec::new();
            let mut last_t = 0.0;
            walk_cells(a, b, |c, r, t0, t1| {
                assert!(t0 >= last_t - 1e-12 && t1 >= t0 - 1e-12);
                last_t = t0;
                seen.push((c, r));
                true
            });
            let walked: BTreeSet<_> = seen.iter().copied().collect();
            assert_eq!(walked.len(), seen.len(), "a cell visited twice");
            let brute: BTreeSet<_> = (-1..22)
                .flat_map(|c| (-1..22).map(move |r| (c, r)))
                .filter(|&(c, r)| touches(a, b, c, r))
                .collect();
            assert_eq!(walked, brute, "{a:?} -> {b:?}");
            // Consecutive cells share an edge.
            assert!(seen
                .windows(2)
                .all(|w| (w[0].0 - w[1].0).abs() + (w[0].1 - w[1].1).abs() == 1));
        }
    }

    #[test]
    fn corners_block_sight_between_diagonal_obstacles() {
        // Cells (1, 0) and (0, 1) blocked: the diagonal from (0, 0) to
        // (1, 1) passes exactly through their shared corner.
        let free = |c: i64, r: i64| !matches!((c, r), (1, 0) | (0, 1));
        assert!(!line_of_sight((0.5, 0.5), (1.5, 1.5), free));
        assert!(line_of_sight((0.5, 0.5), (0.5, 0.9), free));
        let mut cells = Vec::new();
        walk_cells((0.5, 0.5), (2.5, 2.5), |c, r, _, _| {
            cells.push((c, r));
            true
        });
        assert_eq!(
            cells,
            [(0, 0), (1, 0), (0, 1), (1, 1), (2, 1), (1, 2), (2, 2)]
        );
    }

    #[test]
    fn stops_when_told() {
        let mut n = 0;
        assert!(!walk_cells((0.5, 0.5), (9.5, 0.5), |c, _, _, _| {
            n += 1;
            c < 3
        }));
        assert_eq!(n, 4);
    }
}
