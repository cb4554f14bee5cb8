//! A particle's occupancy map: log-odds cells in square tiles shared between
//! particles copy-on-write.
//!
//! Resampling clones a particle, which clones only the tile index (one `Arc`
//! per tile); a tile is copied the first time a particle writes into a shared
//! one. So 30 particles that descend from one another mostly share the same
//! tiles, and memory grows with what they disagree on, not with N × map.
//!
//! Cell `(ix, iy)` covers `[ix·res, (ix+1)·res) × [iy·res, (iy+1)·res)` in the
//! map frame; the map grows in every direction as scans reach new space.

use std::sync::Arc;

use sweeper_map::grid_algo::{bresenham, bresenham_until};
use sweeper_map::{CellState, OccupancyGrid, Pose2};

/// log2 of the tile side in cells.
pub const TILE_BITS: u32 = 4;
/// Tile side in cells (16 × 16 cells = 0.8 m at 5 cm). Particles copy a
/// tile on their first write to it after resampling, and a long beam writes
/// a few cells of each tile it crosses: smaller tiles copy less (the
/// 17 480-scan MIT Killian log peaked at 924 MB with 32 × 32).
pub const TILE: i32 = 1 << TILE_BITS;
const TILE_MASK: i32 = TILE - 1;
const TILE_CELLS: usize = (TILE * TILE) as usize;

/// One cell in 8 bytes: occupancy log-odds in fixed point, and the running
/// mean of the scan endpoints that fell into it (which gives the matcher
/// sub-cell precision, as GMapping's PointAccumulator does), kept as a
/// fraction of the cell so its precision does not depend on how far the
/// cell lies from the map origin. Half the 16 bytes of f32 log-odds and
/// world-coordinate sums: on the 17 480-scan MIT Killian log the particles'
/// tiles are most of the peak memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Cell {
    /// Log-odds × [`Cell::LOG_ODDS_SCALE`].
    log_odds_q: i16,
    hits: u16,
    /// Mean endpoint within the cell, in 1/65536 of its side from the
    /// cell's low corner.
    mean_fx: u16,
    mean_fy: u16,
}

impl Cell {
    /// Fixed-point scale of the log-odds: steps of 1/2048 (0.0005), up to
    /// ±16, far beyond any useful clamp (the default is ±4.6).
    pub const LOG_ODDS_SCALE: f32 = 2048.0;
    /// The largest representable log-odds.
    pub const LOG_ODDS_MAX: f32 = i16::MAX as f32 / Self::LOG_ODDS_SCALE;

    #[inline]
    fn quantise(l: f32) -> i16 {
        (l * Self::LOG_ODDS_SCALE)
            .round()
            .clamp(-(i16::MAX as f32), i16::MAX as f32) as i16
    }

    /// Occupancy log-odds (0 = unknown).
    #[inline]
    pub fn log_odds(&self) -> f32 {
        self.log_odds_q as f32 / Self::LOG_ODDS_SCALE
    }

    /// Endpoints that fell into the cell (saturating at 65 535).
    #[inline]
    pub fn hits(&self) -> u32 {
        self.hits as u32
    }

    /// Adds `delta` to the log-odds, clamped to ±`clamp`.
    #[inline]
    fn add_log_odds(&mut self, delta: f32, clamp: f32) {
        let c = Self::quantise(clamp.min(Self::LOG_ODDS_MAX));
        self.log_odds_q = self
            .log_odds_q
            .saturating_add(Self::quantise(delta))
            .clamp(-c, c);
    }

    /// Adds an endpoint at fractions (`fx`, `fy`) ∈ [0, 1) of the cell.
    #[inline]
    fn add_hit(&mut self, fx: f64, fy: f64) {
        const ONE: f64 = 65536.0;
        let q = |f: f64| (f * ONE).clamp(0.0, ONE - 1.0);
        if self.hits == u16::MAX {
            return;
        }
        self.hits += 1;
        let n = self.hits as f64;
        let step = |m: u16, f: f64| {
            let m = m as f64;
            (m + (q(f) - m) / n).round().clamp(0.0, ONE - 1.0) as u16
        };
        self.mean_fx = step(self.mean_fx, fx);
        self.mean_fy = step(self.mean_fy, fy);
    }

    /// Mean of the endpoints that hit this cell, if any did, in the map
    /// frame: `(ix, iy)` is this cell's index, `res` the map resolution.
    #[inline]
    pub fn mean_hit(&self, ix: i32, iy: i32, res: f64) -> Option<(f64, f64)> {
        (self.hits > 0).then(|| {
            let f = |c: i32, m: u16| (c as f64 + (m as f64 + 0.5) / 65536.0) * res;
            (f(ix, self.mean_fx), f(iy, self.mean_fy))
        })
    }
}

/// The endpoint layer of one cell: how many endpoints fell into it and
/// their running mean, as fractions of the cell side from its low corner.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct HitMean {
    hits: u16,
    fx: u16,
    fy: u16,
}

/// A tile: the log-odds of its cells, and their endpoint layer only once
/// an endpoint fell into it. Far from the walls beams only pass through,
/// so most tiles (on the long logs about two in three) never need the
/// endpoint layer and take a quarter of the memory.
#[derive(Clone)]
struct Tile {
    log_odds: [i16; TILE_CELLS],
    hits: Option<Box<[HitMean; TILE_CELLS]>>,
}

impl Tile {
    fn empty() -> Arc<Tile> {
        Arc::new(Tile {
            log_odds: [0; TILE_CELLS],
            hits: None,
        })
    }

    #[inline]
    fn cell(&self, k: usize) -> Cell {
        let h = self.hits.as_ref().map_or(HitMean::default(), |h| h[k]);
        Cell {
            log_odds_q: self.log_odds[k],
            hits: h.hits,
            mean_fx: h.fx,
            mean_fy: h.fy,
        }
    }

    /// Adds `delta` to cell `k`'s log-odds, clamped to ±`clamp`.
    #[inline]
    fn add_log_odds(&mut self, k: usize, delta: f32, clamp: f32) {
        let mut c = Cell {
            log_odds_q: self.log_odds[k],
            ..Cell::default()
        };
        c.add_log_odds(delta, clamp);
        self.log_odds[k] = c.log_odds_q;
    }

    /// Adds an endpoint at fractions (`fx`, `fy`) of cell `k`.
    #[inline]
    fn add_hit(&mut self, k: usize, fx: f64, fy: f64) {
        let layer = self
            .hits
            .get_or_insert_with(|| Box::new([HitMean::default(); TILE_CELLS]));
        let h = &mut layer[k];
        let mut c = Cell {
            log_odds_q: 0,
            hits: h.hits,
            mean_fx: h.fx,
            mean_fy: h.fy,
        };
        c.add_hit(fx, fy);
        *h = HitMean {
            hits: c.hits,
            fx: c.mean_fx,
            fy: c.mean_fy,
        };
    }

    /// Bytes this tile holds.
    fn bytes(&self) -> usize {
        std::mem::size_of::<Tile>()
            + self
                .hits
                .as_ref()
                .map_or(0, |_| std::mem::size_of::<[HitMean; TILE_CELLS]>())
    }
}

/// Log-odds update rule for ray casting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOddsModel {
    /// Added to a cell a beam ends in (ln(0.7/0.3) ≈ 0.85, a common inverse
    /// sensor model; GMapping itself counts hits/visits).
    pub hit: f32,
    /// Added to each cell a beam passes through (ln(0.4/0.6) ≈ −0.41).
    pub miss: f32,
    /// Clamp of the log-odds (±ln(0.99/0.01) ≈ ±4.6), so cells can change.
    pub clamp: f32,
    /// Ours: a beam without an endpoint (no return, or cropped at
    /// maxUrange) stops clearing at the first cell whose log-odds is above
    /// this. Default `f32::INFINITY`: it clears its whole length, right for
    /// a laser, whose max-range reading means nothing is there. A depth
    /// camera's pseudo-scan also reports no return for surfaces nearer than
    /// its minimum range (the Kinect's 0.8 m), so for it 0 (stop at cells
    /// already more likely occupied than free) keeps such beams from
    /// clearing through the wall the robot stands at (`sweeper demo`).
    pub stop_free_above: f32,
}

impl Default for LogOddsModel {
    /// The parameter registry's defaults ([`crate::params::PARAMS`]).
    fn default() -> Self {
        crate::config::SlamConfig::default().log_odds
    }
}

impl LogOddsModel {
    /// Every field zero: the blank the registry's defaults are written on.
    pub(crate) const ZERO: LogOddsModel = LogOddsModel {
        hit: 0.0,
        miss: 0.0,
        clamp: 0.0,
        stop_free_above: 0.0,
    };
}

/// A growable tiled log-odds grid with copy-on-write tiles.
#[derive(Clone)]
pub struct TiledMap {
    resolution_m: f64,
    /// Tile coordinates of `tiles[0]`.
    tx0: i32,
    ty0: i32,
    /// Index size in tiles.
    tw: i32,
    th: i32,
    tiles: Vec<Option<Arc<Tile>>>,
}

impl TiledMap {
    /// An empty map of `resolution_m` metres per cell.
    pub fn new(resolution_m: f64) -> TiledMap {
        TiledMap {
            resolution_m,
            tx0: 0,
            ty0: 0,
            tw: 0,
            th: 0,
            tiles: Vec::new(),
        }
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The cell holding world point (x, y).
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> (i32, i32) {
        let s = 1.0 / self.resolution_m;
        let f = |v: f64| {
            let t = v as i32;
            t - ((t as f64) > v) as i32
        };
        (f(x * s), f(y * s))
    }

    /// The cell, or `None` where nothing was ever written.
    #[inline]
    pub fn get(&self, ix: i32, iy: i32) -> Option<Cell> {
        let tx = (ix >> TILE_BITS) - self.tx0;
        let ty = (iy >> TILE_BITS) - self.ty0;
        if tx < 0 || ty < 0 || tx >= self.tw || ty >= self.th {
            return None;
        }
        let tile = self.tiles[(ty * self.tw + tx) as usize].as_ref()?;
        Some(tile.cell(((iy & TILE_MASK) * TILE + (ix & TILE_MASK)) as usize))
    }

    /// The cells of the tile with tile coordinates (tx, ty), if it exists.
    #[inline]
    fn tile_at(&self, tx: i32, ty: i32) -> Option<&Tile> {
        let (lx, ly) = (tx - self.tx0, ty - self.ty0);
        if lx < 0 || ly < 0 || lx >= self.tw || ly >= self.th {
            return None;
        }
        self.tiles[(ly * self.tw + lx) as usize].as_deref()
    }

    /// A reader that remembers the last tile it looked in (neighbouring
    /// lookups, as the matcher does them, mostly stay in one tile).
    #[inline]
    pub fn cursor(&self) -> Cursor<'_> {
        Cursor {
            map: self,
            tx: i32::MIN,
            ty: i32::MIN,
            tile: None,
        }
    }

    /// Log-odds of a cell (0 = unknown where never written).
    #[inline]
    pub fn log_odds(&self, ix: i32, iy: i32) -> f32 {
        self.get(ix, iy).map_or(0.0, |c| c.log_odds())
    }

    /// Makes sure tiles `[tx_lo, tx_hi] × [ty_lo, ty_hi]` are inside the index.
    fn reserve_tiles(&mut self, tx_lo: i32, ty_lo: i32, tx_hi: i32, ty_hi: i32) {
        if self.tw > 0
            && tx_lo >= self.tx0
            && ty_lo >= self.ty0
            && tx_hi < self.tx0 + self.tw
            && ty_hi < self.ty0 + self.th
        {
            return;
        }
        // Grow with some slack so that a moving robot does not regrow often.
        let slack = 4;
        let (nx0, ny0, nx1, ny1) = if self.tw == 0 {
            (tx_lo - slack, ty_lo - slack, tx_hi + slack, ty_hi + slack)
        } else {
            (
                self.tx0.min(tx_lo - slack),
                self.ty0.min(ty_lo - slack),
                (self.tx0 + self.tw - 1).max(tx_hi + slack),
                (self.ty0 + self.th - 1).max(ty_hi + slack),
            )
        };
        let (nw, nh) = (nx1 - nx0 + 1, ny1 - ny0 + 1);
        let mut tiles = vec![None; (nw * nh) as usize];
        for ty in 0..self.th {
            for tx in 0..self.tw {
                let old = std::mem::take(&mut self.tiles[(ty * self.tw + tx) as usize]);
                let (gx, gy) = (tx + self.tx0 - nx0, ty + self.ty0 - ny0);
                tiles[(gy * nw + gx) as usize] = old;
            }
        }
        self.tiles = tiles;
        self.tx0 = nx0;
        self.ty0 = ny0;
        self.tw = nw;
        self.th = nh;
    }

    /// Makes the cells `[lo, hi]` writable (grows the index).
    pub fn reserve_cells(&mut self, lo: (i32, i32), hi: (i32, i32)) {
        self.reserve_tiles(
            lo.0 >> TILE_BITS,
            lo.1 >> TILE_BITS,
            hi.0 >> TILE_BITS,
            hi.1 >> TILE_BITS,
        );
    }

    /// The tile of a cell for writing, copying it if it is shared, and the
    /// cell's index in it. The cell must have been reserved with
    /// [`TiledMap::reserve_cells`].
    #[inline]
    fn tile_mut_reserved(&mut self, ix: i32, iy: i32) -> (&mut Tile, usize) {
        let tx = (ix >> TILE_BITS) - self.tx0;
        let ty = (iy >> TILE_BITS) - self.ty0;
        debug_assert!(tx >= 0 && ty >= 0 && tx < self.tw && ty < self.th);
        let slot = &mut self.tiles[(ty * self.tw + tx) as usize];
        let tile = slot.get_or_insert_with(Tile::empty);
        (
            Arc::make_mut(tile),
            ((iy & TILE_MASK) * TILE + (ix & TILE_MASK)) as usize,
        )
    }

    /// Integrates one scan by ray casting: every cell a beam crosses gets the
    /// miss update, the cell it ends in the hit update and the endpoint.
    /// A reading noisier than its cell resolves (`sigma_m` above
    /// [`crate::filter::cell_sigma_m`]) adds the hit scaled by the ratio of
    /// the variances, (σ_cell/σ)² (the evidence it carries against a
    /// reading its cell pins down), and clears only up to two σ before its
    /// endpoint, where the surface may really be: a far, noisy reading
    /// neither draws a thick wall nor carves into one a near reading
    /// mapped. A laser's readings (σ ≈ 1 cm < 1.4 cm at 5 cm cells) are
    /// integrated as before.
    /// `beams` are (range, bearing) in the laser frame; `laser` is the laser
    /// pose in the map; a beam with `hit = false` marks free space only.
    pub fn integrate(&mut self, laser: &Pose2, beams: &[Beam], model: &LogOddsModel) {
        self.integrate_with(laser, beams, model, true);
    }

    /// [`TiledMap::integrate`] without the endpoint layer: the log-odds
    /// only, all an occupancy grid needs (no tile grows its endpoint
    /// layer, three quarters of the bytes of a tile that has one).
    pub fn integrate_occupancy(&mut self, laser: &Pose2, beams: &[Beam], model: &LogOddsModel) {
        self.integrate_with(laser, beams, model, false);
    }

    fn integrate_with(
        &mut self,
        laser: &Pose2,
        beams: &[Beam],
        model: &LogOddsModel,
        endpoints: bool,
    ) {
        if beams.is_empty() {
            return;
        }
        let start = self.cell_of(laser.x, laser.y);
        // Reserve the bounding box of every ray once.
        let (mut lo, mut hi) = (start, start);
        let ends: Vec<(f64, f64)> = beams
            .iter()
            .map(|b| {
                let (s, c) = (laser.yaw + b.bearing_rad).sin_cos();
                (laser.x + b.range_m * c, laser.y + b.range_m * s)
            })
            .collect();
        for &(x, y) in &ends {
            let (cx, cy) = self.cell_of(x, y);
            lo = (lo.0.min(cx), lo.1.min(cy));
            hi = (hi.0.max(cx), hi.1.max(cy));
        }
        self.reserve_cells(lo, hi);
        for (b, &(ex, ey)) in beams.iter().zip(&ends) {
            let end = self.cell_of(ex, ey);
            let on_cell = |map: &mut TiledMap, cx: i32, cy: i32| {
                let (t, k) = map.tile_mut_reserved(cx, cy);
                t.add_log_odds(k, model.miss, model.clamp);
            };
            if !b.hit {
                // A beam without an endpoint clears up to the first cell
                // above `stop_free_above` (see there).
                bresenham_until(start, end, |cx, cy| {
                    let (t, k) = self.tile_mut_reserved(cx, cy);
                    if t.cell(k).log_odds() > model.stop_free_above {
                        return false;
                    }
                    t.add_log_odds(k, model.miss, model.clamp);
                    true
                });
                continue;
            }
            let cell_sigma = crate::filter::cell_sigma_m(self.resolution_m);
            let (hit, clear_to_sq) = if b.sigma_m > cell_sigma {
                let r = cell_sigma / b.sigma_m;
                let clear = (b.range_m - 2.0 * b.sigma_m).max(0.0) / self.resolution_m;
                (model.hit * (r * r) as f32, clear * clear)
            } else {
                (model.hit, f64::INFINITY)
            };
            let (ox, oy) = (laser.x / self.resolution_m, laser.y / self.resolution_m);
            bresenham(start, end, |cx, cy| {
                let near = || {
                    let (dx, dy) = (cx as f64 + 0.5 - ox, cy as f64 + 0.5 - oy);
                    dx * dx + dy * dy <= clear_to_sq
                };
                if (cx, cy) != end && (clear_to_sq.is_infinite() || near()) {
                    on_cell(self, cx, cy);
                }
            });
            let inv = 1.0 / self.resolution_m;
            let (t, k) = self.tile_mut_reserved(end.0, end.1);
            t.add_log_odds(k, hit, model.clamp);
            if endpoints {
                t.add_hit(k, ex * inv - end.0 as f64, ey * inv - end.1 as f64);
            }
        }
    }

    /// Bounding box of written cells (inclusive), if any.
    pub fn bounds(&self) -> Option<((i32, i32), (i32, i32))> {
        let mut b: Option<((i32, i32), (i32, i32))> = None;
        for ty in 0..self.th {
            for tx in 0..self.tw {
                if self.tiles[(ty * self.tw + tx) as usize].is_some() {
                    let lo = ((tx + self.tx0) * TILE, (ty + self.ty0) * TILE);
                    let hi = (lo.0 + TILE - 1, lo.1 + TILE - 1);
                    b = Some(match b {
                        None => (lo, hi),
                        Some((l, h)) => (
                            (l.0.min(lo.0), l.1.min(lo.1)),
                            (h.0.max(hi.0), h.1.max(hi.1)),
                        ),
                    });
                }
            }
        }
        b
    }

    /// Number of tiles this map refers to.
    pub fn tile_count(&self) -> usize {
        self.tiles.iter().filter(|t| t.is_some()).count()
    }

    /// Identities of the tiles (for counting shared memory across particles).
    pub fn tile_ids(&self) -> impl Iterator<Item = usize> + '_ {
        self.tiles
            .iter()
            .flatten()
            .map(|t| Arc::as_ptr(t) as *const u8 as usize)
    }

    /// The tiles by identity (for counting shared memory across
    /// particles) with the bytes each holds.
    pub fn tile_bytes(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.tiles
            .iter()
            .flatten()
            .map(|t| (Arc::as_ptr(t) as *const u8 as usize, t.bytes()))
    }

    /// The map as an occupancy grid cropped to the written cells (plus a
    /// one-cell margin): occupied where p > `occupied_above`, free where
    /// p < `free_below`, unknown otherwise or where never seen. No
    /// probability layer: at 4 bytes a cell it was a third of the peak
    /// memory on MIT Killian (40 M cells), and nothing downstream reads it.
    pub fn to_grid(&self, occupied_above: f64, free_below: f64) -> Option<OccupancyGrid> {
        let (lo, hi) = self.bounds()?;
        // Crop to cells actually observed.
        let (mut clo, mut chi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        for iy in lo.1..=hi.1 {
            for ix in lo.0..=hi.0 {
                if self.get(ix, iy).is_some_and(|c| c.log_odds() != 0.0) {
                    clo = (clo.0.min(ix), clo.1.min(iy));
                    chi = (chi.0.max(ix), chi.1.max(iy));
                }
            }
        }
        if clo.0 > chi.0 {
            return None;
        }
        let (lo, hi) = ((clo.0 - 1, clo.1 - 1), (chi.0 + 1, chi.1 + 1));
        let w = (hi.0 - lo.0 + 1) as usize;
        let h = (hi.1 - lo.1 + 1) as usize;
        let mut cells = Vec::with_capacity(w * h);
        for iy in lo.1..=hi.1 {
            for ix in lo.0..=hi.0 {
                let l = self.log_odds(ix, iy);
                if l == 0.0 {
                    cells.push(CellState::Unknown);
                    continue;
                }
                let p = 1.0 - 1.0 / (1.0 + (l as f64).exp());
                cells.push(if p > occupied_above {
                    CellState::Occupied
                } else if p < free_below {
                    CellState::Free
                } else {
                    CellState::Unknown
                });
            }
        }
        let origin = Pose2::new(
            lo.0 as f64 * self.resolution_m,
            lo.1 as f64 * self.resolution_m,
            0.0,
        );
        OccupancyGrid::from_cells(w, h, self.resolution_m, origin, cells).ok()
    }
}

/// Cached tile lookups; see [`TiledMap::cursor`].
pub struct Cursor<'a> {
    map: &'a TiledMap,
    tx: i32,
    ty: i32,
    tile: Option<&'a Tile>,
}

impl<'a> Cursor<'a> {
    #[inline]
    pub fn get(&mut self, ix: i32, iy: i32) -> Option<Cell> {
        let (tx, ty) = (ix >> TILE_BITS, iy >> TILE_BITS);
        if tx != self.tx || ty != self.ty {
            self.tx = tx;
            self.ty = ty;
            self.tile = self.map.tile_at(tx, ty);
        }
        self.tile
            .map(|t| t.cell(((iy & TILE_MASK) * TILE + (ix & TILE_MASK)) as usize))
    }
}

/// One beam to integrate: range and bearing in the laser frame; `hit` is
/// false for max-range readings that only clear space; `sigma_m` is the
/// reading's range noise (0: exact; see [`TiledMap::integrate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    pub range_m: f64,
    pub bearing_rad: f64,
    pub hit: bool,
    pub sigma_m: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_noisy_reading_hits_less_and_does_not_carve_a_mapped_wall() {
        let model = LogOddsModel::default();
        let laser = Pose2::new(0.0, 0.0, 0.0);
        let beam = |range_m: f64, sigma_m: f64| Beam {
            range_m,
            bearing_rad: 0.0,
            hit: true,
            sigma_m,
        };
        // An exact and a noisy (σ 10 cm) reading of the same wall at 2 m.
        let (mut exact, mut noisy) = (TiledMap::new(0.05), TiledMap::new(0.05));
        exact.integrate(&laser, &[beam(2.02, 0.0)], &model);
        noisy.integrate(&laser, &[beam(2.02, 0.1)], &model);
        let (wx, wy) = exact.cell_of(2.02, 0.0);
        let c = crate::filter::cell_sigma_m(0.05);
        // (Log-odds are stored to about 1e-4.)
        assert!((exact.log_odds(wx, wy) - model.hit).abs() < 1e-3);
        assert!((noisy.log_odds(wx, wy) - model.hit * (c * c / 0.01) as f32).abs() < 1e-3);
        // The noisy reading clears up to 2σ before its end only.
        let (nx, ny) = exact.cell_of(1.9, 0.0);
        assert!(exact.log_odds(nx, ny) < 0.0);
        assert_eq!(noisy.log_odds(nx, ny), 0.0);
        let (fx, fy) = exact.cell_of(1.0, 0.0);
        assert!(noisy.log_odds(fx, fy) < 0.0);
        // A wall mapped at 2 m survives a noisy reading 15 cm behind it,
        // which an exact reading there would clear.
        let mut m = TiledMap::new(0.05);
        for _ in 0..2 {
            m.integrate(&laser, &[beam(2.02, 0.0)], &model);
        }
        let mut cleared = m.clone();
        m.integrate(&laser, &[beam(2.17, 0.1)], &model);
        cleared.integrate(&laser, &[beam(2.17, 0.0)], &model);
        assert!((m.log_odds(wx, wy) - 2.0 * model.hit).abs() < 1e-3);
        assert!(cleared.log_odds(wx, wy) < 2.0 * model.hit - 0.1);
    }

    #[test]
    fn ray_casting_marks_free_path_and_occupied_end() {
        let mut m = TiledMap::new(0.05);
        let beams = [Beam {
            range_m: 1.0,
            bearing_rad: 0.0,
            hit: true,
            sigma_m: 0.0,
        }];
        let laser = Pose2::new(-3.0, 2.0, 0.0);
        m.integrate(&laser, &beams, &LogOddsModel::default());
        let (ex, ey) = m.cell_of(-2.0, 2.0);
        assert!(m.log_odds(ex, ey) > 0.0);
        let c = m.get(ex, ey).unwrap();
        let (mx, my) = c.mean_hit(ex, ey, 0.05).unwrap();
        assert!((mx + 2.0).abs() < 1e-5 && (my - 2.0).abs() < 1e-5);
        let (fx, fy) = m.cell_of(-2.5, 2.0);
        assert!(m.log_odds(fx, fy) < 0.0);
        // Never-seen space is unknown.
        assert_eq!(m.get(1000, 1000), None);
        // Max-range beams clear without an endpoint.
        let mut m2 = TiledMap::new(0.05);
        m2.integrate(
            &laser,
            &[Beam {
                range_m: 1.0,
                bearing_rad: 0.0,
                hit: false,
                sigma_m: 0.0,
            }],
            &LogOddsModel::default(),
        );
        assert!(m2.log_odds(ex, ey) < 0.0);
    }

    #[test]
    fn beams_without_endpoint_stop_clearing_at_a_known_wall() {
        let model = LogOddsModel {
            stop_free_above: 0.0,
            ..LogOddsModel::default()
        };
        let mut m = TiledMap::new(0.05);
        let laser = Pose2::new(0.0, 0.0, 0.0);
        // A wall at x = 0.5 m, seen from 1 m away a few times.
        let hit = [Beam {
            range_m: 1.0,
            bearing_rad: 0.0,
            hit: true,
            sigma_m: 0.0,
        }];
        for _ in 0..3 {
            m.integrate(&Pose2::new(-0.5, 0.0, 0.0), &hit, &model);
        }
        let (wx, wy) = m.cell_of(0.5, 0.0);
        assert!(m.log_odds(wx, wy) > 0.0);
        // Then a no-return beam from nearer than a depth camera's minimum
        // range: it clears the way to the wall, not the wall or behind it.
        let none = [Beam {
            range_m: 3.0,
            bearing_rad: 0.0,
            hit: false,
            sigma_m: 0.0,
        }];
        let before = m.log_odds(wx, wy);
        m.integrate(&laser, &none, &model);
        let (fx, fy) = m.cell_of(0.25, 0.0);
        assert!(m.log_odds(fx, fy) < 0.0);
        assert_eq!(m.log_odds(wx, wy), before);
        let (bx, by) = m.cell_of(1.5, 0.0);
        assert_eq!(m.log_odds(bx, by), 0.0);
        // By default (a laser's max-range reading) it clears through.
        m.integrate(&laser, &none, &LogOddsModel::default());
        assert!(m.log_odds(wx, wy) < before);
        assert!(m.log_odds(bx, by) < 0.0);
    }

    #[test]
    fn a_cell_is_eight_bytes_and_keeps_its_mean_far_from_the_origin() {
        assert_eq!(std::mem::size_of::<Cell>(), 8);
        // 1 000 endpoints scattered over a cell 300 m from the origin (an
        // f32 sum of world coordinates would be centimetres off by now).
        let res = 0.05;
        let mut m = TiledMap::new(res);
        let (x0, y0) = (300.0 + 0.2 * res, -250.0 + 0.7 * res);
        let (mut sx, mut sy) = (0.0, 0.0);
        let n = 1000;
        for k in 0..n {
            let (dx, dy) = (
                (k % 7) as f64 / 7.0 * 0.5 * res,
                (k % 11) as f64 / 11.0 * 0.25 * res,
            );
            let (ex, ey) = (x0 + dx, y0 + dy);
            sx += ex;
            sy += ey;
            let laser = Pose2::new(ex - 1.0, ey, 0.0);
            m.integrate(
                &laser,
                &[Beam {
                    range_m: 1.0,
                    bearing_rad: 0.0,
                    hit: true,
                    sigma_m: 0.0,
                }],
                &LogOddsModel::default(),
            );
        }
        let (ix, iy) = m.cell_of(x0, y0);
        let c = m.get(ix, iy).unwrap();
        assert_eq!(c.hits(), n);
        let (mx, my) = c.mean_hit(ix, iy, res).unwrap();
        let (tx, ty) = (sx / n as f64, sy / n as f64);
        assert!(
            (mx - tx).abs() < 1e-4 && (my - ty).abs() < 1e-4,
            "{mx} {my} against {tx} {ty}"
        );
        // Log-odds saturate at the clamp and step by the model's increments.
        assert!((c.log_odds() - LogOddsModel::default().clamp).abs() < 1e-3);
        let mut one = Cell::default();
        one.add_log_odds(0.85, 4.6);
        one.add_log_odds(-0.41, 4.6);
        assert!((one.log_odds() - 0.44).abs() < 1e-3);
    }

    #[test]
    fn clones_share_tiles_until_written() {
        let mut a = TiledMap::new(0.05);
        let beams: Vec<Beam> = (0..180)
            .map(|i| Beam {
                range_m: 3.0,
                bearing_rad: (i as f64).to_radians() - 1.5,
                hit: true,
                sigma_m: 0.0,
            })
            .collect();
        a.integrate(&Pose2::IDENTITY, &beams, &LogOddsModel::default());
        let b = a.clone();
        let shared = |x: &TiledMap, y: &TiledMap| {
            let ids: std::collections::HashSet<usize> = x.tile_ids().collect();
            y.tile_ids().filter(|i| ids.contains(i)).count()
        };
        assert_eq!(shared(&a, &b), a.tile_count());
        let mut c = b.clone();
        let ahead = [Beam {
            range_m: 3.0,
            bearing_rad: 0.0,
            hit: true,
            sigma_m: 0.0,
        }];
        c.integrate(
            &Pose2::new(10.0, 0.0, 0.0),
            &ahead,
            &LogOddsModel::default(),
        );
        // Only the tiles the new ray touched were copied.
        let total = c.tile_count();
        let s = shared(&a, &c);
        assert!(s > 0 && s < total, "shared {s} of {total}");
        // `a` is unchanged by writes into `c`.
        let (x, y) = a.cell_of(10.5, 0.0);
        assert_eq!(a.log_odds(x, y), 0.0);
        assert!(c.log_odds(x, y) < 0.0);
    }

    #[test]
    fn grows_in_every_direction_and_exports_a_grid() {
        let mut m = TiledMap::new(0.1);
        let model = LogOddsModel::default();
        for p in [Pose2::new(-20.0, -20.0, 0.0), Pose2::new(20.0, 15.0, 1.0)] {
            m.integrate(
                &p,
                &[Beam {
                    range_m: 2.0,
                    bearing_rad: 0.0,
                    hit: true,
                    sigma_m: 0.0,
                }],
                &model,
            );
        }
        let g = m.to_grid(0.65, 0.45).unwrap();
        let c = g.counts();
        assert!(c.occupied == 2, "{c:?}");
        assert!(c.free >= 30);
    }
}
