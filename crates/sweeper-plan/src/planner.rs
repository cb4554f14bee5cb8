//! [`GridPlanner`]: one planner per grid, reused for many queries.
//!
//! The grid is a [`PaddedGrid`] (blocked border, moves, components) and
//! search state a [`SearchState`] (fixed-point costs, see [`crate::search`]),
//! both shared with jump point search ([`crate::jps`]), which is its own
//! type the planner owns. A* ties are broken deterministically: successors
//! whose key equals the one being expanded go on a LIFO stack (depth first along the optimal direction);
//! among other equal keys the larger g pops first, except in a bucket
//! holding a single key, which pops its latest entry first (no sort). Both
//! follow the usual A* preference for deeper nodes, which expands far fewer
//! nodes on open ground.
//!
//! Search state lives in buffers sized once per grid. Every query bumps a
//! generation counter instead of clearing them, so after the first query no
//! allocation or clearing proportional to the grid happens.

use crate::config::{Algorithm, Connectivity, Heuristic, PlannerConfig};
use crate::error::PlanError;
use crate::grid::{PaddedGrid, E, N, NE, NW, S, SE, SW, W};
use crate::heap::{BucketQueue, HeapEntry, OpenList, QuadHeap};
use crate::jps::Jps;
use crate::search::{Node, SearchState, DIAG, NO_PARENT, ONE, SCALE};
use sweeper_map::costmap::Costmap;
use sweeper_map::{CellState, GridCell, OccupancyGrid};

/// Fractional bits of the per-cell cost factor.
const FACTOR_SHIFT: u32 = 16;
/// Costmap value from which a cell is impassable (costmap_2d INSCRIBED_INFLATED_OBSTACLE).
pub const INSCRIBED_COST: u8 = 253;
/// Costmap value of unknown space (costmap_2d NO_INFORMATION).
pub const UNKNOWN_COST: u8 = 255;
/// Bucket width of the bucket queue: 2^26 fixed-point units = 1/64 cell.
const BUCKET_SHIFT: u32 = 26;

/// Emptying an open list before a query.
trait ResetQueue {
    fn reset_to(&mut self, first_key: u64);
}
impl ResetQueue for QuadHeap {
    fn reset_to(&mut self, _first_key: u64) {
        self.clear();
    }
}
impl ResetQueue for BucketQueue {
    fn reset_to(&mut self, first_key: u64) {
        self.reset(first_key);
    }
}

/// A path found by [`GridPlanner::plan`].
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every cell from start to goal, each a single move from the previous.
    pub cells: Vec<GridCell>,
    /// Geometric length in cells: 1 per straight step, √2 per diagonal.
    pub length_cells: f64,
    /// Search cost (equals `length_cells` on a uniform grid; includes the
    /// costmap factors otherwise).
    pub cost: f64,
    /// Nodes expanded (jump points for JPS).
    pub expanded: usize,
}

/// A planner bound to one grid: passability, optional per-cell cost factors,
/// connected-component labels and reusable search buffers.
#[derive(Clone)]
pub struct GridPlanner {
    grid: PaddedGrid,
    /// Padded per-cell step factor in 16.16 fixed point (costmap planning).
    factor: Option<Vec<u32>>,
    config: PlannerConfig,
    search: SearchState,
    heap: QuadHeap,
    /// Open list for monotone keys (see [`BucketQueue`]).
    buckets: BucketQueue,
    /// Jump point search over `grid`, built on first use.
    jps: Option<Box<Jps>>,
}

impl std::fmt::Debug for GridPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GridPlanner")
            .field("width", &self.grid.width())
            .field("height", &self.grid.height())
            .field("costed", &self.factor.is_some())
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl GridPlanner {
    /// A planner over a passability mask in grid order (`row * width + col`).
    pub fn new(
        width: usize,
        height: usize,
        passable: &[bool],
        config: PlannerConfig,
    ) -> Result<Self, PlanError> {
        check_size(width, height, passable.len())?;
        let grid = PaddedGrid::new(width, height, &config, |i| passable[i])?;
        Ok(Self::with_grid(grid, None, config))
    }

    /// A planner over an occupancy grid: free cells are passable, unknown ones
    /// only with `config.unknown_passable`.
    pub fn from_grid(grid: &OccupancyGrid, config: PlannerConfig) -> Result<Self, PlanError> {
        let mask: Vec<bool> = grid
            .cells()
            .iter()
            .map(|&c| c == CellState::Free || (c == CellState::Unknown && config.unknown_passable))
            .collect();
        Self::new(grid.width(), grid.height(), &mask, config)
    }

    /// A planner over costmap_2d values (grid order): cells ≥ 253 are
    /// impassable (255 = unknown is passable at cost 0 only with
    /// `config.unknown_passable`); a step into a cell of cost c costs
    /// distance × (1 + w·c/252) with w = `config.cost_weight`.
    pub fn from_costs(
        width: usize,
        height: usize,
        costs: &[u8],
        config: PlannerConfig,
    ) -> Result<Self, PlanError> {
        check_size(width, height, costs.len())?;
        let w = config.cost_weight;
        if !(w.is_finite() && w >= 0.0) || w > 1e4 {
            return Err(PlanError::BadWeight(w));
        }
        let unknown_ok = config.unknown_passable;
        let grid = PaddedGrid::new(width, height, &config, |i| {
            costs[i] < INSCRIBED_COST || (costs[i] == UNKNOWN_COST && unknown_ok)
        })?;
        // w = 0: every passable cell costs the same, so plain (and JPS) search applies.
        let factor = (w > 0.0).then(|| {
            let table: Vec<u32> = (0..=252u32)
                .map(|c| {
                    ((1.0 + w * c as f64 / 252.0) * (1u32 << FACTOR_SHIFT) as f64).round() as u32
                })
                .collect();
            let mut factor = vec![1u32 << FACTOR_SHIFT; grid.len()];
            for row in 0..height {
                for col in 0..width {
                    let c = costs[row * width + col];
                    if c < INSCRIBED_COST {
                        factor[grid.idx(GridCell { col, row })] = table[c as usize];
                    }
                }
            }
            factor
        });
        Ok(Self::with_grid(grid, factor, config))
    }

    /// A planner over a [`Costmap`] (see [`Self::from_costs`]).
    pub fn from_costmap(costmap: &Costmap, config: PlannerConfig) -> Result<Self, PlanError> {
        Self::from_costs(costmap.width(), costmap.height(), costmap.costs(), config)
    }

    fn with_grid(grid: PaddedGrid, factor: Option<Vec<u32>>, config: PlannerConfig) -> Self {
        GridPlanner {
            grid,
            factor,
            config,
            search: SearchState::default(),
            heap: QuadHeap::default(),
            buckets: BucketQueue::default(),
            jps: None,
        }
    }

    pub fn width(&self) -> usize {
        self.grid.width()
    }
    pub fn height(&self) -> usize {
        self.grid.height()
    }
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }
    /// The padded grid the planner searches (passability, components).
    pub fn grid(&self) -> &PaddedGrid {
        &self.grid
    }
    /// True when costmap factors make step costs non-uniform.
    pub fn is_costed(&self) -> bool {
        self.factor.is_some()
    }

    /// True when the cell is inside the grid and passable.
    pub fn is_passable(&self, c: GridCell) -> bool {
        self.grid.is_passable(c)
    }

    /// Connected-component label of a passable cell (same label = mutually
    /// reachable), `None` for blocked or outside cells.
    pub fn component(&self, c: GridCell) -> Option<u32> {
        self.grid.component(c)
    }

    /// Builds the JPS jump tables now (otherwise the first JPS query does).
    pub fn prepare_jps(&mut self) {
        if self.jps.is_none() {
            self.jps = Some(Box::new(Jps::new(&self.grid)));
        }
    }

    /// The passable cell nearest (Euclidean, cell centres) to `c` within
    /// `radius_cells`, `c` itself if passable; ties go to the lowest row, then
    /// column. `c` may be outside the grid only by less than the radius.
    pub fn nearest_passable(&self, col: i64, row: i64, radius_cells: f64) -> Option<GridCell> {
        let in_grid = |c: i64, r: i64| {
            c >= 0 && r >= 0 && (c as usize) < self.width() && (r as usize) < self.height()
        };
        if in_grid(col, row) {
            let c = GridCell {
                col: col as usize,
                row: row as usize,
            };
            if self.is_passable(c) {
                return Some(c);
            }
        }
        if !(radius_cells.is_finite() && radius_cells >= 0.0) {
            return None;
        }
        let r = radius_cells.floor() as i64;
        let r2 = radius_cells * radius_cells;
        let mut best: Option<(i64, GridCell)> = None;
        for dr in -r..=r {
            for dc in -r..=r {
                let d2 = dr * dr + dc * dc;
                if d2 as f64 > r2 || best.is_some_and(|(b, _)| d2 >= b) {
                    continue;
                }
                let (c, rr) = (col + dc, row + dr);
                if in_grid(c, rr) {
                    let cell = GridCell {
                        col: c as usize,
                        row: rr as usize,
                    };
                    if self.is_passable(cell) {
                        best = Some((d2, cell));
                    }
                }
            }
        }
        best.map(|(_, c)| c)
    }

    /// Plans from `start` to `goal` (grid cells). Errors name the cell that is
    /// outside or blocked; an unreachable goal is [`PlanError::NoPath`],
    /// decided from component labels without searching.
    pub fn plan(
        &mut self,
        start: GridCell,
        goal: GridCell,
        algorithm: Algorithm,
    ) -> Result<Plan, PlanError> {
        let s = self.grid.check_cell("start", start)?;
        let t = self.grid.check_cell("goal", goal)?;
        if self.grid.label(s) != self.grid.label(t) {
            return Err(PlanError::NoPath);
        }
        let (found, expanded) = match algorithm {
            Algorithm::Dijkstra => self.run_astar(&[s], Some(t), Prio::Zero),
            Algorithm::AStar(h) => {
                let prio = match (h, self.config.connectivity) {
                    (Heuristic::Octile, Connectivity::Eight) => Prio::Octile,
                    (Heuristic::Octile, Connectivity::Four) | (Heuristic::Manhattan, _) => {
                        Prio::Manhattan
                    }
                    (Heuristic::Euclidean, _) => Prio::Euclidean,
                    (Heuristic::Thesis, _) => Prio::Thesis,
                };
                self.run_astar(&[s], Some(t), prio)
            }
            Algorithm::Jps => {
                if self.config.connectivity != Connectivity::Eight
                    || self.config.allow_corner_cutting
                    || self.factor.is_some()
                {
                    return Err(PlanError::JpsUnsupported);
                }
                self.prepare_jps();
                match self.jps.as_deref_mut() {
                    Some(jps) => jps.search(&self.grid, &mut self.search, s, t),
                    None => (false, 0),
                }
            }
        };
        if !found {
            // Same component but not found: cannot happen with a correct
            // search; report honestly rather than panic.
            return Err(PlanError::NoPath);
        }
        let mut cells = self.search.path_to(&self.grid, t);
        if matches!(algorithm, Algorithm::Jps) {
            cells = fill_segments(&cells);
        }
        let cost = self.search.nodes[t].g as f64 / SCALE;
        Ok(Plan {
            length_cells: path_length_cells(&cells),
            cells,
            cost,
            expanded,
        })
    }

    /// Cost-to-reach (in cells; costmap factors included) from `source` to
    /// every cell, in grid order; `f64::INFINITY` where unreachable or blocked.
    pub fn distance_field(&mut self, source: GridCell) -> Result<Vec<f64>, PlanError> {
        let mut out = Vec::new();
        self.distance_field_into(&[source], &mut out)?;
        Ok(out)
    }

    /// Like [`Self::distance_field`] from the nearest of several sources,
    /// writing into `out` (resized to width × height) so a caller can reuse it.
    pub fn distance_field_into(
        &mut self,
        sources: &[GridCell],
        out: &mut Vec<f64>,
    ) -> Result<(), PlanError> {
        let mut idx = Vec::with_capacity(sources.len());
        for &s in sources {
            idx.push(self.grid.check_cell("source", s)?);
        }
        self.run_astar(&idx, None, Prio::Zero);
        let (w, h) = (self.width(), self.height());
        out.clear();
        out.resize(w * h, f64::INFINITY);
        let stamp_gen = self.search.generation();
        for row in 0..h {
            for col in 0..w {
                let n = self.search.nodes[self.grid.idx(GridCell { col, row })];
                if n.stamp >> 1 == stamp_gen {
                    out[row * w + col] = n.g as f64 / SCALE;
                }
            }
        }
        Ok(())
    }

    /// Dijkstra from the nearest of several sources, calling
    /// `settle(cell, cost_cells)` on every cell in order of its final cost
    /// (costmap factors included) and stopping as soon as it returns false:
    /// a distance field bounded by what the caller needs. Afterwards
    /// [`Self::settled_cost`] gives the cost of every cell settled.
    pub fn distance_field_until(
        &mut self,
        sources: &[GridCell],
        mut settle: impl FnMut(GridCell, f64) -> bool,
    ) -> Result<(), PlanError> {
        let mut idx = Vec::with_capacity(sources.len());
        for &s in sources {
            idx.push(self.grid.check_cell("source", s)?);
        }
        let pw = self.grid.pw();
        let visit = |i: usize, g: u64| {
            let c = GridCell {
                col: i % pw - 1,
                row: i / pw - 1,
            };
            settle(c, g as f64 / SCALE)
        };
        self.run_astar_with(&idx, None, Prio::Zero, visit);
        Ok(())
    }

    /// Cost (cells) of a cell settled by the last
    /// [`Self::distance_field_until`] (or [`Self::distance_field_into`]),
    /// `None` if that search did not settle it.
    pub fn settled_cost(&self, c: GridCell) -> Option<f64> {
        if !self.grid.is_passable(c) {
            return None;
        }
        let n = self.search.nodes.get(self.grid.idx(c))?;
        (n.stamp == (self.search.generation() << 1 | 1)).then(|| n.g as f64 / SCALE)
    }

    fn run_astar(&mut self, sources: &[usize], target: Option<usize>, prio: Prio) -> (bool, usize) {
        self.run_astar_with(sources, target, prio, |_, _| true)
    }

    fn run_astar_with<V: FnMut(usize, u64) -> bool>(
        &mut self,
        sources: &[usize],
        target: Option<usize>,
        prio: Prio,
        mut visit: V,
    ) -> (bool, usize) {
        let pw = self.grid.pw();
        let t = target.unwrap_or(0);
        let (tx, ty) = ((t % pw) as i64, (t / pw) as i64);
        let (sx, sy) = sources
            .first()
            .map(|&s| ((s % pw) as i64, (s / pw) as i64))
            .unwrap_or((0, 0));
        // The tie stack is only valid for consistent priorities, where no
        // successor's key is below the key being expanded.
        let ties = !(matches!(prio, Prio::Thesis)
            || matches!(prio, Prio::Manhattan) && self.config.connectivity == Connectivity::Eight);
        // Monotone keys may use the bucket queue; a key pushed exceeds the
        // key being expanded by at most one step cost plus the heuristic's
        // change over that step (≤ the step cost when consistent).
        let max_factor = self.factor.as_ref().map_or(1u64 << FACTOR_SHIFT, |f| {
            f.iter().copied().max().unwrap_or(0) as u64
        });
        let max_step = ((DIAG as u128 * max_factor as u128) >> FACTOR_SHIFT) as u64;
        let bucketed = ties && self.buckets.configure(BUCKET_SHIFT, 2 * max_step + DIAG);
        let mut buckets = std::mem::take(&mut self.buckets);
        let mut heap = std::mem::take(&mut self.heap);
        macro_rules! go {
            ($f:expr) => {{
                let f = $f;
                match (self.factor.is_some(), bucketed) {
                    (true, true) => self.astar_core::<true, _, _, _>(
                        sources,
                        target,
                        ties,
                        f,
                        &mut buckets,
                        &mut visit,
                    ),
                    (false, true) => self.astar_core::<false, _, _, _>(
                        sources,
                        target,
                        ties,
                        f,
                        &mut buckets,
                        &mut visit,
                    ),
                    (true, false) => self.astar_core::<true, _, _, _>(
                        sources, target, ties, f, &mut heap, &mut visit,
                    ),
                    (false, false) => self.astar_core::<false, _, _, _>(
                        sources, target, ties, f, &mut heap, &mut visit,
                    ),
                }
            }};
        }
        let r = match prio {
            Prio::Zero => go!(|_x: i64, _y: i64, g: u64| g),
            Prio::Octile => go!(|x: i64, y: i64, g: u64| {
                let (dx, dy) = ((x - tx).unsigned_abs(), (y - ty).unsigned_abs());
                let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
                g + (hi - lo) * ONE + lo * DIAG
            }),
            Prio::Manhattan => go!(|x: i64, y: i64, g: u64| {
                g + ((x - tx).unsigned_abs() + (y - ty).unsigned_abs()) * ONE
            }),
            Prio::Euclidean => go!(|x: i64, y: i64, g: u64| {
                let (dx, dy) = ((x - tx) as f64, (y - ty) as f64);
                g + ((dx * dx + dy * dy).sqrt() * SCALE) as u64
            }),
            Prio::Thesis => go!(|x: i64, y: i64, _g: u64| {
                let (dx, dy) = ((x - sx) as f64, (y - sy) as f64);
                ((dx * dx + dy * dy).sqrt() * SCALE) as u64
                    + ((x - tx).unsigned_abs() + (y - ty).unsigned_abs()) * ONE
            }),
        };
        self.buckets = buckets;
        self.heap = heap;
        r
    }

    /// Best-first search over single moves. `prio(x, y, g)` gives the heap
    /// key of padded cell (x, y) reached at cost g. Returns (target found,
    /// nodes expanded). Closed nodes are reopened if reached cheaper, so an
    /// inconsistent priority still terminates with a valid path.
    #[allow(clippy::too_many_arguments)]
    fn astar_core<
        const COSTED: bool,
        P: Fn(i64, i64, u64) -> u64,
        Q: OpenList + ResetQueue,
        V: FnMut(usize, u64) -> bool,
    >(
        &mut self,
        sources: &[usize],
        target: Option<usize>,
        use_ties: bool,
        prio: P,
        heap: &mut Q,
        visit: &mut V,
    ) -> (bool, usize) {
        let gen2 = self.search.begin(self.grid.len());
        let pw = self.grid.pw();
        let target = target.unwrap_or(usize::MAX);
        let moves = self.grid.moves();
        let factor = &self.factor;
        let SearchState { nodes, ties, .. } = &mut self.search;
        let first_key = sources
            .iter()
            .map(|&s| prio((s % pw) as i64, (s / pw) as i64, 0))
            .min()
            .unwrap_or(0);
        heap.reset_to(first_key);
        let factor: &[u32] = factor.as_deref().unwrap_or(&[]);
        for &s in sources {
            nodes[s] = Node {
                g: 0,
                parent: NO_PARENT,
                stamp: gen2,
            };
            let (x, y) = ((s % pw) as i64, (s / pw) as i64);
            heap.push(HeapEntry::new(prio(x, y, 0), 0, s as u32));
        }
        let mut expanded = 0usize;
        while let Some(HeapEntry {
            key: fcur, node, ..
        }) = ties.pop().or_else(|| heap.pop())
        {
            let n = node as usize;
            // A node's cheapest entry has the smallest key and pops first;
            // later (stale) entries find it closed. The cost is read from the
            // node, never from the entry.
            if nodes[n].stamp != gen2 {
                continue;
            }
            let g = nodes[n].g;
            nodes[n].stamp = gen2 | 1;
            expanded += 1;
            if n == target {
                return (true, expanded);
            }
            if !visit(n, g) {
                return (false, expanded);
            }
            let yu = n as u32 / pw as u32;
            let (x, y) = ((n as u32 - yu * pw as u32) as i64, yu as i64);
            // A macro rather than a closure so that it is always inlined.
            macro_rules! relax {
                ($m:expr, $base:expr, $mx:expr, $my:expr) => {{
                    let m: usize = $m;
                    let step = if COSTED {
                        (($base as u128 * factor[m] as u128) >> FACTOR_SHIFT) as u64
                    } else {
                        $base
                    };
                    let ng = g + step;
                    let nm = &mut nodes[m];
                    if (nm.stamp >> 1) != (gen2 >> 1) || ng < nm.g {
                        *nm = Node {
                            g: ng,
                            parent: n as u32,
                            stamp: gen2,
                        };
                        let e = HeapEntry::new(prio($mx, $my, ng), ng, m as u32);
                        if use_ties && e.key == fcur {
                            ties.push(e);
                        } else {
                            heap.push(e);
                        }
                    }
                }};
            }
            // Allowed moves, precomputed per cell (connectivity and corner
            // rule included): one byte instead of eight neighbour tests.
            let mv = moves[n];
            if mv & E != 0 {
                relax!(n + 1, ONE, x + 1, y);
            }
            if mv & W != 0 {
                relax!(n - 1, ONE, x - 1, y);
            }
            if mv & N != 0 {
                relax!(n + pw, ONE, x, y + 1);
            }
            if mv & S != 0 {
                relax!(n - pw, ONE, x, y - 1);
            }
            if mv & NE != 0 {
                relax!(n + pw + 1, DIAG, x + 1, y + 1);
            }
            if mv & NW != 0 {
                relax!(n + pw - 1, DIAG, x - 1, y + 1);
            }
            if mv & SE != 0 {
                relax!(n - pw + 1, DIAG, x + 1, y - 1);
            }
            if mv & SW != 0 {
                relax!(n - pw - 1, DIAG, x - 1, y - 1);
            }
        }
        (false, expanded)
    }
}

#[derive(Clone, Copy)]
enum Prio {
    Zero,
    Octile,
    Manhattan,
    Euclidean,
    Thesis,
}

fn check_size(width: usize, height: usize, got: usize) -> Result<(), PlanError> {
    if width == 0 || height == 0 || width.checked_mul(height).is_none() {
        return Err(PlanError::BadSize { width, height });
    }
    if got != width * height {
        return Err(PlanError::WrongCellCount {
            expected: width * height,
            got,
        });
    }
    Ok(())
}

/// Length in cells of a path of single moves (1 straight, √2 diagonal).
pub fn path_length_cells(cells: &[GridCell]) -> f64 {
    let mut straight = 0usize;
    let mut diag = 0usize;
    for w in cells.windows(2) {
        if w[0].col != w[1].col && w[0].row != w[1].row {
            diag += 1;
        } else {
            straight += 1;
        }
    }
    straight as f64 + diag as f64 * std::f64::consts::SQRT_2
}

/// Expands straight or diagonal segments between waypoints into single moves.
fn fill_segments(points: &[GridCell]) -> Vec<GridCell> {
    let mut out = Vec::with_capacity(points.len());
    if let Some(&first) = points.first() {
        out.push(first);
    }
    for w in points.windows(2) {
        let (mut c, mut r) = (w[0].col as i64, w[0].row as i64);
        let (tc, tr) = (w[1].col as i64, w[1].row as i64);
        let (dc, dr) = ((tc - c).signum(), (tr - r).signum());
        while (c, r) != (tc, tr) {
            if c != tc {
                c += dc;
            }
            if r != tr {
                r += dr;
            }
            out.push(GridCell {
                col: c as usize,
                row: r as usize,
            });
        }
    }
    out
}

/// Dijkstra distances (in cells) from `source` to every cell of a passability
/// mask (grid order), `f64::INFINITY` where unreachable. Convenience wrapper;
/// keep a [`GridPlanner`] to reuse buffers over many calls.
pub fn distance_field(
    width: usize,
    height: usize,
    passable: &[bool],
    source: GridCell,
    connectivity: Connectivity,
) -> Result<Vec<f64>, PlanError> {
    let config = PlannerConfig {
        connectivity,
        ..PlannerConfig::default()
    };
    GridPlanner::new(width, height, passable, config)?.distance_field(source)
}
