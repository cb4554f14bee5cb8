//! Digital straight lines (Bresenham, "Algorithm for computer control of a
//! digital plotter", IBM Systems Journal 1965): the 8-connected cell chain
//! between two cells, one cell per step along the major axis. Used where a
//! ray marks cells (occupancy mapping); for "does a segment stay in free
//! space" use the supercover walk in [`super::walk`], which also visits
//! cells a line only grazes.
//!
//! The rule, exactly: after `k` steps along the major axis the minor
//! coordinate is offset from `a` by `k·minor/major` rounded to the nearest
//! integer, and an exact half rounds away from `a` (towards `b`). Every user
//! of a digital line (SLAM ray integration, costmap clearing) walks this one.

/// Visits the cells of the digital line from `a` to `b`, both included.
pub fn bresenham(a: (i32, i32), b: (i32, i32), mut visit: impl FnMut(i32, i32)) {
    bresenham_until(a, b, |x, y| {
        visit(x, y);
        true
    });
}

/// [`bresenham`] stopping after the first cell for which `visit` returns
/// false. Returns true when the line was walked to `b`.
pub fn bresenham_until(
    a: (i32, i32),
    b: (i32, i32),
    mut visit: impl FnMut(i32, i32) -> bool,
) -> bool {
    let (adx, ady) = ((b.0 - a.0).abs(), (b.1 - a.1).abs());
    let (sx, sy) = ((b.0 - a.0).signum(), (b.1 - a.1).signum());
    // Walk the major axis; the error term tracks 2·(distance to the ideal
    // line) in units of the major extent.
    let (major, minor) = if adx >= ady { (adx, ady) } else { (ady, adx) };
    let (mut x, mut y) = a;
    let mut err = 2 * minor - major;
    for _ in 0..=major {
        if !visit(x, y) {
            return false;
        }
        if err >= 0 {
            if adx >= ady {
                y += sy;
            } else {
                x += sx;
            }
            err -= 2 * major;
        }
        err += 2 * minor;
        if adx >= ady {
            x += sx;
        } else {
            y += sy;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_match_the_rounded_ideal_line() {
        for (a, b) in [
            ((0, 0), (7, 3)),
            ((5, -2), (-4, 6)),
            ((3, 3), (3, -5)),
            ((0, 0), (0, 0)),
            ((-6, 1), (9, 1)),
            ((2, 9), (-3, -9)),
        ] {
            let mut cells = Vec::new();
            bresenham(a, b, |x, y| cells.push((x, y)));
            let n = (b.0 - a.0).abs().max((b.1 - a.1).abs());
            assert_eq!(cells.len() as i32, n + 1);
            assert_eq!(cells[0], a);
            assert_eq!(*cells.last().unwrap(), b);
            for (k, &(x, y)) in cells.iter().enumerate() {
                // Brute force: the ideal point at step k, on the major axis
                // exactly, on the minor axis within half a cell.
                let t = if n == 0 { 0.0 } else { k as f64 / n as f64 };
                let ix = a.0 as f64 + t * (b.0 - a.0) as f64;
                let iy = a.1 as f64 + t * (b.1 - a.1) as f64;
                assert!((x as f64 - ix).abs() <= 0.5 + 1e-9, "{a:?}->{b:?} {k}");
                assert!((y as f64 - iy).abs() <= 0.5 + 1e-9, "{a:?}->{b:?} {k}");
            }
        }
    }

    #[test]
    fn ties_round_towards_the_end() {
        // Exhaustive over small octant-spanning lines: the minor offset at
        // step k is round-half-up(k·minor/major), in integer arithmetic.
        for bx in -7..=7 {
            for by in -7..=7 {
                let (a, b) = ((1, -2), (1 + bx, -2 + by));
                let mut cells = Vec::new();
                bresenham(a, b, |x, y| cells.push((x, y)));
                let x_major = bx.abs() >= by.abs();
                let (major, minor) = if x_major {
                    (bx.abs(), by.abs())
                } else {
                    (by.abs(), bx.abs())
                };
                for (k, &(x, y)) in cells.iter().enumerate() {
                    let k = k as i32;
                    // floor((2·k·minor + major) / (2·major)) for major > 0.
                    let want = if major == 0 {
                        0
                    } else {
                        (2 * k * minor + major).div_euclid(2 * major)
                    };
                    let (got_major, got_minor) = if x_major {
                        ((x - a.0).abs(), (y - a.1).abs())
                    } else {
                        ((y - a.1).abs(), (x - a.0).abs())
                    };
                    assert_eq!(got_major, k, "{a:?}->{b:?}");
                    assert_eq!(got_minor, want, "{a:?}->{b:?} step {k}");
                }
            }
        }
        // The tie case by hand: (0,0)->(2,1) passes (1, 0.5); it takes y = 1.
        let mut cells = Vec::new();
        bresenham((0, 0), (2, 1), |x, y| cells.push((x, y)));
        assert_eq!(cells, vec![(0, 0), (1, 1), (2, 1)]);
    }

    #[test]
    fn stops_early() {
        let mut n = 0;
        assert!(!bresenham_until((0, 0), (10, 4), |_, _| {
            n += 1;
            n < 3
        }));
        assert_eq!(n, 3);
    }
}
