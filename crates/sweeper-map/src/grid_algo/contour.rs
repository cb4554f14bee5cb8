//! Outer contour of a raster region by Moore-neighbour tracing (Gonzalez &
//! Woods, "Digital Image Processing", boundary following), stopped when the
//! first move from the start cell repeats (Jacob's criterion), so regions
//! joined by one-cell necks are traced once around.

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traces_a_rectangle_and_a_neck() {
        let inside = |x: i64, y: i64| (2..=6).contains(&x) && (1..=3).contains(&y);
        let c = trace_outer(inside, (2, 1));
        // Perimeter cells of a 5×3 block: 5 + 5 + 1 + 1 = 12, counter-clockwise.
        assert_eq!(c.len(), 12);
        assert_eq!(&c[..3], &[(2, 1), (3, 1), (4, 1)]);
        // Two blocks joined diagonally through (3, 3) -> (4, 4): the neck
        // cells are passed twice, every cell of both blocks is on the ring.
        let blocks = |x: i64, y: i64| {
            ((1..=3).contains(&x) && (1..=3).contains(&y))
                || ((4..=6).contains(&x) && (4..=6).contains(&y))
        };
        let ring = trace_outer(blocks, (1, 1));
        let distinct: std::collections::BTreeSet<_> = ring.iter().collect();
        assert_eq!(distinct.len(), 16);
        assert_eq!(ring.len(), 18);
        // Brute force: the ring is exactly the cells with an outside 8-neighbour.
        for y in 0..8 {
            for x in 0..8 {
                let edge =
                    blocks(x, y) && (-1..=1).any(|dy| (-1..=1).any(|dx| !blocks(x + dx, y + dy)));
                assert_eq!(edge, distinct.contains(&(x, y)), "({x}, {y})");
            }
        }
    }
}
