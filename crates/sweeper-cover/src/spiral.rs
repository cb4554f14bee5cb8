//! Spiral ("回字形") pattern: concentric rings inside a cell, one cleaning
//! width apart, from the cell's border inwards.

use crate::decompose::{Cell, Decomposition};
use crate::lanes::Lane;

/// Rings of `cell` as lanes of straight pieces (rotated raster coordinates).
pub fn cell_rings(d: &Decomposition, cell: &Cell, spacing_cells: f64) -> Vec<Lane> {
    let (u0, v0, u1, v1) = cell.bbox;
    let (bw, bh) = (u1 - u0 + 3, v1 - v0 + 3);
    // Cell mask with a one-cell empty border, and depth = distance to outside.
    let mut outside = vec![true; bw * bh];
    for v in v0..=v1 {
        for u in u0..=u1 {
            if d.labels[v * d.width + u] == cell.label {
                outside[(v - v0 + 1) * bw + (u - u0 + 1)] = false;
            }
        }
    }
    let depth2 = sweeper_map::distance::squared_distance_transform(bw, bh, &outside);
    let mut rings = Vec::new();
    let mut level = 0usize;
    loop {
        // Ring k: the boundary of {depth ≥ 1 + k·spacing}.
        let min_d = 1.0 + level as f64 * spacing_cells;
        let min_d2 = min_d * min_d - 1e-9;
        let inside = |x: i64, y: i64| {
            x >= 0
                && y >= 0
                && (x as usize) < bw
                && (y as usize) < bh
                && depth2[y as usize * bw + x as usize] as f64 >= min_d2
        };
        // Every component of the level set gets its own ring.
        let mut seen = vec![false; bw * bh];
        let mut any = false;
        for i in 0..bw * bh {
            let (x, y) = ((i % bw) as i64, (i / bw) as i64);
            if seen[i] || !inside(x, y) {
                continue;
            }
            any = true;
            // Mark the component.
            let mut stack = vec![i];
            seen[i] = true;
            while let Some(j) = stack.pop() {
                let (jx, jy) = ((j % bw) as i64, (j / bw) as i64);
                for (dx, dy) in sweeper_map::MOVES_8.map(|(dx, dy)| (i64::from(dx), i64::from(dy)))
                {
                    let (nx, ny) = (jx + dx, jy + dy);
                    if inside(nx, ny) {
                        let n = ny as usize * bw + nx as usize;
                        if !seen[n] {
                            seen[n] = true;
                            stack.push(n);
                        }
                    }
                }
            }
            let ring = crate::contour::trace_outer(inside, (x, y));
            let mut pts: Vec<(f64, f64)> = ring
                .iter()
                .map(|&(px, py)| {
                    (
                        (px - 1) as f64 + u0 as f64 + 0.5,
                        (py - 1) as f64 + v0 as f64 + 0.5,
                    )
                })
                .collect();
            pts.push(pts[0]);
            let pts = crate::contour::simplify(&pts, 0.7);
            let lane: Lane = if pts.len() == 1 {
                vec![(pts[0], pts[0])]
            } else {
                pts.windows(2).map(|w| (w[0], w[1])).collect()
            };
            rings.push(lane);
        }
        if !any {
            break;
        }
        level += 1;
    }
    rings
}
