//! Jump point search (Harabor & Grastien, AAAI 2011) for 8-connected grids
//! without corner cutting, with precomputed jumps (JPS+, Rabin 2015).
//!
//! JPS is A* over "jump points": from each expanded node it scans straight
//! and diagonal lines, skipping every cell whose optimal paths are all
//! accounted for by a symmetric alternative (canonical order: diagonal moves
//! before straight ones), and stops only where a *forced* neighbour appears.
//! Without corner cutting a diagonal step needs both orthogonal neighbours
//! free, so diagonal moves have no forced neighbours; a straight move east
//! stops at a cell whose north (south) neighbour is free while the cell
//! behind that neighbour is blocked. Returned lengths equal A*'s.
//!
//! All jumps depend only on the grid, so they are tabulated once per grid
//! as in JPS+ (Rabin 2015): [`JumpTables`] holds, for every cell and each of
//! the eight directions, the distance to the next jump point or the number
//! of free steps before a wall (8 bytes per cell, linear time). A query
//! then never walks the grid: each jump is one table read plus a check for
//! the goal lying on the ray (straight) or ahead in the quadrant (diagonal:
//! stop level with the goal's row or column, from where a straight jump
//! reaches it).

use crate::grid::PaddedGrid;
use crate::heap::{BucketQueue, HeapEntry, OpenList};
use crate::search::{Node, SearchState, DIAG, NO_PARENT, ONE};
/// Open-list buckets of 2^28 fixed-point units (1/16 cell), 1024 of them:
/// keys up to 64 cells ahead go straight into the ring, farther ones wait in
/// the overflow heap. (A 4096-bucket ring was no faster on long jumps and
/// ~25% slower on Berlin_0_256, whose queries are short enough for the
/// per-query ring reset to show.)
const JPS_BUCKET_SHIFT: u32 = 28;
const JPS_RING: usize = 1024;

/// Largest tabulated distance. A longer ray gets an extra stop at this
/// distance: stopping on a straight or diagonal line where no jump point is
/// needed only adds a node whose successors continue the same scan, so it
/// never changes the lengths found. 8-bit entries keep a cell's eight
/// directions in 8 bytes: the tables are read at every jump, and halving
/// them from 16-bit entries made 8room_000 queries ~10% faster (the extra
/// stops on long open rays cost less than the cache misses saved).
const CAP: i32 = i8::MAX as i32;

/// Direction slots of [`JumpTables`]: E, W, N, S, NE, NW, SE, SW (N = +row),
/// the order of [`sweeper_map::MOVES_8`].
fn slot_moves() -> [(isize, isize); 8] {
    sweeper_map::MOVES_8.map(|(dx, dy)| (dx as isize, dy as isize))
}

#[inline(always)]
fn slot(dx: isize, dy: isize) -> usize {
    match (dx, dy) {
        (1, 0) => 0,
        (-1, 0) => 1,
        (0, 1) => 2,
        (0, -1) => 3,
        (1, 1) => 4,
        (-1, 1) => 5,
        (1, -1) => 6,
        _ => 7,
    }
}

/// Per padded cell and direction: `v > 0` — the next jump point is `v`
/// steps away; `v ≤ 0` — no jump point, `-v` free steps before a wall.
/// Straight directions stop at cells with a forced neighbour (JPS's straight
/// jump points); diagonal directions stop at the first cell from which a
/// straight jump point lies along either component of the diagonal (JPS's
/// diagonal jump points), as in JPS+ (Rabin 2015).
#[derive(Clone)]
struct JumpTables {
    cells: Vec<[i8; 8]>,
}

impl JumpTables {
    fn build(pass: &[u8], pw: usize) -> Self {
        let n = pass.len();
        let pwi = pw as isize;
        let mut cells = vec![[0i8; 8]; n];
        let next = |u: i32| -> i8 {
            let t = if u > 0 { u + 1 } else { u - 1 };
            if t.abs() > CAP {
                1 // an extra stop one step ahead (see CAP)
            } else {
                t as i8
            }
        };
        // The cell one step ahead must be done first. Border cells are
        // blocked, so interior neighbours are always in range.
        let order = |step: isize| -> Box<dyn Iterator<Item = usize>> {
            if step > 0 {
                Box::new((pw..n - pw).rev())
            } else {
                Box::new(pw..n - pw)
            }
        };
        for (k, &(dx, dy)) in slot_moves()[..4].iter().enumerate() {
            let step = dx + dy * pwi;
            let side = if dy == 0 { pwi } else { 1 };
            for i in order(step) {
                if pass[i] == 0 {
                    continue;
                }
                let m = (i as isize + step) as usize;
                if pass[m] == 0 {
                    cells[i][k] = 0;
                    continue;
                }
                let (a1, a2) = ((m as isize + side) as usize, (m as isize - side) as usize);
                let (b1, b2) = ((a1 as isize - step) as usize, (a2 as isize - step) as usize);
                cells[i][k] =
                    if (pass[a1] != 0 && pass[b1] == 0) || (pass[a2] != 0 && pass[b2] == 0) {
                        1
                    } else {
                        next(cells[m][k] as i32)
                    };
            }
        }
        for (k, &(dx, dy)) in slot_moves().iter().enumerate().skip(4) {
            let (sx, sy) = (dx, dy * pwi);
            let (kx, ky) = (slot(dx, 0), slot(0, dy));
            for i in order(sx + sy) {
                let ii = i as isize;
                if pass[i] == 0
                    || pass[(ii + sx) as usize] == 0
                    || pass[(ii + sy) as usize] == 0
                    || pass[(ii + sx + sy) as usize] == 0
                {
                    continue; // no diagonal step (no corner cutting): 0
                }
                let m = (ii + sx + sy) as usize;
                cells[i][k] = if cells[m][kx] > 0 || cells[m][ky] > 0 {
                    1
                } else {
                    next(cells[m][k] as i32)
                };
            }
        }
        JumpTables { cells }
    }
}

/// Goal position and the tables a query reads.
struct Ctx<'a> {
    tab: &'a JumpTables,
    pw: isize,
    t: usize,
    tx: isize,
    ty: isize,
}

impl Ctx<'_> {
    /// Straight jump from padded cell `n` at (x, y) in direction (dx, dy)
    /// (one of them zero): the jump point (or goal) and its distance.
    #[inline(always)]
    fn straight(&self, n: usize, x: isize, y: isize, dx: isize, dy: isize) -> Option<(usize, u64)> {
        let v = self.tab.cells[n][slot(dx, dy)] as isize;
        let reach = v.abs();
        // The goal on this ray, no farther than the ray reaches?
        let to_goal = if dy == 0 {
            if self.ty == y {
                (self.tx - x) * dx
            } else {
                0
            }
        } else if self.tx == x {
            (self.ty - y) * dy
        } else {
            0
        };
        if to_goal > 0 && to_goal <= reach {
            return Some((self.t, to_goal as u64));
        }
        if v > 0 {
            let step = if dy == 0 { dx } else { dy * self.pw };
            Some(((n as isize + v * step) as usize, v as u64))
        } else {
            None
        }
    }

    /// Diagonal jump from `n` at (x, y) by (dx, dy): the first diagonal jump
    /// point, or the cell level with the goal's row or column when the goal
    /// lies ahead in this quadrant and that cell comes first (the goal is
    /// then caught by a straight jump from it, or is that cell).
    #[inline(always)]
    fn diagonal(&self, n: usize, x: isize, y: isize, dx: isize, dy: isize) -> Option<(usize, u64)> {
        let v = self.tab.cells[n][slot(dx, dy)] as isize;
        let reach = v.abs();
        let (gx, gy) = ((self.tx - x) * dx, (self.ty - y) * dy);
        let step = dx + dy * self.pw;
        if gx > 0 && gy > 0 {
            let k = gx.min(gy);
            if k <= reach {
                return Some(((n as isize + k * step) as usize, k as u64));
            }
        }
        if v > 0 {
            Some(((n as isize + v * step) as usize, v as u64))
        } else {
            None
        }
    }
}

/// Jump point search over one [`PaddedGrid`]: its jump tables and its own
/// open list (a bucket ring sized for jumps), searching with a shared
/// [`SearchState`].
#[derive(Clone)]
pub(crate) struct Jps {
    tables: JumpTables,
    open: BucketQueue,
}

impl Jps {
    /// Tabulates the jumps of `grid` (linear time).
    pub(crate) fn new(grid: &PaddedGrid) -> Self {
        Jps {
            tables: JumpTables::build(grid.pass(), grid.pw()),
            open: BucketQueue::default(),
        }
    }

    /// JPS from padded index `s` to `t` on `grid`, the grid the tables were
    /// built for. Parents in `state` link jump points; the caller fills the
    /// straight/diagonal segments between them. Returns (found, expanded).
    pub(crate) fn search(
        &mut self,
        grid: &PaddedGrid,
        state: &mut SearchState,
        s: usize,
        t: usize,
    ) -> (bool, usize) {
        let gen2 = state.begin(grid.len());
        let pw = grid.pw() as isize;
        let pass = grid.pass();
        let SearchState { nodes, ties, .. } = state;
        let heap = &mut self.open;
        let tab = &self.tables;
        let ctx = Ctx {
            tab,
            pw,
            t,
            tx: t as isize % pw,
            ty: t as isize / pw,
        };
        let (tx, ty) = (ctx.tx, ctx.ty);
        let h = |x: isize, y: isize| -> u64 {
            let (dx, dy) = (
                (x - tx).unsigned_abs() as u64,
                (y - ty).unsigned_abs() as u64,
            );
            let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
            (hi - lo) * ONE + lo * DIAG
        };
        nodes[s] = Node {
            g: 0,
            parent: NO_PARENT,
            stamp: gen2,
        };
        let h0 = h(s as isize % pw, s as isize / pw);
        // Jumps raise f by up to twice their length, which has no useful
        // bound: keys beyond the ring wait in the queue's overflow heap.
        heap.configure_ring(JPS_BUCKET_SHIFT, JPS_RING);
        heap.reset(h0);
        heap.push(HeapEntry::new(h0, 0, s as u32));
        let mut expanded = 0usize;
        while let Some(HeapEntry {
            key: fcur, node, ..
        }) = ties.pop().or_else(|| heap.pop())
        {
            let n = node as usize;
            let st = nodes[n];
            if st.stamp != gen2 {
                continue; // closed: a stale entry
            }
            let g = st.g;
            nodes[n].stamp = gen2 | 1;
            expanded += 1;
            if n == t {
                return (true, expanded);
            }
            let ni = n as isize;
            let (x, y) = (ni % pw, ni / pw);
            // Direction we arrived in (0,0 for the start): the parent is
            // reached by a diagonal run then a straight one, so it is the
            // straight direction unless the offset is purely diagonal.
            let (dx, dy) = if st.parent == NO_PARENT {
                (0isize, 0isize)
            } else {
                let p = st.parent as isize;
                let (ox, oy) = (x - p % pw, y - p / pw);
                match ox.abs().cmp(&oy.abs()) {
                    std::cmp::Ordering::Greater => (ox.signum(), 0),
                    std::cmp::Ordering::Less => (0, oy.signum()),
                    std::cmp::Ordering::Equal => (ox.signum(), oy.signum()),
                }
            };
            let mut dirs = [(0isize, 0isize); 8];
            let mut nd = 0;
            let mut add = |d: (isize, isize)| {
                dirs[nd] = d;
                nd += 1;
            };
            let free = |i: isize| pass[i as usize] != 0;
            if dx == 0 && dy == 0 {
                for d in slot_moves() {
                    add(d);
                }
            } else if dx != 0 && dy != 0 {
                add((dx, 0));
                add((0, dy));
                add((dx, dy));
            } else if dx != 0 {
                add((dx, 0));
                for sy in [1isize, -1] {
                    if free(ni + sy * pw) && !free(ni + sy * pw - dx) {
                        add((0, sy));
                        add((dx, sy));
                    }
                }
            } else {
                add((0, dy));
                for sx in [1isize, -1] {
                    if free(ni + sx) && !free(ni + sx - dy * pw) {
                        add((sx, 0));
                        add((sx, dy));
                    }
                }
            }
            macro_rules! relax {
                ($m:expr, $cost:expr) => {{
                    let m: usize = $m;
                    let ng = g + $cost;
                    let nm = &mut nodes[m];
                    if (nm.stamp >> 1) != (gen2 >> 1) || ng < nm.g {
                        *nm = Node {
                            g: ng,
                            parent: n as u32,
                            stamp: gen2,
                        };
                        let mi = m as isize;
                        let e = HeapEntry::new(ng + h(mi % pw, mi / pw), ng, m as u32);
                        if e.key == fcur {
                            ties.push(e);
                        } else {
                            heap.push(e);
                        }
                    }
                }};
            }
            for &(ddx, ddy) in &dirs[..nd] {
                if ddx == 0 || ddy == 0 {
                    if let Some((m, k)) = ctx.straight(n, x, y, ddx, ddy) {
                        relax!(m, k * ONE);
                    }
                    continue;
                }
                // Diagonal: intermediate jump points are not queued (Harabor
                // & Grastien 2014). A diagonal jump point has no forced
                // neighbours, so its successors are its two straight jumps
                // and the diagonal's continuation: those are generated here
                // directly, with `n` as parent (the path n → j is then a
                // diagonal run followed by a straight one, which is how
                // paths are filled in, and the arrival direction is that of
                // the longer leg).
                let (mut c, mut cx, mut cy, mut cost) = (n, x, y, 0u64);
                while let Some((m, k)) = ctx.diagonal(c, cx, cy, ddx, ddy) {
                    cost += k * DIAG;
                    cx += k as isize * ddx;
                    cy += k as isize * ddy;
                    c = m;
                    if m == t {
                        relax!(m, cost);
                        break;
                    }
                    if let Some((j, s)) = ctx.straight(m, cx, cy, ddx, 0) {
                        relax!(j, cost + s * ONE);
                    }
                    if let Some((j, s)) = ctx.straight(m, cx, cy, 0, ddy) {
                        relax!(j, cost + s * ONE);
                    }
                }
            }
        }
        (false, expanded)
    }
}

#[cfg(test)]
mod tests {
    use crate::{Algorithm, GridPlanner, Heuristic, PlannerConfig};
    use sweeper_map::GridCell;

    /// Rays longer than the 8-bit tables hold get extra stops; lengths stay
    /// those of A*.
    #[test]
    fn rays_longer_than_the_table_cap_are_still_optimal() {
        let (w, h) = (40_000usize, 3usize);
        let mut free = vec![true; w * h];
        free[w + 20_000] = false; // a pillar in the middle row
        let mut p = GridPlanner::new(w, h, &free, PlannerConfig::default()).unwrap();
        for (a, b) in [
            ((0, 0), (w - 1, 0)),
            ((0, 1), (w - 1, 1)),
            ((w - 1, 2), (3, 0)),
            ((5, 1), (39_000, 2)),
        ] {
            let a = GridCell { col: a.0, row: a.1 };
            let b = GridCell { col: b.0, row: b.1 };
            let jps = p.plan(a, b, Algorithm::Jps).unwrap();
            let astar = p.plan(a, b, Algorithm::AStar(Heuristic::Octile)).unwrap();
            assert!((jps.length_cells - astar.length_cells).abs() < 1e-6);
            assert_eq!(jps.cells.first(), Some(&a));
            assert_eq!(jps.cells.last(), Some(&b));
            assert!(jps
                .cells
                .windows(2)
                .all(|s| { s[0].col.abs_diff(s[1].col) <= 1 && s[0].row.abs_diff(s[1].row) <= 1 }));
            assert!(jps.cells.iter().all(|c| free[c.row * w + c.col]));
        }
    }
}
