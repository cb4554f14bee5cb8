//! Moving between places inside the configuration space: exact line of sight
//! (every grid cell a segment touches, `sweeper_map::grid_algo::walk`),
//! shortest paths by `sweeper-plan`'s planner with path shortening, and
//! coarse distance fields for transit costs.

use crate::mask::Mask;
use sweeper_map::GridCell;
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};

/// A point in continuous map-cell coordinates ((0.5, 0.5) = centre of cell (0, 0)).
pub use sweeper_map::grid_algo::walk::Pt;
/// The supercover walk (home: `sweeper_map::grid_algo::walk`).
pub use sweeper_map::grid_algo::walk_cells;

/// True when every cell the segment touches is in `m`.
pub fn line_of_sight(m: &Mask, a: Pt, b: Pt) -> bool {
    sweeper_map::grid_algo::line_of_sight(a, b, |c, r| m.get(c, r))
}

/// Parameter intervals [t0, t1] ⊂ [0, 1] of a→b that lie in `m`, each at
/// least `min_len` cells long, shrunk slightly so their ends are strictly
/// inside allowed cells.
pub fn clip_segment(m: &Mask, a: Pt, b: Pt, min_len: f64) -> Vec<(f64, f64)> {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let mut out = Vec::new();
    let mut cur: Option<(f64, f64)> = None;
    walk_cells(a, b, |c, r, t0, t1| {
        if m.get(c, r) {
            match &mut cur {
                Some(iv) => iv.1 = t1,
                None => cur = Some((t0, t1)),
            }
        } else if let Some(iv) = cur.take() {
            out.push(iv);
        }
        true
    });
    if let Some(iv) = cur {
        out.push(iv);
    }
    // Ends pulled 0.01 cell inside, clear of cell borders even after a
    // round trip through world coordinates.
    let eps = if len > 0.0 { 0.01 / len } else { 0.0 };
    out.into_iter()
        .map(|(t0, t1)| {
            (
                if t0 > 0.0 { t0 + eps } else { 0.0 },
                if t1 < 1.0 { t1 - eps } else { 1.0 },
            )
        })
        .filter(|(t0, t1)| t1 >= t0 && (t1 - t0) * len >= min_len)
        .collect()
}

/// Shortest paths on the fine grid (8-connected, no corner cutting): the
/// planning crate's [`GridPlanner`] over the configuration-space mask, its
/// buffers reused across queries.
pub struct Router<'a> {
    pub mask: &'a Mask,
    planner: Option<GridPlanner>,
}

impl<'a> Router<'a> {
    pub fn new(mask: &'a Mask) -> Self {
        Router {
            mask,
            planner: Self::planner_for(mask),
        }
    }

    /// The planner over `mask` (set up apart, e.g. on another thread).
    pub fn planner_for(mask: &Mask) -> Option<GridPlanner> {
        GridPlanner::new(
            mask.width,
            mask.height,
            &mask.data,
            PlannerConfig::default(),
        )
        .ok()
    }

    /// A router with a planner made by [`Router::planner_for`] on `mask`.
    pub fn with_planner(mask: &'a Mask, planner: Option<GridPlanner>) -> Self {
        Router { mask, planner }
    }

    /// Cell chain from `from` to `to` (both included), or `None`.
    pub fn astar(
        &mut self,
        from: (usize, usize),
        to: (usize, usize),
    ) -> Option<Vec<(usize, usize)>> {
        let planner = self.planner.as_mut()?;
        let cell = |(col, row): (usize, usize)| GridCell { col, row };
        let plan = planner
            .plan(cell(from), cell(to), Algorithm::default())
            .ok()?;
        Some(plan.cells.iter().map(|c| (c.col, c.row)).collect())
    }

    /// A collision-free polyline from `a` to `b` (both in allowed cells):
    /// the points after `a`, ending with `b`. Straight when in sight.
    pub fn connect(&mut self, a: Pt, b: Pt) -> Option<Vec<Pt>> {
        let m = self.mask;
        if line_of_sight(m, a, b) {
            return Some(vec![b]);
        }
        let ca = (a.0.floor() as usize, a.1.floor() as usize);
        let cb = (b.0.floor() as usize, b.1.floor() as usize);
        let chain = self.astar(ca, cb)?;
        let pts: Vec<Pt> = chain
            .iter()
            .map(|&(c, r)| (c as f64 + 0.5, r as f64 + 0.5))
            .chain(std::iter::once(b))
            .collect();
        Some(shorten(m, a, &pts))
    }
}

/// Greedy string pulling: from `a` along `pts` (each consecutive pair in
/// sight), keeps only the points needed to stay in sight. Returns the
/// points after `a`, ending with the last of `pts`.
pub fn shorten(m: &Mask, a: Pt, pts: &[Pt]) -> Vec<Pt> {
    let mut out = Vec::new();
    let mut anchor = a;
    let mut i = 0;
    while i < pts.len() {
        // Farthest j ≥ i in sight of the anchor (gallop then bisect).
        let mut good = i;
        let mut step = 1;
        loop {
            let j = (good + step).min(pts.len() - 1);
            if j == good || !line_of_sight(m, anchor, pts[j]) {
                break;
            }
            good = j;
            step *= 2;
        }
        let mut hi = (good + step).min(pts.len() - 1);
        while hi > good + 1 {
            let mid = (good + hi) / 2;
            if line_of_sight(m, anchor, pts[mid]) {
                good = mid;
            } else {
                hi = mid;
            }
        }
        out.push(pts[good]);
        anchor = pts[good];
        i = good + 1;
    }
    out
}

/// Distance fields on a coarsened copy of the mask (a coarse cell is open
/// when any of its fine cells is), in fine-cell units: cheap all-pairs
/// transit estimates between many key points. The fields are the planning
/// crate's bounded Dijkstra ([`GridPlanner::distance_field_until`]), with
/// corner cutting: coarse cells are open when only part of them is, so a
/// corner blocked at the coarse level may be passable at the fine one.
pub struct CoarseFields {
    factor: usize,
    w: usize,
    h: usize,
    planner: Option<GridPlanner>,
}

impl CoarseFields {
    pub fn new(m: &Mask, factor: usize) -> Self {
        let factor = factor.max(1);
        let (w, h) = (m.width.div_ceil(factor), m.height.div_ceil(factor));
        let mut open = vec![false; w * h];
        for r in 0..m.height {
            for c in 0..m.width {
                if m.data[r * m.width + c] {
                    open[(r / factor) * w + c / factor] = true;
                }
            }
        }
        let config = PlannerConfig {
            allow_corner_cutting: true,
            ..PlannerConfig::default()
        };
        let planner = GridPlanner::new(w, h, &open, config).ok();
        CoarseFields {
            factor,
            w,
            h,
            planner,
        }
    }

    fn cell(&self, p: Pt) -> GridCell {
        GridCell {
            col: ((p.0.max(0.0) as usize) / self.factor).min(self.w.max(1) - 1),
            row: ((p.1.max(0.0) as usize) / self.factor).min(self.h.max(1) - 1),
        }
    }

    /// Distances (fine cells) from each source to each target; `INFINITY`
    /// when unreachable on the coarse grid. With `group` (a group id per
    /// target, e.g. its cell) a search stops once targets of `near_groups`
    /// groups are settled and the frontier is 1.5× farther than the last of
    /// them; targets not reached get 1.5 × the straight-line distance + the
    /// search radius (an estimate only the far, unlikely pairs receive).
    pub fn distances(&mut self, sources: &[Pt], targets: &[Pt]) -> Vec<Vec<f64>> {
        self.distances_bounded(sources, targets, None, usize::MAX)
    }

    pub fn distances_bounded(
        &mut self,
        sources: &[Pt],
        targets: &[Pt],
        group: Option<&[usize]>,
        near_groups: usize,
    ) -> Vec<Vec<f64>> {
        let tcells: Vec<GridCell> = targets.iter().map(|&p| self.cell(p)).collect();
        let scells: Vec<GridCell> = sources.iter().map(|&p| self.cell(p)).collect();
        let Some(planner) = self.planner.as_mut() else {
            return vec![vec![f64::INFINITY; targets.len()]; sources.len()];
        };
        let w = self.w;
        // Coarse cell -> targets in it.
        let n = self.w * self.h;
        let mut first_t = vec![u32::MAX; n];
        let mut next_t = vec![u32::MAX; targets.len()];
        for (i, c) in tcells.iter().enumerate().rev() {
            let k = c.row * w + c.col;
            next_t[i] = first_t[k];
            first_t[k] = i as u32;
        }
        let ngroups = group
            .map(|g| g.iter().copied().max().map_or(0, |m| m + 1))
            .unwrap_or(0);
        let mut group_seen = vec![u32::MAX; ngroups];
        let f = self.factor as f64;
        let mut out = Vec::with_capacity(sources.len());
        for (si, &s) in sources.iter().enumerate() {
            let c = scells[si];
            let start = planner.nearest_passable(c.col as i64, c.row as i64, 2.0);
            let mut groups_done = 0usize;
            let mut stop_at = f64::INFINITY;
            let mut radius = 0f64;
            let searched = start.is_some_and(|sc| {
                planner
                    .distance_field_until(&[sc], |cell, d| {
                        if d > stop_at {
                            return false;
                        }
                        radius = d;
                        if let Some(g) = group {
                            let mut t = first_t[cell.row * w + cell.col];
                            while t != u32::MAX {
                                let gi = g[t as usize];
                                if group_seen[gi] != si as u32 {
                                    group_seen[gi] = si as u32;
                                    groups_done += 1;
                                    if groups_done >= near_groups && stop_at.is_infinite() {
                                        stop_at = (d * 1.5).max(d + 4.0);
                                    }
                                }
                                t = next_t[t as usize];
                            }
                        }
                        true
                    })
                    .is_ok()
            });
            let bounded = stop_at.is_finite();
            let row = targets
                .iter()
                .zip(&tcells)
                .map(|(&t, &tc)| {
                    let e = ((t.0 - s.0).powi(2) + (t.1 - s.1).powi(2)).sqrt();
                    match planner.settled_cost(tc).filter(|_| searched) {
                        // Never below the straight-line distance.
                        Some(d) if d <= radius => (d * f).max(e),
                        _ if bounded => 1.5 * e + radius * f,
                        _ => f64::INFINITY,
                    }
                })
                .collect();
            out.push(row);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall_mask() -> Mask {
        // 30×20 open, wall at column 15 from row 0 to row 16.
        let mut m = Mask::new(30, 20, true);
        for r in 0..17 {
            for c in 13..18 {
                m.data[r * 30 + c] = false;
            }
        }
        m
    }

    #[test]
    fn connect_goes_around_walls() {
        let m = wall_mask();
        let mut r = Router::new(&m);
        let a = (5.5, 5.5);
        let b = (25.5, 5.5);
        let p = r.connect(a, b).unwrap();
        assert_eq!(*p.last().unwrap(), b);
        let mut prev = a;
        let mut len = 0.0;
        for &q in &p {
            assert!(line_of_sight(&m, prev, q));
            len += ((q.0 - prev.0).powi(2) + (q.1 - prev.1).powi(2)).sqrt();
            prev = q;
        }
        // Around the wall end at row 17: about 2 × √(7² + 12²) + 6 ≈ 33.8.
        assert!(len > 32.0 && len < 36.0, "{len}");
        let mut f = CoarseFields::new(&m, 2);
        let d = f.distances(&[a], &[b])[0][0];
        assert!(d > 30.0 && d < 42.0, "{d}");
    }

    #[test]
    fn clipping_keeps_inside_parts() {
        let m = wall_mask();
        let iv = clip_segment(&m, (0.5, 3.5), (29.5, 3.5), 0.0);
        assert_eq!(iv.len(), 2);
        let x_at = |t: f64| 0.5 + 29.0 * t;
        assert!(x_at(iv[0].1) < 13.0 && x_at(iv[0].1) > 12.9);
        assert!(x_at(iv[1].0) > 18.0 && x_at(iv[1].0) < 18.1);
    }
}
