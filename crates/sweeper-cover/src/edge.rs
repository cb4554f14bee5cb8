//! The edge pass: wall following along the border of the robot's free space,
//! as robot vacuums clean along walls and furniture.
//!
//! Lanes are laid in a smoothed, decomposed space and leave the strip along
//! ragged walls and around furniture partly uncleaned. Every coverable cell
//! outside the configuration space is within the tool radius of its nearest
//! configuration-space cell, and that nearest cell lies on the space's
//! border; so a pass through the border cells cleans the whole strip along
//! walls. Each wall the space touches (the outer wall and every obstacle
//! inside) is followed once with the right-hand rule on 4-connected moves,
//! which keeps the robot centre in the configuration space at every step and
//! hugs the wall around convex and concave corners alike. The loop is then
//! simplified (Douglas–Peucker within a fraction of a cell, each shortcut
//! checked for line of sight) so a straight wall is one segment.

use crate::contour::simplify_indices;
use crate::cspace::Space;
use crate::mask::Mask;
use crate::sweepup::{detours, path_cells, Detour};
use crate::transit::{line_of_sight, Pt};
use std::collections::VecDeque;

/// Headings of the wall follower: east, north, west, south (y = row down
/// the raster, so "north" is row − 1; only the handedness matters).
const DIRS: [(i64, i64); 4] = [(1, 0), (0, -1), (-1, 0), (0, 1)];

/// Largest deviation (cells) of the simplified loop from the traced border
/// cell centres. Half a cell keeps the tool disc within half a cell of where
/// the border cells would put it; what that shift leaves is caught by the
/// sweep-up.
pub const SIMPLIFY_TOLERANCE_CELLS: f64 = 0.5;

/// Closed wall-following loops along the border of `cspace`, in continuous
/// cell coordinates (cell centres). Each loop starts and ends at the same
/// point. Every loop stays in `cspace` (line of sight between consecutive
/// points).
pub fn edge_loops(cspace: &Mask) -> Vec<Vec<Pt>> {
    let (w, h) = (cspace.width, cspace.height);
    let inside = |c: i64, r: i64| cspace.get(c, r);
    // touched[cell] bit k: the wall on side k of the cell has been followed.
    let mut touched = vec![0u8; w * h];
    let mut loops = Vec::new();
    for r in 0..h as i64 {
        for c in 0..w as i64 {
            if !inside(c, r) {
                continue;
            }
            for (side, &(dx, dy)) in DIRS.iter().enumerate() {
                let i = r as usize * w + c as usize;
                if inside(c + dx, r + dy) || touched[i] & (1 << side) != 0 {
                    continue;
                }
                // Heading whose right-hand side is `side`: right of heading
                // k is k − 1 (turning clockwise in this frame).
                let heading = (side + 1) % 4;
                let cells = follow(&inside, &mut touched, w, (c, r), heading, 4 * w * h + 4);
                loops.push(simplify_loop(cspace, &cells));
            }
        }
    }
    loops
}

/// One wall loop joined to a path: leave the path as `detour` says, go to the
/// loop's point nearest the path, follow the whole loop (`round`, starting
/// and ending at that point), come back the same way.
#[derive(Debug, Clone)]
pub struct EdgeVisit {
    pub detour: Detour,
    pub round: Vec<Pt>,
}

/// Joins each loop to `path` where the path comes nearest to it (fewest
/// 4-connected steps through the configuration space); loops the path cannot
/// reach are left out.
pub fn edge_visits(space: &Space, path: &[Pt], loops: &[Vec<Pt>]) -> Vec<EdgeVisit> {
    let (w, h) = (space.width, space.height);
    let m = &space.cspace;
    let mut dist = vec![u32::MAX; w * h];
    let mut queue = VecDeque::new();
    path_cells(path, |c, r, _, _| {
        if m.get(c, r) {
            let i = r as usize * w + c as usize;
            if dist[i] == u32::MAX {
                dist[i] = 0;
                queue.push_back(i);
            }
        }
    });
    while let Some(i) = queue.pop_front() {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        for (dx, dy) in DIRS {
            if m.get(x + dx, y + dy) {
                let j = (y + dy) as usize * w + (x + dx) as usize;
                if dist[j] == u32::MAX {
                    dist[j] = dist[i] + 1;
                    queue.push_back(j);
                }
            }
        }
    }
    let cell = |p: Pt| (p.0.floor() as usize, p.1.floor() as usize);
    let mut entries = Vec::new();
    let mut entry_of = std::collections::HashMap::new();
    for (li, l) in loops.iter().enumerate() {
        let best = (0..l.len().saturating_sub(1).max(1))
            .filter(|&k| {
                let (c, r) = cell(l[k]);
                dist[r * w + c] != u32::MAX
            })
            .min_by_key(|&k| {
                let (c, r) = cell(l[k]);
                dist[r * w + c]
            });
        if let Some(k) = best {
            // Loops sharing an entry cell are followed one after the other.
            let e: &mut Vec<(usize, usize)> = entry_of.entry(cell(l[k])).or_default();
            if e.is_empty() {
                entries.push(cell(l[k]));
            }
            e.push((li, k));
        }
    }
    detours(space, path, &entries)
        .into_iter()
        .filter_map(|d| {
            let end = *d.out.last().unwrap_or(&d.at);
            let mut round: Vec<Pt> = Vec::new();
            for &(li, k) in entry_of.get(&cell(end))? {
                let l = &loops[li];
                round.extend_from_slice(&l[k..l.len().max(1) - 1]);
                round.extend_from_slice(&l[..=k]);
            }
            Some(EdgeVisit { detour: d, round })
        })
        .collect()
}

/// Right-hand wall following from `start` with the wall on the right of
/// `heading`, until the walker returns to its starting state. Marks every
/// wall side it touches; returns the visited cells in order, the start
/// repeated at the end.
fn follow(
    inside: &impl Fn(i64, i64) -> bool,
    touched: &mut [u8],
    w: usize,
    start: (i64, i64),
    heading: usize,
    max_steps: usize,
) -> Vec<(i64, i64)> {
    let mut cells = vec![start];
    let (mut p, mut d) = (start, heading);
    for _ in 0..max_steps {
        // Right, straight, left, back.
        let mut moved = false;
        for turn in [3usize, 0, 1, 2] {
            let nd = (d + turn) % 4;
            let q = (p.0 + DIRS[nd].0, p.1 + DIRS[nd].1);
            if inside(q.0, q.1) {
                p = q;
                d = nd;
                moved = true;
                break;
            }
            touched[p.1 as usize * w + p.0 as usize] |= 1 << nd;
        }
        if !moved {
            // An isolated cell: the loop is that one point.
            break;
        }
        cells.push(p);
        if p == start && d == heading {
            break;
        }
    }
    // A walk that did not close (the step bound) goes back the way it came.
    if cells.last() != Some(&start) {
        let back: Vec<(i64, i64)> = cells.iter().rev().skip(1).copied().collect();
        cells.extend(back);
    }
    cells
}

/// The traced cells as a polyline of cell centres, simplified while each
/// shortcut keeps line of sight in `cspace`.
fn simplify_loop(cspace: &Mask, cells: &[(i64, i64)]) -> Vec<Pt> {
    let pts: Vec<Pt> = cells
        .iter()
        .map(|&(c, r)| (c as f64 + 0.5, r as f64 + 0.5))
        .collect();
    if pts.len() <= 2 {
        return pts;
    }
    let keep = simplify_indices(&pts, SIMPLIFY_TOLERANCE_CELLS);
    let mut out = vec![pts[0]];
    for k in keep.windows(2) {
        let (a, b) = (k[0], k[1]);
        if line_of_sight(cspace, pts[a], pts[b]) {
            out.push(pts[b]);
        } else {
            // Consecutive traced cells are 4-neighbours in the space.
            out.extend_from_slice(&pts[a + 1..=b]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect_with_hole() -> Mask {
        // 30 × 20 space, 1-cell frame outside, a 4 × 4 obstacle inside.
        let mut m = Mask::new(32, 22, false);
        for r in 1..21 {
            for c in 1..31 {
                m.data[r * 32 + c] = !((10..14).contains(&c) && (8..12).contains(&r));
            }
        }
        m
    }

    #[test]
    fn one_loop_per_wall_through_every_border_cell() {
        let m = rect_with_hole();
        let loops = edge_loops(&m);
        assert_eq!(loops.len(), 2, "outer wall and the obstacle");
        for l in &loops {
            assert_eq!(l.first(), l.last(), "closed");
            for s in l.windows(2) {
                assert!(line_of_sight(&m, s[0], s[1]));
            }
        }
        // The outer loop of a rectangle simplifies to its four corners (it
        // starts at the first cell in grid order, a corner).
        let outer = loops.iter().find(|l| l[0] == (1.5, 1.5)).unwrap();
        assert_eq!(outer.len(), 5, "{outer:?}");
        // Every border cell centre lies on some loop segment.
        let on_loop = |p: Pt| {
            loops.iter().any(|l| {
                l.windows(2).any(|s| {
                    let (a, b) = (s[0], s[1]);
                    let cross = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
                    let dot = (p.0 - a.0) * (b.0 - a.0) + (p.1 - a.1) * (b.1 - a.1);
                    let l2 = (b.0 - a.0).powi(2) + (b.1 - a.1).powi(2);
                    cross.abs() < 1e-9 && dot >= -1e-9 && dot <= l2 + 1e-9
                })
            })
        };
        for r in 0..22i64 {
            for c in 0..32i64 {
                let border = m.get(c, r) && DIRS.iter().any(|&(dx, dy)| !m.get(c + dx, r + dy));
                if border {
                    assert!(on_loop((c as f64 + 0.5, r as f64 + 0.5)), "({c}, {r})");
                }
            }
        }
    }

    #[test]
    fn a_single_cell_and_a_one_cell_corridor() {
        let mut m = Mask::new(5, 5, false);
        m.data[2 * 5 + 2] = true;
        assert_eq!(edge_loops(&m), vec![vec![(2.5, 2.5)]]);
        // A corridor one cell wide: walls on both sides, walked out and back.
        let mut m = Mask::new(10, 3, false);
        for c in 1..9 {
            m.data[10 + c] = true;
        }
        let loops = edge_loops(&m);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].first(), loops[0].last());
        let xs: Vec<f64> = loops[0].iter().map(|p| p.0).collect();
        assert!(xs.contains(&1.5) && xs.contains(&8.5));
    }
}
