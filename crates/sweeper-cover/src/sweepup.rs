//! Sweep-up: after the lanes, visit the coverable pockets they missed
//! (ragged walls, cell ends, narrow places) with short out-and-back detours
//! from the nearest point of the path.

use crate::cspace::Space;
use crate::metrics::sweep_passes;
use crate::transit::{shorten, walk_cells, Pt, Router};
use std::collections::VecDeque;
use sweeper_map::grid_algo::DiscStencil;
use sweeper_map::GridCell;

/// A detour to insert: leave the path on segment `seg` at parameter `t`,
/// follow `out` (ending at the target), come back the same way.
#[derive(Debug, Clone)]
pub struct Detour {
    pub seg: usize,
    pub t: f64,
    pub at: Pt,
    pub out: Vec<Pt>,
}

/// Configuration-space cells whose tool disc covers the coverable cells the
/// path misses, chosen greedily.
pub fn sweep_up_targets(space: &Space, path: &[Pt]) -> Vec<(usize, usize)> {
    let (w, h) = (space.width, space.height);
    let rt = space.tool_radius_cells;
    let passes = sweep_passes(path, rt, w, h);
    let mut todo: Vec<bool> = (0..w * h)
        .map(|i| space.coverable.data[i] && passes[i] == 0)
        .collect();
    // The tool disc, its centre first.
    let mut disc = vec![(0i64, 0i64)];
    disc.extend_from_slice(DiscStencil::centres(rt).offsets());
    disc.sort_by_key(|&(dx, dy)| dx * dx + dy * dy);
    let mut targets = Vec::new();
    for i in 0..w * h {
        if !todo[i] {
            continue;
        }
        let (c, r) = ((i % w) as i64, (i / w) as i64);
        // Best configuration-space cell within reach: the one whose disc
        // sweeps up the most missed cells (ties: nearest).
        let mut best: Option<((i64, i64), usize)> = None;
        for &(dx, dy) in &disc {
            let (x, y) = (c + dx, r + dy);
            if !space.cspace.get(x, y) {
                continue;
            }
            let gain = disc
                .iter()
                .filter(|&&(ex, ey)| {
                    let (px, py) = (x + ex, y + ey);
                    px >= 0
                        && py >= 0
                        && (px as usize) < w
                        && (py as usize) < h
                        && todo[py as usize * w + px as usize]
                })
                .count();
            if best.is_none_or(|(_, g)| gain > g) {
                best = Some(((x, y), gain));
            }
        }
        let Some(((x, y), _)) = best else {
            todo[i] = false;
            continue;
        };
        for &(ex, ey) in &disc {
            let (px, py) = (x + ex, y + ey);
            if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                todo[py as usize * w + px as usize] = false;
            }
        }
        targets.push((x as usize, y as usize));
    }
    targets
}

/// Largest number of cells one local search from a target may visit before
/// the target is left to [`detours_flood`] (a pocket far from the path).
pub const LOCAL_SEARCH_CELLS: usize = 4096;

/// The eight moves as i64 (no corner cutting: both side cells must be free).
fn moves8() -> [(i64, i64); 8] {
    sweeper_map::MOVES_8.map(|(dx, dy)| (i64::from(dx), i64::from(dy)))
}

/// Calls `f(cell, segment, t)` for every cell a segment of the path crosses
/// properly (the crossing's midpoint then lies well inside the cell).
pub(crate) fn path_cells(path: &[Pt], mut f: impl FnMut(i64, i64, usize, f64)) {
    if path.len() == 1 {
        f(path[0].0.floor() as i64, path[0].1.floor() as i64, 0, 0.0);
    }
    for (s, wnd) in path.windows(2).enumerate() {
        let len = (wnd[1].0 - wnd[0].0).hypot(wnd[1].1 - wnd[0].1);
        walk_cells(wnd[0], wnd[1], |c, r, t0, t1| {
            if (t1 - t0) * len >= 0.2 {
                f(c, r, s, 0.5 * (t0 + t1));
            }
            true
        });
    }
}

/// The detour leaving the path at (`seg`, `t`) along the cell chain `chain`
/// (path cell first, target last).
fn detour_along(m: &crate::mask::Mask, path: &[Pt], seg: usize, t: f64, chain: &[usize]) -> Detour {
    let w = m.width;
    let at = if path.len() == 1 {
        path[0]
    } else {
        let (a, b) = (path[seg], path[seg + 1]);
        (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
    };
    let pts: Vec<Pt> = chain
        .iter()
        .map(|&k| ((k % w) as f64 + 0.5, (k / w) as f64 + 0.5))
        .collect();
    Detour {
        seg,
        t,
        at,
        out: shorten(m, at, &pts),
    }
}

/// Detours from the path to each target through the configuration space:
/// a breadth-first search from each target to the nearest cell the path
/// crosses (sweep-up pockets lie next to the path); targets farther than
/// [`LOCAL_SEARCH_CELLS`] cells of search go to [`detours_flood`].
pub fn detours(space: &Space, path: &[Pt], targets: &[(usize, usize)]) -> Vec<Detour> {
    if targets.is_empty() || path.is_empty() {
        return Vec::new();
    }
    let (w, h) = (space.width, space.height);
    let m = &space.cspace;
    // Path cells: segment + 1 (0 = off the path) and the crossing's parameter.
    let mut on = vec![0u32; w * h];
    let mut on_t = vec![0f32; w * h];
    path_cells(path, |c, r, s, t| {
        if m.get(c, r) {
            let i = r as usize * w + c as usize;
            if on[i] == 0 {
                on[i] = s as u32 + 1;
                on_t[i] = t as f32;
            }
        }
    });
    let mut stamp = vec![0u32; w * h];
    let mut parent = vec![0u32; w * h];
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut out = Vec::new();
    let mut far = Vec::new();
    for (k, &(tc, tr)) in targets.iter().enumerate() {
        let id = k as u32 + 1;
        let start = tr * w + tc;
        if !m.data[start] {
            continue;
        }
        queue.clear();
        queue.push_back(start as u32);
        stamp[start] = id;
        parent[start] = start as u32;
        let mut visited = 1usize;
        let mut found = None;
        while let Some(i) = queue.pop_front() {
            let i = i as usize;
            if on[i] != 0 {
                found = Some(i);
                break;
            }
            if visited > LOCAL_SEARCH_CELLS {
                break;
            }
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in moves8() {
                let (nx, ny) = (x + dx, y + dy);
                if !m.get(nx, ny) || (dx != 0 && dy != 0 && !(m.get(x + dx, y) && m.get(x, y + dy)))
                {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if stamp[j] != id {
                    stamp[j] = id;
                    parent[j] = i as u32;
                    visited += 1;
                    queue.push_back(j as u32);
                }
            }
        }
        let Some(f) = found else {
            far.push((tc, tr));
            continue;
        };
        // Parents lead from the path cell back to the target.
        let mut chain = vec![f];
        let mut i = f;
        while i != start {
            i = parent[i] as usize;
            chain.push(i);
        }
        out.push(detour_along(
            m,
            path,
            on[f] as usize - 1,
            on_t[f] as f64,
            &chain,
        ));
    }
    if !far.is_empty() {
        out.extend(detours_flood(space, path, &far));
    }
    out
}

/// Detours from the path to each target through the configuration space:
/// one multi-source distance field from every cell the path crosses
/// (`sweeper-plan`'s bounded Dijkstra, 8-connected without corner cutting,
/// stopped once every target is settled), each target's chain found by
/// descending the field to the path.
pub fn detours_flood(space: &Space, path: &[Pt], targets: &[(usize, usize)]) -> Vec<Detour> {
    if targets.is_empty() || path.is_empty() {
        return Vec::new();
    }
    let (w, h) = (space.width, space.height);
    let m = &space.cspace;
    let Some(mut planner) = Router::planner_for(m) else {
        return Vec::new();
    };
    // For source cells: where on the path they are (segment, t).
    let mut src_pos: Vec<Option<(u32, f64)>> = vec![None; w * h];
    let mut sources = Vec::new();
    path_cells(path, |c, r, seg, t| {
        if m.get(c, r) {
            let i = r as usize * w + c as usize;
            if src_pos[i].is_none() {
                src_pos[i] = Some((seg as u32, t));
                sources.push(GridCell {
                    col: c as usize,
                    row: r as usize,
                });
            }
        }
    });
    let mut wanted = vec![false; w * h];
    let mut left = 0usize;
    for &(tc, tr) in targets {
        let i = tr * w + tc;
        if m.data[i] && !wanted[i] {
            wanted[i] = true;
            left += 1;
        }
    }
    if sources.is_empty() || left == 0 {
        return Vec::new();
    }
    let settled = planner.distance_field_until(&sources, |c, _| {
        if wanted[c.row * w + c.col] {
            left -= 1;
        }
        left > 0
    });
    if settled.is_err() {
        return Vec::new();
    }
    let cost = |x: i64, y: i64| -> Option<f64> {
        if !m.get(x, y) {
            return None;
        }
        planner.settled_cost(GridCell {
            col: x as usize,
            row: y as usize,
        })
    };
    let mut out = Vec::new();
    for &(tc, tr) in targets {
        let (mut x, mut y) = (tc as i64, tr as i64);
        let Some(mut here) = cost(x, y) else {
            continue;
        };
        // Down the field: each step to the neighbour settled cheapest (a
        // settled cell's predecessor is cheaper, so this ends on a source).
        let mut chain = vec![tr * w + tc];
        while src_pos[y as usize * w + x as usize].is_none() {
            let mut best: Option<((i64, i64), f64)> = None;
            for (dx, dy) in moves8() {
                let (nx, ny) = (x + dx, y + dy);
                if dx != 0 && dy != 0 && !(m.get(x + dx, y) && m.get(x, y + dy)) {
                    continue;
                }
                if let Some(d) = cost(nx, ny) {
                    if d < here && best.is_none_or(|(_, b)| d < b) {
                        best = Some(((nx, ny), d));
                    }
                }
            }
            let Some(((nx, ny), d)) = best else {
                break;
            };
            (x, y, here) = (nx, ny, d);
            chain.push(y as usize * w + x as usize);
        }
        let Some((seg, t)) = src_pos[y as usize * w + x as usize] else {
            continue;
        };
        chain.reverse(); // source … target
        out.push(detour_along(m, path, seg as usize, t, &chain));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::CoverConfig;
    use crate::cspace::{build_space, tests::room};
    use crate::transit::line_of_sight;

    #[test]
    fn local_and_flood_detours_reach_the_targets() {
        let g = room(60, 40);
        let cfg = CoverConfig {
            robot_radius_m: 0.1,
            tool_radius_m: 0.1,
            closing_kernel_cells: 0,
            ..Default::default()
        };
        let s = build_space(&g, &cfg, None).unwrap();
        let path = vec![(5.5, 20.5), (50.5, 20.5)];
        let targets = vec![(30, 5), (10, 33)];
        for ds in [
            detours(&s, &path, &targets),
            detours_flood(&s, &path, &targets),
        ] {
            assert_eq!(ds.len(), 2);
            for (d, &(tc, tr)) in ds.iter().zip(&targets) {
                assert_eq!(d.seg, 0);
                assert!((d.at.1 - 20.5).abs() < 1e-9);
                let end = *d.out.last().unwrap();
                assert_eq!((end.0.floor() as usize, end.1.floor() as usize), (tc, tr));
                let mut p = d.at;
                for &q in &d.out {
                    assert!(line_of_sight(&s.cspace, p, q));
                    p = q;
                }
            }
        }
    }
}
