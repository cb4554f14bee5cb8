//! Outer contours of raster regions (Moore-neighbour tracing) and polyline
//! simplification (Douglas–Peucker).

/// Eight neighbour offsets in counter-clockwise order (y up), starting east.
const RING: [(i64, i64); 8] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
];

fn ring_index(dx: i64, dy: i64) -> usize {
    RING.iter().position(|&d| d == (dx, dy)).unwrap_or(0)
}

/// The outer boundary cells of the 8-connected region containing `start`,
/// in order around it (closed: the first cell is not repeated). `start`
/// must be the region's lowest cell in row-major order from the bottom-left
/// (its west and south neighbours outside).
pub fn trace_outer(inside: impl Fn(i64, i64) -> bool, start: (i64, i64)) -> Vec<(i64, i64)> {
    let mut out = vec![start];
    // Backtrack: the west neighbour, outside by the precondition.
    let mut p = start;
    let mut back = 4usize; // index of the backtrack cell relative to p
    let mut first_move: Option<((i64, i64), usize)> = None;
    let max_steps = 4_000_000usize;
    for _ in 0..max_steps {
        let mut found = None;
        for i in 1..=8 {
            let d = (back + i) % 8;
            let q = (p.0 + RING[d].0, p.1 + RING[d].1);
            if inside(q.0, q.1) {
                let prev = (back + i - 1) % 8;
                let b = (p.0 + RING[prev].0, p.1 + RING[prev].1);
                found = Some((q, ring_index(b.0 - q.0, b.1 - q.1)));
                break;
            }
        }
        let Some((q, nb)) = found else {
            return out; // isolated cell
        };
        if p == start {
            match first_move {
                None => first_move = Some((q, nb)),
                Some(fm) if fm.0 == q => {
                    out.pop(); // `start` was pushed again on arrival
                    return out;
                }
                _ => {}
            }
        }
        out.push(q);
        p = q;
        back = nb;
    }
    out
}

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
    fn traces_a_rectangle() {
        let inside = |x: i64, y: i64| (2..=6).contains(&x) && (1..=3).contains(&y);
        let c = trace_outer(inside, (2, 1));
        // Perimeter cells of a 5×3 block: 5 + 5 + 1 + 1 = 12.
        assert_eq!(c.len(), 12);
        let pts: Vec<(f64, f64)> = c
            .iter()
            .chain(std::iter::once(&c[0]))
            .map(|&(x, y)| (x as f64, y as f64))
            .collect();
        assert_eq!(simplify(&pts, 0.1).len(), 5);
    }
}
