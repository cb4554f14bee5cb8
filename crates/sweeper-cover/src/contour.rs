//! Polyline simplification (Douglas–Peucker) of region contours; the
//! contours themselves come from `sweeper_map::grid_algo::contour`.

/// Moore-neighbour tracing (home: `sweeper_map::grid_algo::contour`).
pub use sweeper_map::grid_algo::trace_outer;

/// Douglas–Peucker simplification of an open polyline with tolerance `eps`.
pub fn simplify(pts: &[(f64, f64)], eps: f64) -> Vec<(f64, f64)> {
    simplify_indices(pts, eps)
        .into_iter()
        .map(|i| pts[i])
        .collect()
}

/// Indices (ascending, first and last included) of the points that
/// Douglas–Peucker simplification with tolerance `eps` keeps.
pub fn simplify_indices(pts: &[(f64, f64)], eps: f64) -> Vec<usize> {
    if pts.len() <= 2 {
        return (0..pts.len()).collect();
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0usize, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (ax, ay) = pts[a];
        let (bx, by) = pts[b];
        let (dx, dy) = (bx - ax, by - ay);
        let l = (dx * dx + dy * dy).sqrt();
        let mut best = (0.0, 0usize);
        for (i, &(px, py)) in pts.iter().enumerate().take(b).skip(a + 1) {
            let d = if l > 0.0 {
                ((px - ax) * dy - (py - ay) * dx).abs() / l
            } else {
                ((px - ax).powi(2) + (py - ay).powi(2)).sqrt()
            };
            if d > best.0 {
                best = (d, i);
            }
        }
        if best.0 > eps {
            keep[best.1] = true;
            stack.push((a, best.1));
            stack.push((best.1, b));
        }
    }
    (0..pts.len()).filter(|&i| keep[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplifies_a_traced_rectangle_to_its_corners() {
        let inside = |x: i64, y: i64| (2..=6).contains(&x) && (1..=3).contains(&y);
        let c = trace_outer(inside, (2, 1));
        let pts: Vec<(f64, f64)> = c
            .iter()
            .chain(std::iter::once(&c[0]))
            .map(|&(x, y)| (x as f64, y as f64))
            .collect();
        assert_eq!(simplify(&pts, 0.1).len(), 5);
    }
}
