//! Walking a ray through the grid cell by cell (Amanatides & Woo 1987), the
//! primitive under both simulated sensors, and the jumping walk the sensors
//! use: it leaves a whole uniform square of cells per step.
//!
//! # Speed
//! The sensors walk many rays per frame (the Kinect 640, one per image
//! column; the lidar 360), about 19 steps each for the Kinect on a
//! conference-room lap, and a step is a serial chain of ~50 cycles (load
//! the cell's clearance, two exit distances, a floor, the next cell's
//! index). [`walk_hits_many`] therefore walks [`LANES`] rays in lockstep,
//! their arithmetic in one array per quantity so it runs on all lanes at
//! once (AVX2 when the CPU has it; otherwise the same operations in the
//! same order, so the same results, tested), and a lane that ends takes the
//! next ray at once. A step has no data-dependent branch: the cell step and
//! the jump across a square are one computation (a cell step is a jump
//! across a 1×1 square), the exit distance of a column is (c − o)·a + k·j
//! with per-ray o, a, j (the direction's sign folded in), the next cell is
//! the floor of the exit point nudged along the ray, and a crossing is
//! always written (in place, in its lane's buffer) and kept only when its
//! cell is not empty. The one unpredictable branch left is "some lane
//! ended", about once per ray. Rays are all set up first. Values built in
//! memory and read back wider than written (a store-forwarding stall, up to
//! half the time in earlier versions) are avoided.
//!
//! Measured on the shared 2-core Zen 1 VM (other core busy, load ≈ 2), CPU
//! per frame against the previous walk (four lanes, a branch per kind of
//! step) in the same run: the Kinect's 640 columns with the full image's
//! stop ≈ 150–165 µs instead of ≈ 285–345 µs on lap poses (1.9–2.1×), with
//! the rows-only render's ≈ 85–98 µs instead of ≈ 145–171 µs (1.65–1.75×);
//! `cargo bench -p sweeper-sim --bench sim` (one pose): noise-free full
//! frame 358 → 259 µs, rows-only frame 233 → 142 µs, 360-beam lidar scan
//! 105 → 64 µs. Noise-free full images are bit-identical to the previous
//! walk's (checked on 200 lap poses).
//!
//! When the stop is a height band ([`walk_hits_many_band`], the Kinect's
//! and the lidar's),
//! the AVX2 step is written out in vector instructions (`step_band_avx2`:
//! the stop test vectorized, cell loads without bounds checks, crossings
//! written through per-lane pointers), about 200 instructions per four
//! lanes instead of the compiler's 300: the Kinect's lockstep walk on a
//! conference-room lap (full image) ≈ 90–100 µs per frame instead of
//! ≈ 115–130 µs (same run, quiet machine).
//!
//! The Kinect walks with [`walk_hits_many_band32`]: the same walk with the
//! lanes' arithmetic in f32, eight lanes per AVX2 vector (grid coordinates
//! of at most [`MAX_SIDE32_CELLS`] cells are resolved to ~1e-5 cells,
//! distances under 10 m to ~1e-6 m), and without a nudge: a square is left
//! exactly (`Walker32::step`). Its crossings are the f64 walk's but for
//! rays within ~1e-5 cells of a cell corner, distances within 1e-4 m
//! (tested on random worlds). The lidar keeps the f64 walk.

use crate::world::{Extent, World};
use std::ops::ControlFlow;

/// Rays [`walk_hits_many`] walks at once.
pub const LANES: usize = 8;

/// Rays [`walk_hits_many_band32`] walks at once (one AVX2 vector of f32).
pub const LANES32: usize = 8;

/// One cell a ray crosses: its indices and the distances (metres from the ray
/// start, along the ray) where the ray enters and leaves it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct CellCrossing {
    pub col: i64,
    pub row: i64,
    pub enter_m: f64,
    pub exit_m: f64,
}

/// A ray in grid units (cells), set up for a walk.
#[derive(Debug, Clone, Copy)]
struct Ray {
    res: f64,
    /// Start, in cells (fractional).
    gx: f64,
    gy: f64,
    /// Unit direction in the grid frame.
    dx: f64,
    dy: f64,
    w: i64,
    h: i64,
    /// The start cell.
    col0: i64,
    row0: i64,
    max_cells: f64,
    step_c: i64,
    step_r: i64,
    /// Ray length per column / row crossed.
    t_dx: f64,
    t_dy: f64,
    /// The ray leaves column c at (c − ox)·ax and row r at (r − oy)·ay
    /// (ray parameter, cells): the direction's sign is folded into o and a,
    /// and an axis the ray runs along has o = −∞, a = 1 (never left).
    ox: f64,
    ax: f64,
    oy: f64,
    ay: f64,
}

impl Ray {
    /// None when the start is not finite or outside the grid.
    fn new(world: &World, x: f64, y: f64, angle_rad: f64, max_m: f64) -> Option<Ray> {
        let (dy, dx) = (angle_rad - world.grid().origin().yaw).sin_cos();
        Ray::with_grid_dir(world, x, y, (dx, dy), max_m)
    }

    /// The ray along the world-frame unit vector `dir` (turned into the
    /// grid's frame here; no trigonometry when the grid is not rotated).
    #[inline(always)]
    fn with_dir(world: &World, x: f64, y: f64, dir: (f64, f64), max_m: f64) -> Option<Ray> {
        let yaw = world.grid().origin().yaw;
        let d = if yaw == 0.0 {
            dir
        } else {
            let (s, c) = yaw.sin_cos();
            (c * dir.0 + s * dir.1, c * dir.1 - s * dir.0)
        };
        Ray::with_grid_dir(world, x, y, d, max_m)
    }

    /// None also when the direction is not finite or zero. (Inlined: a
    /// ray built in memory and read back as a walker stalled.)
    #[inline(always)]
    fn with_grid_dir(
        world: &World,
        x: f64,
        y: f64,
        (dx, dy): (f64, f64),
        max_m: f64,
    ) -> Option<Ray> {
        let grid = world.grid();
        let res = grid.resolution_m();
        // An unrotated grid's transform, exactly as world_to_grid_f computes
        // it (cos 0 = 1, sin 0 = 0) but without its two sincos calls: the
        // Kinect starts 640 rays per frame.
        let o = grid.origin();
        let (gx, gy) = if o.yaw == 0.0 {
            ((x - o.x) / res, (y - o.y) / res)
        } else {
            grid.world_to_grid_f(x, y)
        };
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        if !(gx.is_finite() && gy.is_finite() && dx.is_finite() && dy.is_finite())
            || (dx == 0.0 && dy == 0.0)
        {
            return None;
        }
        let col0 = floor_i64(gx);
        let row0 = floor_i64(gy);
        if col0 < 0 || row0 < 0 || col0 >= w || row0 >= h {
            return None;
        }
        let inv = |d: f64| {
            if d != 0.0 {
                1.0 / d.abs()
            } else {
                f64::INFINITY
            }
        };
        let (t_dx, t_dy) = (inv(dx), inv(dy));
        // Leaving column c: (c + 1 − g)·t_d = (c − (g − 1))·t_d going up,
        // (g − c)·t_d = (c − g)·(−t_d) going down (bit for bit the same).
        let exit = |g: f64, d: f64, t_d: f64| {
            if d > 0.0 {
                (g - 1.0, t_d)
            } else if d < 0.0 {
                (g, -t_d)
            } else {
                (f64::NEG_INFINITY, 1.0)
            }
        };
        let (ox, ax) = exit(gx, dx, t_dx);
        let (oy, ay) = exit(gy, dy, t_dy);
        Some(Ray {
            res,
            gx,
            gy,
            dx,
            dy,
            w,
            h,
            col0,
            row0,
            max_cells: max_m / res,
            step_c: if dx > 0.0 { 1 } else { -1 },
            step_r: if dy > 0.0 { 1 } else { -1 },
            t_dx,
            t_dy,
            ox,
            ax,
            oy,
            ay,
        })
    }

    /// Ray parameter (cells from the start) where the ray leaves column `c`.
    #[inline(always)]
    fn exit_x(&self, c: f64) -> f64 {
        (c - self.ox) * self.ax
    }

    /// Ray parameter where the ray leaves row `r`.
    #[inline(always)]
    fn exit_y(&self, r: f64) -> f64 {
        (r - self.oy) * self.ay
    }
}

/// Visits the cells the ray from world point (x, y) along world heading
/// `angle_rad` crosses, in order, until `max_m`, the grid's edge, or the
/// visitor breaks. Returns the visitor's break value, if any.
pub fn walk<B>(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    max_m: f64,
    mut visit: impl FnMut(CellCrossing) -> ControlFlow<B>,
) -> Option<B> {
    let ray = Ray::new(world, x, y, angle_rad, max_m)?;
    let Ray {
        res,
        w,
        h,
        max_cells,
        step_c,
        step_r,
        t_dx,
        t_dy,
        ..
    } = ray;
    let (mut col, mut row) = (ray.col0, ray.row0);
    let mut t_max_x = ray.exit_x(col as f64);
    let mut t_max_y = ray.exit_y(row as f64);
    let mut t = 0.0f64;
    loop {
        let t_next = t_max_x.min(t_max_y);
        let crossing = CellCrossing {
            col,
            row,
            enter_m: t * res,
            exit_m: t_next.min(max_cells) * res,
        };
        if let ControlFlow::Break(b) = visit(crossing) {
            return Some(b);
        }
        if t_next >= max_cells {
            return None;
        }
        t = t_next;
        if t_max_x < t_max_y {
            col += step_c;
            t_max_x += t_dx;
        } else {
            row += step_r;
            t_max_y += t_dy;
        }
        if col < 0 || row < 0 || col >= w || row >= h {
            return None;
        }
    }
}

/// The grid a jumping walk runs on: size, cell size, and per cell the
/// clearance and extent.
#[derive(Clone, Copy)]
struct Cells<'a> {
    w: i64,
    h: i64,
    res: f64,
    clear: &'a [u8],
    ext: &'a [Extent],
}

impl<'a> Cells<'a> {
    fn of(world: &'a World) -> Cells<'a> {
        Cells {
            w: world.width() as i64,
            h: world.height() as i64,
            res: world.resolution_m(),
            clear: world.clearance(),
            ext: world.extents(),
        }
    }
}

/// A ray of the jumping walk and where it stands: the cell and the ray
/// parameter (cells) where it entered it. Only what a step reads.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
struct Walker {
    col: i64,
    t: f64,
    row: i64,
    /// Leaving column c at (c − ox)·ax, row r at (r − oy)·ay (see [`Ray`]).
    ox: f64,
    ax: f64,
    oy: f64,
    ay: f64,
    /// Ray length per column / row crossed (0 along an axis never left).
    jx: f64,
    jy: f64,
    /// Start + the nudge along the direction ([`Walker::step`]), cells.
    px: f64,
    py: f64,
    /// Unit direction in the grid frame.
    dx: f64,
    dy: f64,
    max_cells: f64,
}

impl Walker {
    #[inline(always)]
    fn start(ray: &Ray) -> Walker {
        let fin = |t: f64| if t.is_finite() { t } else { 0.0 };
        Walker {
            col: ray.col0,
            row: ray.row0,
            t: 0.0,
            ox: ray.ox,
            ax: ray.ax,
            oy: ray.oy,
            ay: ray.ay,
            jx: fin(ray.t_dx),
            jy: fin(ray.t_dy),
            px: ray.gx + NUDGE_CELLS * sign(ray.dx),
            py: ray.gy + NUDGE_CELLS * sign(ray.dy),
            dx: ray.dx,
            dy: ray.dy,
            max_cells: ray.max_cells,
        }
    }

    /// One step of the jumping walk: from a cell of clearance R the ray
    /// leaves the square [col ± k] × [row ± k], k = R − 1, of cells with the
    /// cell's extent (k = 0: the cell itself, Amanatides & Woo's step).
    /// Returns the crossing from where the ray entered the cell to where it
    /// leaves the square, the cell's extent, and whether the walk goes on
    /// (the ray is inside the grid and not at its end). The crossing matters
    /// only when the extent is not empty.
    ///
    /// [`walk_many`] runs the same operations on its arrays of lanes (so
    /// this one ray at a time walk, used for the last rays and by
    /// [`walk_hits`], gives the same crossings, tested). Short, as the
    /// step is the serial chain of the walk: the square's exit distance is the nearer of its far column's
    /// and far row's, each the current cell's plus k cell lengths; the next
    /// cell is the one the ray is in there, nudged [`NUDGE_CELLS`] along
    /// the ray, so the face crossed is passed for certain (rounding errs by
    /// ~1e-13 cells) and no axis goes backwards. Every step thus crosses a
    /// grid line: a walk takes at most width + height + 2 steps. (Where the
    /// ray passes within the nudge of a square's corner, it goes on
    /// diagonally, skipping the corner cell, as a jump always could.)
    #[inline(always)]
    fn step(&mut self, g: &Cells) -> (CellCrossing, Extent, bool) {
        let (col, row, t) = (self.col, self.row, self.t);
        // Inside the grid (checked by the previous step or the start).
        let i = (row * g.w + col) as usize;
        let k = JUMP_CELLS[g.clear.get(i).copied().unwrap_or(1) as usize];
        let e = g.ext.get(i).copied().unwrap_or(Extent::EMPTY);
        // The cell's exits are known before its clearance is.
        let tx = (col as f64 - self.ox) * self.ax + k * self.jx;
        let ty = (row as f64 - self.oy) * self.ay + k * self.jy;
        let t_exit = fmin(tx, ty);
        self.col = floor_i64(self.px + t_exit * self.dx);
        self.row = floor_i64(self.py + t_exit * self.dy);
        let t_out = fmax(t_exit, t);
        self.t = t_out;
        let crossing = CellCrossing {
            col,
            row,
            enter_m: t * g.res,
            exit_m: fmin(t_out, self.max_cells) * g.res,
        };
        let inside = (self.col as u64) < g.w as u64 && (self.row as u64) < g.h as u64;
        (crossing, e, inside & (t_out < self.max_cells))
    }
}

/// How far along the ray (cells) the walk looks for the next cell past a
/// square's face: far above rounding (~1e-13 cells in grids of thousands of
/// cells), far below anything the sensors resolve (5e-11 m in 5 cm cells).
const NUDGE_CELLS: f64 = 1e-9;

/// Per clearance R (a byte): the cells a jump adds to the current one's
/// exit, R − 1 (0 for R ≤ 1).
static JUMP_CELLS: [f64; 256] = {
    let mut t = [0.0; 256];
    let mut r = 2;
    while r < 256 {
        t[r] = (r - 1) as f64;
        r += 1;
    }
    t
};

/// Visits, in order, the non-empty stretches of the ray (same arguments and
/// stopping rules as [`walk`]), jumping across uniform space by the world's
/// [`World::clearance`]: from a cell of clearance R ≥ 2 the ray leaves the
/// (2R − 1)-cell square of one extent around it in one step. Empty squares
/// are skipped; a non-empty one is visited as one crossing from where the
/// ray entered the cell to where it leaves the square (its `col`/`row` are
/// the entry cell's), so consecutive crossings of one extent join up
/// exactly. Distances are computed from the ray's origin at every step, so
/// they agree with [`walk`]'s to rounding.
pub fn walk_hits<B>(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    max_m: f64,
    mut visit: impl FnMut(CellCrossing) -> ControlFlow<B>,
) -> Option<B> {
    let ray = Ray::new(world, x, y, angle_rad, max_m)?;
    let g = Cells::of(world);
    let mut wk = Walker::start(&ray);
    loop {
        let (c, e, more) = wk.step(&g);
        if !e.is_empty() {
            if let ControlFlow::Break(b) = visit(c) {
                return Some(b);
            }
        }
        if !more {
            return None;
        }
    }
}

/// One ray of [`walk_hits_many`]: start (x, y), world-frame unit
/// direction (cos, sin of its heading), length.
#[derive(Debug, Clone, Copy)]
pub struct RaySpec {
    pub x: f64,
    pub y: f64,
    pub dir: (f64, f64),
    pub max_m: f64,
}

/// The non-empty crossings of each ray of one [`walk_hits_many`] call, with
/// their cells' extents. Reuse one across calls: its storage is kept.
#[derive(Debug, Clone, Default)]
pub struct RayHits {
    /// Per ray: the lane that walked it and its range in that lane's
    /// crossings.
    spans: Vec<(u32, u32, u32)>,
    /// Per lane: the crossings of the rays it walked, one ray after the
    /// other, and room after them for the ray it walks (a slot is written
    /// at every step, so as many as a walk has steps).
    lane: [Vec<(CellCrossing, Extent)>; LANES32],
    /// The rays that start in the grid, set up, with their indices.
    walkers: Vec<(Walker, usize)>,
    /// The same for the f32 walk ([`walk_hits_many_band32`]).
    walkers32: Vec<(Walker32, usize)>,
}

impl RayHits {
    /// Ray `j`'s crossings in order (empty for a ray out of range).
    pub fn ray(&self, j: usize) -> &[(CellCrossing, Extent)] {
        self.spans
            .get(j)
            .and_then(|&(l, a, b)| self.lane.get(l as usize)?.get(a as usize..b as usize))
            .unwrap_or(&[])
    }
    /// Number of rays of the last walk.
    pub fn len(&self) -> usize {
        self.spans.len()
    }
    pub fn is_empty(&self) -> bool {
        self.spans.is_empty()
    }
    /// Makes room in lane `j` for a ray's `room` slots from `base`.
    #[inline(always)]
    fn room(&mut self, j: usize, base: usize, room: usize) {
        if let Some(l) = self.lane.get_mut(j) {
            if l.len() < base + room {
                l.resize(base + room, NO_CROSSING);
            }
        }
    }
    /// Ray `id` walked by lane `j` has its `n` crossings from `base`.
    #[inline(always)]
    fn finish(&mut self, j: usize, base: usize, n: usize, id: usize) {
        if let Some(s) = self.spans.get_mut(id) {
            *s = (j as u32, base as u32, (base + n) as u32);
        }
    }
}

/// A lane slot's filler.
const NO_CROSSING: (CellCrossing, Extent) = (
    CellCrossing {
        col: 0,
        row: 0,
        enter_m: 0.0,
        exit_m: 0.0,
    },
    Extent::EMPTY,
);

/// [`walk_hits`] for many rays, [`LANES`] in flight at a time (module
/// doc): ray j's non-empty crossings, with their cells' extents, go to
/// `out.ray(j)` in order, exactly as [`walk_hits`] visits them, until the
/// ray's end or the first crossing whose extent satisfies `stop` (included).
/// A ray starting outside the grid (or not finite) has none.
pub fn walk_hits_many(
    world: &World,
    rays: &[RaySpec],
    stop: impl Fn(&Extent) -> bool,
    out: &mut RayHits,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above), the only
            // requirement of calling a `target_feature(enable = "avx2")` fn.
            unsafe { walk_many_avx2(world, rays, stop, out) };
            return;
        }
    }
    walk_many::<false>(world, rays, stop, None, out)
}

/// Where a walk of [`walk_hits_many_band`] ends: at the first non-empty
/// crossing whose extent reaches from `bottom_m` or lower up to `top_m` or
/// higher (a ray that meets it sees nothing past it in that height band).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopBand {
    pub bottom_m: f64,
    pub top_m: f64,
}

impl StopBand {
    /// True when a crossing of extent `e` ends the walk.
    #[inline(always)]
    pub fn stops(&self, e: &Extent) -> bool {
        !e.is_empty() && e.bottom_m as f64 <= self.bottom_m && e.top_m as f64 >= self.top_m
    }
}

/// [`walk_hits_many`] with its stop given as a [`StopBand`] (the Kinect's
/// and the lidar's stops have this form): the same crossings as
/// `walk_hits_many(world, rays, |e| band.stops(e), out)`, but with AVX2 the
/// lanes' step, stop test and crossing writes are written out in vector
/// instructions (`step_band_avx2`), about half the instructions of the
/// compiler's version of the generic step.
pub fn walk_hits_many_band(world: &World, rays: &[RaySpec], band: StopBand, out: &mut RayHits) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { walk_many_band_avx2(world, rays, band, out) };
            return;
        }
    }
    walk_many::<false>(world, rays, |e| band.stops(e), None, out)
}

/// [`walk_many`] compiled for AVX2: the lanes' arithmetic four at a time,
/// the floor in one instruction (same results: no fused multiply-add).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn walk_many_avx2(
    world: &World,
    rays: &[RaySpec],
    stop: impl Fn(&Extent) -> bool,
    out: &mut RayHits,
) {
    walk_many::<true>(world, rays, stop, None, out)
}

/// [`walk_many`] with the band step [`step_band_avx2`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn walk_many_band_avx2(world: &World, rays: &[RaySpec], band: StopBand, out: &mut RayHits) {
    walk_many::<true>(world, rays, |e| band.stops(e), Some(band), out)
}

/// A lane's crossing slot.
type Slot = (CellCrossing, Extent);

/// Where each lane writes its crossings: its buffer and length (refreshed
/// whenever [`RayHits::room`] may have moved it), the slot index its ray's
/// crossings start at, and the ray's crossings so far.
struct LaneOut<const N: usize = LANES> {
    ptr: [*mut Slot; N],
    len: [usize; N],
    base: [usize; N],
    n: [usize; N],
}

impl<const N: usize> LaneOut<N> {
    /// Lane j's buffer may have moved.
    #[inline(always)]
    fn refresh(&mut self, out: &mut RayHits, j: usize) {
        if let (Some(l), Some(p), Some(n)) = (
            out.lane.get_mut(j),
            self.ptr.get_mut(j),
            self.len.get_mut(j),
        ) {
            (*p, *n) = (l.as_mut_ptr(), l.len());
        }
    }

    /// Writes lane j's crossing in its next slot (if there is room: always,
    /// see [`walk_many`]), kept (counted) when `keep`.
    #[inline(always)]
    fn put(&mut self, j: usize, slot: Slot, keep: bool) {
        let i = self.base[j] + self.n[j];
        if i < self.len[j] {
            // SAFETY: ptr[j] is lane j's buffer of len[j] slots (refreshed
            // after every resize, nothing else touches it meanwhile).
            unsafe { self.ptr[j].add(i).write(slot) };
        }
        self.n[j] += keep as usize;
    }
}

/// The lanes of [`walk_many`], one array per quantity (as [`Walker`]'s
/// fields), so a step's arithmetic runs on all lanes at once.
#[derive(Clone, Copy)]
struct Lanes {
    /// The cells (integer-valued) and entry ray parameters.
    c: [f64; LANES],
    r: [f64; LANES],
    t: [f64; LANES],
    max: [f64; LANES],
    ox: [f64; LANES],
    ax: [f64; LANES],
    oy: [f64; LANES],
    ay: [f64; LANES],
    jx: [f64; LANES],
    jy: [f64; LANES],
    px: [f64; LANES],
    py: [f64; LANES],
    dx: [f64; LANES],
    dy: [f64; LANES],
}

impl Lanes {
    /// Lane j takes the ray `w` from its start.
    #[inline(always)]
    fn set(&mut self, j: usize, w: &Walker) {
        if j < LANES {
            self.c[j] = w.col as f64;
            self.r[j] = w.row as f64;
            self.t[j] = w.t;
            self.max[j] = w.max_cells;
            self.ox[j] = w.ox;
            self.ax[j] = w.ax;
            self.oy[j] = w.oy;
            self.ay[j] = w.ay;
            self.jx[j] = w.jx;
            self.jy[j] = w.jy;
            self.px[j] = w.px;
            self.py[j] = w.py;
            self.dx[j] = w.dx;
            self.dy[j] = w.dy;
        }
    }

    /// Lane j's ray where it stands, to finish it alone.
    fn get(&self, j: usize) -> Walker {
        let j = j.min(LANES - 1);
        Walker {
            col: self.c[j] as i64,
            t: self.t[j],
            row: self.r[j] as i64,
            ox: self.ox[j],
            ax: self.ax[j],
            oy: self.oy[j],
            ay: self.ay[j],
            jx: self.jx[j],
            jy: self.jy[j],
            px: self.px[j],
            py: self.py[j],
            dx: self.dx[j],
            dy: self.dy[j],
            max_cells: self.max[j],
        }
    }
}

/// [`walk_hits_many`]'s body: the lanes step together as [`Walker::step`]
/// does, same operations in the same order (so the same results); `ROUND`:
/// floor in one instruction (SSE4.1 and up).
// Lane loops index several lane arrays: the form the vectorizer takes.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn walk_many<const ROUND: bool>(
    world: &World,
    rays: &[RaySpec],
    stop: impl Fn(&Extent) -> bool,
    band: Option<StopBand>,
    out: &mut RayHits,
) {
    let g = Cells::of(world);
    let (wf, hf) = (g.w as f64, g.h as f64);
    out.spans.clear();
    out.spans.resize(rays.len(), (0, 0, 0));
    // A walk has at most w + h + 2 steps, each writing one slot.
    let room = world.width() + world.height() + 4;
    // Every ray set up first (independent work, no serial chain), those
    // that cannot start skipped.
    let mut walkers = std::mem::take(&mut out.walkers);
    walkers.clear();
    for (i, s) in rays.iter().enumerate() {
        if let Some(r) = Ray::with_dir(world, s.x, s.y, s.dir, s.max_m) {
            walkers.push((Walker::start(&r), i));
        }
    }
    let mut queue = walkers.iter();
    let parked = Walker::start(&PARKED);
    let mut l = Lanes {
        c: [0.0; LANES],
        r: [0.0; LANES],
        t: [0.0; LANES],
        max: [0.0; LANES],
        ox: [0.0; LANES],
        ax: [0.0; LANES],
        oy: [0.0; LANES],
        ay: [0.0; LANES],
        jx: [0.0; LANES],
        jy: [0.0; LANES],
        px: [0.0; LANES],
        py: [0.0; LANES],
        dx: [0.0; LANES],
        dy: [0.0; LANES],
    };
    // Per lane: its ray (usize::MAX: none), where it writes, and its
    // crossings so far.
    let mut ids = [usize::MAX; LANES];
    let mut lo = LaneOut {
        ptr: [std::ptr::null_mut(); LANES],
        len: [0; LANES],
        base: [0; LANES],
        n: [0; LANES],
    };
    let mut live = 0;
    for j in 0..LANES {
        let (w, id) = queue.next().copied().unwrap_or((parked, usize::MAX));
        l.set(j, &w);
        ids[j] = id;
        live += (id != usize::MAX) as usize;
        out.room(j, 0, room);
        lo.refresh(out, j);
    }
    // The index of a cell must be exact in i32 for the conversion below.
    let small = (g.w as u64) * (g.h as u64) < (1 << 31);
    // The band step loads cells without checks, clamping indices to them.
    let band = band.filter(|_| !g.clear.is_empty() && !g.ext.is_empty());
    // All lanes busy: lockstep, refilling lanes as their rays end.
    while live == LANES && small {
        let ended = match band {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: ROUND is set only by the `target_feature(enable =
            // "avx2")` callers, run once AVX2 is detected.
            Some(b) if ROUND => unsafe { step_band_avx2(&mut l, &g, (wf, hf), b, &mut lo) },
            _ => step_lanes::<ROUND>(&mut l, &g, (wf, hf), &stop, &mut lo),
        };
        if ended == 0 {
            continue;
        }
        for j in 0..LANES {
            if ended & (1 << j) == 0 {
                continue;
            }
            out.finish(j, lo.base[j], lo.n[j], ids[j]);
            lo.base[j] += lo.n[j];
            lo.n[j] = 0;
            match queue.next() {
                Some((w, id)) => {
                    l.set(j, w);
                    ids[j] = *id;
                    out.room(j, lo.base[j], room);
                    lo.refresh(out, j);
                }
                None => {
                    // Park the lane; the rest finish one by one below.
                    ids[j] = usize::MAX;
                    live -= 1;
                }
            }
        }
    }
    // The last rays (or all of them in a huge grid), one at a time.
    let mut alone = |j: usize, mut wk: Walker, id: usize, b: usize, mut k: usize| {
        out.room(j, b, room);
        loop {
            let (c, e, go) = wk.step(&g);
            let hit = !e.is_empty();
            if hit {
                if let Some(slot) = out.lane[j].get_mut(b + k) {
                    *slot = (c, e);
                    k += 1;
                }
            }
            if !go || (hit && stop(&e)) {
                break;
            }
        }
        out.finish(j, b, k, id);
        b + k
    };
    let mut base = lo.base;
    for j in 0..LANES {
        if ids[j] != usize::MAX {
            base[j] = alone(j, l.get(j), ids[j], base[j], lo.n[j]);
        }
    }
    for &(w, id) in queue {
        base[0] = alone(0, w, id, base[0], 0);
    }
    out.walkers = walkers;
}

/// One lockstep step of all lanes as the generic body of [`walk_many`]
/// computes it (the same operations in the same order, so the same
/// results), with the stop of `band`: four lanes per 256-bit vector, the
/// cells' clearances and extents loaded per lane, the crossings written
/// per lane. Returns the lanes whose rays end (bit j: lane j).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn step_band_avx2(
    l: &mut Lanes,
    g: &Cells,
    (wf, hf): (f64, f64),
    band: StopBand,
    lo: &mut LaneOut,
) -> u32 {
    use std::arch::x86_64::*;
    const FLOOR: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
    let mut ended = 0u32;
    // The last cell index both per-cell arrays have (the caller checks
    // that they are not empty and that it fits in i32).
    let n_cells = g.clear.len().min(g.ext.len());
    let last = _mm_set1_epi32(n_cells.saturating_sub(1).min(i32::MAX as usize) as i32);
    let (wv, hv, zero) = (_mm256_set1_pd(wf), _mm256_set1_pd(hf), _mm256_setzero_pd());
    let (res, blo, bhi) = (
        _mm256_set1_pd(g.res),
        _mm256_set1_pd(band.bottom_m),
        _mm256_set1_pd(band.top_m),
    );
    for h in 0..LANES / 4 {
        let o = 4 * h;
        // Four lanes' quantities from o on (each array has LANES values).
        let ld = |a: &[f64; LANES]| -> __m256d {
            let q: &[f64; 4] = a[o..o + 4].try_into().unwrap_or(&[0.0; 4]);
            // SAFETY: q is four f64s (unaligned load).
            unsafe { _mm256_loadu_pd(q.as_ptr()) }
        };
        let (c, r, t0) = (ld(&l.c), ld(&l.r), ld(&l.t));
        // The cells' indices r·w + c (exact integers, in i32: `small`),
        // clamped to the cells there are (a no-op: every lane's cell is in
        // the grid) so the loads need no check.
        let idx = _mm256_cvttpd_epi32(_mm256_add_pd(_mm256_mul_pd(r, wv), c));
        let idx = _mm_min_epi32(_mm_max_epi32(idx, _mm_setzero_si128()), last);
        let cell = |i: i32| -> (f64, Extent) {
            let i = i as usize;
            // SAFETY: 0 ≤ i ≤ last < the lengths of both (`last`).
            unsafe {
                (
                    *JUMP_CELLS.get_unchecked(*g.clear.get_unchecked(i) as usize),
                    *g.ext.get_unchecked(i),
                )
            }
        };
        let (k0, e0) = cell(_mm_cvtsi128_si32(idx));
        let (k1, e1) = cell(_mm_extract_epi32::<1>(idx));
        let (k2, e2) = cell(_mm_extract_epi32::<2>(idx));
        let (k3, e3) = cell(_mm_extract_epi32::<3>(idx));
        let k = _mm256_setr_pd(k0, k1, k2, k3);
        let tx = _mm256_add_pd(
            _mm256_mul_pd(_mm256_sub_pd(c, ld(&l.ox)), ld(&l.ax)),
            _mm256_mul_pd(k, ld(&l.jx)),
        );
        let ty = _mm256_add_pd(
            _mm256_mul_pd(_mm256_sub_pd(r, ld(&l.oy)), ld(&l.ay)),
            _mm256_mul_pd(k, ld(&l.jy)),
        );
        // fmin(tx, ty): tx where tx < ty, else ty (MINPD's rule).
        let te = _mm256_min_pd(tx, ty);
        let cn = _mm256_round_pd::<FLOOR>(_mm256_add_pd(ld(&l.px), _mm256_mul_pd(te, ld(&l.dx))));
        let rn = _mm256_round_pd::<FLOOR>(_mm256_add_pd(ld(&l.py), _mm256_mul_pd(te, ld(&l.dy))));
        // fmax(te, t0): te where te > t0, else t0 (MAXPD's rule).
        let to = _mm256_max_pd(te, t0);
        let max = ld(&l.max);
        let st = |a: &mut [f64; LANES], v: __m256d| {
            if let Some(q) = a.get_mut(o..o + 4) {
                // SAFETY: q is four f64s (unaligned store).
                unsafe { _mm256_storeu_pd(q.as_mut_ptr(), v) };
            }
        };
        st(&mut l.c, cn);
        st(&mut l.r, rn);
        st(&mut l.t, to);
        let go = _mm256_and_pd(
            _mm256_and_pd(
                _mm256_cmp_pd::<_CMP_GE_OQ>(cn, zero),
                _mm256_cmp_pd::<_CMP_LT_OQ>(cn, wv),
            ),
            _mm256_and_pd(
                _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GE_OQ>(rn, zero),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(rn, hv),
                ),
                _mm256_cmp_pd::<_CMP_LT_OQ>(to, max),
            ),
        );
        // Extents in f64 (exact): hit = !(top <= bottom), stop = hit and
        // the band's test.
        let bot = _mm256_cvtps_pd(_mm_setr_ps(
            e0.bottom_m,
            e1.bottom_m,
            e2.bottom_m,
            e3.bottom_m,
        ));
        let top = _mm256_cvtps_pd(_mm_setr_ps(e0.top_m, e1.top_m, e2.top_m, e3.top_m));
        let hit = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_NLE_UQ>(top, bot)) as u32;
        let stop = _mm256_movemask_pd(_mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LE_OQ>(bot, blo),
            _mm256_cmp_pd::<_CMP_GE_OQ>(top, bhi),
        )) as u32;
        let go = _mm256_movemask_pd(go) as u32;
        ended |= ((!go | (hit & stop)) & 0xf) << o;
        // The crossings: from the entry cell, entry and exit distances.
        let cols = _mm256_cvttpd_epi32(c);
        let rows = _mm256_cvttpd_epi32(r);
        let mut en = [0.0f64; 4];
        let mut ex = [0.0f64; 4];
        let mut ci = [0i32; 4];
        let mut ri = [0i32; 4];
        // SAFETY: four-value arrays (unaligned stores).
        unsafe {
            _mm256_storeu_pd(en.as_mut_ptr(), _mm256_mul_pd(t0, res));
            _mm256_storeu_pd(ex.as_mut_ptr(), _mm256_mul_pd(_mm256_min_pd(to, max), res));
            _mm_storeu_si128(ci.as_mut_ptr() as *mut __m128i, cols);
            _mm_storeu_si128(ri.as_mut_ptr() as *mut __m128i, rows);
        }
        for (q, e) in [e0, e1, e2, e3].into_iter().enumerate() {
            let slot = (
                CellCrossing {
                    col: ci[q] as i64,
                    row: ri[q] as i64,
                    enter_m: en[q],
                    exit_m: ex[q],
                },
                e,
            );
            lo.put(o + q, slot, (hit >> q) & 1 == 1);
        }
    }
    ended
}

/// One lockstep step of all lanes (as [`Walker::step`], lane by lane, in
/// loops the compiler vectorizes), stopping at crossings that satisfy
/// `stop`. Returns the lanes whose rays end (bit j: lane j).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn step_lanes<const ROUND: bool>(
    l: &mut Lanes,
    g: &Cells,
    (wf, hf): (f64, f64),
    stop: &impl Fn(&Extent) -> bool,
    lo: &mut LaneOut,
) -> u32 {
    // The cells' clearances and extents.
    let mut k = [0.0; LANES];
    let mut e = [Extent::EMPTY; LANES];
    for j in 0..LANES {
        let i = l.r[j] * wf + l.c[j];
        // SAFETY: every lane's cell is in the grid (checked by its
        // previous step or the start), so i is an integer in
        // [0, w·h) ⊂ [0, 2³¹) (`small`).
        let i = unsafe { i.to_int_unchecked::<i32>() } as usize;
        k[j] = JUMP_CELLS[g.clear.get(i).copied().unwrap_or(1) as usize];
        e[j] = g.ext.get(i).copied().unwrap_or(Extent::EMPTY);
    }
    let mut t_exit = [0.0; LANES];
    for j in 0..LANES {
        let tx = (l.c[j] - l.ox[j]) * l.ax[j] + k[j] * l.jx[j];
        let ty = (l.r[j] - l.oy[j]) * l.ay[j] + k[j] * l.jy[j];
        t_exit[j] = fmin(tx, ty);
    }
    let (c0, r0, t0) = (l.c, l.r, l.t);
    let mut t_out = [0.0; LANES];
    for j in 0..LANES {
        l.c[j] = floor::<ROUND>(l.px[j] + t_exit[j] * l.dx[j]);
        l.r[j] = floor::<ROUND>(l.py[j] + t_exit[j] * l.dy[j]);
        t_out[j] = fmax(t_exit[j], t0[j]);
    }
    l.t = t_out;
    // Whether each lane's ray goes on: in the grid, before its end.
    let mut go = [false; LANES];
    for j in 0..LANES {
        let (c, r) = (l.c[j], l.r[j]);
        go[j] = (c >= 0.0) & (c < wf) & (r >= 0.0) & (r < hf) & (t_out[j] < l.max[j]);
    }
    // Hits and stops, each in its own loop (vectorizable).
    let mut hit = [false; LANES];
    for j in 0..LANES {
        hit[j] = !e[j].is_empty();
    }
    let mut ended = 0u32;
    for j in 0..LANES {
        ended |= ((!go[j] | (hit[j] && stop(&e[j]))) as u32) << j;
    }
    for j in 0..LANES {
        // Written always, kept when the cell is not empty (no branch).
        // SAFETY: c0, r0 are the lane's in-grid cell (integers).
        let (col, row) = unsafe {
            (
                c0[j].to_int_unchecked::<i32>(),
                r0[j].to_int_unchecked::<i32>(),
            )
        };
        let slot = (
            CellCrossing {
                col: col as i64,
                row: row as i64,
                enter_m: t0[j] * g.res,
                exit_m: fmin(t_out[j], l.max[j]) * g.res,
            },
            e[j],
        );
        lo.put(j, slot, hit[j]);
    }
    ended
}

/// ⌊x⌋ as a float (x well inside the i64 range): one instruction with
/// `ROUND`, else by truncation; exact either way.
#[inline(always)]
fn floor<const ROUND: bool>(x: f64) -> f64 {
    if ROUND {
        x.floor()
    } else {
        floor_i64(x) as f64
    }
}

/// A placeholder ray for lanes without one (never stepped).
const PARKED: Ray = Ray {
    res: 1.0,
    gx: 0.5,
    gy: 0.5,
    dx: 1.0,
    dy: 0.0,
    w: 1,
    h: 1,
    col0: 0,
    row0: 0,
    max_cells: 0.0,
    step_c: 1,
    step_r: -1,
    t_dx: 1.0,
    t_dy: f64::INFINITY,
    ox: -0.5,
    ax: 1.0,
    oy: f64::NEG_INFINITY,
    ay: 1.0,
};

/// The smaller of a and b (one instruction: no NaN handling, none needed).
#[inline(always)]
fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The larger of a and b (one instruction).
#[inline(always)]
fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// −1, 0 or 1 by the sign of d (0 for ±0).
fn sign(d: f64) -> f64 {
    if d > 0.0 {
        1.0
    } else if d < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// ⌊x⌋ without a libm call (x well inside the i64 range).
#[inline(always)]
fn floor_i64(x: f64) -> i64 {
    let i = x as i64;
    i - ((i as f64) > x) as i64
}

// ---------------------------------------------------------------------------
// The f32 band walk: the band walk's lane arithmetic in f32, eight lanes per
// 256-bit vector (the Kinect's walk).

/// Largest grid side (cells) the f32 walk takes (51 m in 5 cm cells);
/// larger grids are walked in f64 ([`walk_hits_many_band`]).
pub const MAX_SIDE32_CELLS: usize = 1024;

/// [`JUMP_CELLS`] in f32 (R − 1, exact).
static JUMP_CELLS32: [f32; 256] = {
    let mut t = [0.0; 256];
    let mut r = 2;
    while r < 256 {
        t[r] = (r - 1) as f32;
        r += 1;
    }
    t
};

/// A ray of the f32 walk: [`Walker`]'s quantities in f32, the cell as
/// integer-valued floats.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Walker32 {
    c: f32,
    r: f32,
    t: f32,
    max: f32,
    ox: f32,
    ax: f32,
    oy: f32,
    ay: f32,
    jx: f32,
    jy: f32,
    px: f32,
    py: f32,
    dx: f32,
    dy: f32,
    /// The direction's signs (0 along an axis never left).
    sx: f32,
    sy: f32,
}

impl Walker32 {
    /// The ray, its f64 set-up rounded to f32. An axis whose direction
    /// component is below 1e-20 (its crossings farther than 1e20 cells,
    /// out of f32's reach) is one the ray runs along.
    #[inline(always)]
    fn start(ray: &Ray) -> Walker32 {
        let axis = |g: f64, d: f64, t_d: f64, o: f64, a: f64| {
            if d.abs() < 1e-20 || !t_d.is_finite() {
                (f32::NEG_INFINITY, 1.0, 0.0, g as f32, 0.0, 0.0)
            } else {
                (
                    o as f32,
                    a as f32,
                    t_d as f32,
                    g as f32,
                    d as f32,
                    sign(d) as f32,
                )
            }
        };
        let (ox, ax, jx, px, dx, sx) = axis(ray.gx, ray.dx, ray.t_dx, ray.ox, ray.ax);
        let (oy, ay, jy, py, dy, sy) = axis(ray.gy, ray.dy, ray.t_dy, ray.oy, ray.ay);
        Walker32 {
            c: ray.col0 as f32,
            r: ray.row0 as f32,
            t: 0.0,
            max: ray.max_cells as f32,
            ox,
            ax,
            oy,
            ay,
            jx,
            jy,
            px,
            py,
            dx,
            dy,
            sx,
            sy,
        }
    }

    /// One step, as [`Walker::step`] in f32 (the one-ray reference of the
    /// lanes' step `step_band32_avx2`: the same operations in the same
    /// order), but with no nudge: f32 rounds the exit point to ~1e-5
    /// cells, so a nudge past it would skip the corner cells of every ray
    /// passing within ~1e-3 cells of a corner (a depth pixel through a
    /// table leg's corner then sees the wall behind). Instead the square
    /// is left exactly: along the axis whose face the ray leaves by, the
    /// next cell is the square's neighbour (col ± (k + 1), exact); along
    /// the other, the floor of the exit point clamped to the square's
    /// range, so no cell is skipped (where rounding lands in the wrong
    /// neighbour, the next step has no length and puts it right). The
    /// walk also ends if a step left the ray in its cell (a guard).
    #[inline(always)]
    fn step(&mut self, g: &Cells) -> (CellCrossing, Extent, bool) {
        let (c, r, t) = (self.c, self.r, self.t);
        // Inside the grid (checked by the previous step or the start).
        let i = (r as i64 * g.w + c as i64) as usize;
        let k = JUMP_CELLS32[g.clear.get(i).copied().unwrap_or(1) as usize];
        let e = g.ext.get(i).copied().unwrap_or(Extent::EMPTY);
        let tx = (c - self.ox) * self.ax + k * self.jx;
        let ty = (r - self.oy) * self.ay + k * self.jy;
        let te = fmin32(tx, ty);
        let kp = k + 1.0;
        let fx = (self.px + te * self.dx).floor();
        let fy = (self.py + te * self.dy).floor();
        let cx = fmin32(fmax32(fx, c - k), c + k);
        let ry = fmin32(fmax32(fy, r - k), r + k);
        let x_exits = tx < ty;
        self.c = if x_exits { c + self.sx * kp } else { cx };
        self.r = if x_exits { ry } else { r + self.sy * kp };
        let to = fmax32(te, t);
        self.t = to;
        let crossing = CellCrossing {
            col: c as i64,
            row: r as i64,
            enter_m: f64::from(t) * g.res,
            exit_m: f64::from(fmin32(to, self.max)) * g.res,
        };
        let (wf, hf) = (g.w as f32, g.h as f32);
        let inside = (self.c >= 0.0) & (self.c < wf) & (self.r >= 0.0) & (self.r < hf);
        let moved = (self.c != c) | (self.r != r);
        (crossing, e, inside & (to < self.max) & moved)
    }
}

/// Where rays from one world point start: in cells and the cell, exactly
/// as [`Ray::with_grid_dir`] computes them (the Kinect's 640 rays of a
/// frame share one start: computed once).
#[derive(Debug, Clone, Copy)]
struct Start32 {
    gx: f64,
    gy: f64,
    col0: i64,
    row0: i64,
}

impl Start32 {
    /// None when the point is not finite or outside the grid.
    #[inline(always)]
    fn of(world: &World, x: f64, y: f64) -> Option<Start32> {
        let grid = world.grid();
        let (res, o) = (grid.resolution_m(), grid.origin());
        let (gx, gy) = if o.yaw == 0.0 {
            ((x - o.x) / res, (y - o.y) / res)
        } else {
            grid.world_to_grid_f(x, y)
        };
        if !(gx.is_finite() && gy.is_finite()) {
            return None;
        }
        let (col0, row0) = (floor_i64(gx), floor_i64(gy));
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        if col0 < 0 || row0 < 0 || col0 >= w || row0 >= h {
            return None;
        }
        Some(Start32 { gx, gy, col0, row0 })
    }
}

impl Walker32 {
    /// `Walker32::start(&Ray::with_dir(world, x, y, dir, max_m)?)` for a
    /// ray from `st` (the start of (x, y)), the same values (tested)
    /// without the start's arithmetic.
    #[inline(always)]
    fn from_start(world: &World, st: &Start32, dir: (f64, f64), max_m: f64) -> Option<Walker32> {
        let grid = world.grid();
        let yaw = grid.origin().yaw;
        let (dx, dy) = if yaw == 0.0 {
            dir
        } else {
            let (s, c) = yaw.sin_cos();
            (c * dir.0 + s * dir.1, c * dir.1 - s * dir.0)
        };
        if !(dx.is_finite() && dy.is_finite()) || (dx == 0.0 && dy == 0.0) {
            return None;
        }
        // Ray::with_grid_dir's exits, then Walker32::start's rounding.
        let axis = |g: f64, d: f64| {
            if d.abs() < 1e-20 {
                (f32::NEG_INFINITY, 1.0, 0.0, g as f32, 0.0, 0.0)
            } else {
                let t_d = 1.0 / d.abs();
                let (o, a) = if d > 0.0 { (g - 1.0, t_d) } else { (g, -t_d) };
                (
                    o as f32,
                    a as f32,
                    t_d as f32,
                    g as f32,
                    d as f32,
                    sign(d) as f32,
                )
            }
        };
        let (ox, ax, jx, px, dx, sx) = axis(st.gx, dx);
        let (oy, ay, jy, py, dy, sy) = axis(st.gy, dy);
        Some(Walker32 {
            c: st.col0 as f32,
            r: st.row0 as f32,
            t: 0.0,
            max: (max_m / grid.resolution_m()) as f32,
            ox,
            ax,
            oy,
            ay,
            jx,
            jy,
            px,
            py,
            dx,
            dy,
            sx,
            sy,
        })
    }
}

/// The f32 walkers of `rays` that start in the grid, with their indices,
/// into `walkers` (a start shared by consecutive rays computed once).
fn set_up32(world: &World, rays: &[RaySpec], walkers: &mut Vec<(Walker32, usize)>) {
    walkers.clear();
    let mut key = None;
    let mut start = None;
    for (i, s) in rays.iter().enumerate() {
        let k = (s.x.to_bits(), s.y.to_bits());
        if key != Some(k) {
            key = Some(k);
            start = Start32::of(world, s.x, s.y);
        }
        if let Some(w) = start.and_then(|st| Walker32::from_start(world, &st, s.dir, s.max_m)) {
            walkers.push((w, i));
        }
    }
}

/// The smaller of a and b, MINPS's rule.
#[inline(always)]
fn fmin32(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The larger of a and b, MAXPS's rule.
#[inline(always)]
fn fmax32(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// The largest f32 x with `x as f64 <= b` (NaN for NaN), so that a stop
/// test on an f32 extent in f32 is exactly [`StopBand::stops`]'s in f64.
fn at_most32(b: f64) -> f32 {
    let x = b as f32;
    if f64::from(x) > b {
        x.next_down()
    } else {
        x
    }
}

/// The smallest f32 x with `x as f64 >= b` (NaN for NaN).
fn at_least32(b: f64) -> f32 {
    let x = b as f32;
    if f64::from(x) < b {
        x.next_up()
    } else {
        x
    }
}

/// The lanes of the f32 walk, one array per quantity (as [`Walker32`]'s
/// fields): eight lanes, one 256-bit vector each.
#[derive(Clone, Copy)]
struct Lanes32 {
    c: [f32; LANES32],
    r: [f32; LANES32],
    t: [f32; LANES32],
    max: [f32; LANES32],
    ox: [f32; LANES32],
    ax: [f32; LANES32],
    oy: [f32; LANES32],
    ay: [f32; LANES32],
    jx: [f32; LANES32],
    jy: [f32; LANES32],
    px: [f32; LANES32],
    py: [f32; LANES32],
    dx: [f32; LANES32],
    dy: [f32; LANES32],
    sx: [f32; LANES32],
    sy: [f32; LANES32],
}

impl Lanes32 {
    /// Lane j takes the ray `w` where it stands.
    #[inline(always)]
    fn set(&mut self, j: usize, w: &Walker32) {
        if j < LANES32 {
            self.c[j] = w.c;
            self.r[j] = w.r;
            self.t[j] = w.t;
            self.max[j] = w.max;
            self.ox[j] = w.ox;
            self.ax[j] = w.ax;
            self.oy[j] = w.oy;
            self.ay[j] = w.ay;
            self.jx[j] = w.jx;
            self.jy[j] = w.jy;
            self.px[j] = w.px;
            self.py[j] = w.py;
            self.dx[j] = w.dx;
            self.dy[j] = w.dy;
            self.sx[j] = w.sx;
            self.sy[j] = w.sy;
        }
    }

    /// Lane j's ray where it stands, to finish it alone.
    fn get(&self, j: usize) -> Walker32 {
        let j = j.min(LANES32 - 1);
        Walker32 {
            c: self.c[j],
            r: self.r[j],
            t: self.t[j],
            max: self.max[j],
            ox: self.ox[j],
            ax: self.ax[j],
            oy: self.oy[j],
            ay: self.ay[j],
            jx: self.jx[j],
            jy: self.jy[j],
            px: self.px[j],
            py: self.py[j],
            dx: self.dx[j],
            dy: self.dy[j],
            sx: self.sx[j],
            sy: self.sy[j],
        }
    }
}

/// [`walk_hits_many_band`] with the lane arithmetic in f32, eight lanes
/// per AVX2 vector (`step_band32_avx2`), for grids of at most
/// [`MAX_SIDE32_CELLS`] a side (larger ones: the f64 walk). The crossings
/// are those of the f64 walk to f32 rounding: distances within ~1e-5
/// cells, the same cells except where a ray passes within about
/// 1e-4 cells of a cell corner (tested). Without AVX2 the rays are
/// walked one at a time by the same f32 step (the same crossings, tested).
pub fn walk_hits_many_band32(world: &World, rays: &[RaySpec], band: StopBand, out: &mut RayHits) {
    let g = Cells::of(world);
    let fits = world.width() <= MAX_SIDE32_CELLS
        && world.height() <= MAX_SIDE32_CELLS
        && !g.clear.is_empty()
        && !g.ext.is_empty();
    if !fits {
        return walk_hits_many_band(world, rays, band, out);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { walk_many32_avx2(world, rays, band, out) };
            return;
        }
    }
    walk_many32::<false>(world, rays, band, out)
}

/// [`walk_many32`] compiled for AVX2, lanes in lockstep.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn walk_many32_avx2(world: &World, rays: &[RaySpec], band: StopBand, out: &mut RayHits) {
    walk_many32::<true>(world, rays, band, out)
}

/// The f32 walk's body ([`walk_many`]'s, with [`Walker32`]): with `LOCK`
/// (AVX2 only) eight lanes in lockstep by `step_band32_avx2`, the last
/// rays one at a time; without, every ray one at a time.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn walk_many32<const LOCK: bool>(
    world: &World,
    rays: &[RaySpec],
    band: StopBand,
    out: &mut RayHits,
) {
    let g = Cells::of(world);
    out.spans.clear();
    out.spans.resize(rays.len(), (0, 0, 0));
    let room = world.width() + world.height() + 4;
    let mut walkers = std::mem::take(&mut out.walkers32);
    set_up32(world, rays, &mut walkers);
    let mut queue = walkers.iter();
    let mut ids = [usize::MAX; LANES32];
    let mut lo = LaneOut {
        ptr: [std::ptr::null_mut(); LANES32],
        len: [0; LANES32],
        base: [0; LANES32],
        n: [0; LANES32],
    };
    let parked = Walker32::start(&PARKED);
    let mut l = Lanes32 {
        c: [0.0; LANES32],
        r: [0.0; LANES32],
        t: [0.0; LANES32],
        max: [0.0; LANES32],
        ox: [0.0; LANES32],
        ax: [0.0; LANES32],
        oy: [0.0; LANES32],
        ay: [0.0; LANES32],
        jx: [0.0; LANES32],
        jy: [0.0; LANES32],
        px: [0.0; LANES32],
        py: [0.0; LANES32],
        dx: [0.0; LANES32],
        dy: [0.0; LANES32],
        sx: [0.0; LANES32],
        sy: [0.0; LANES32],
    };
    let mut live = 0;
    if LOCK {
        for j in 0..LANES32 {
            let (w, id) = queue.next().copied().unwrap_or((parked, usize::MAX));
            l.set(j, &w);
            ids[j] = id;
            live += (id != usize::MAX) as usize;
            out.room(j, 0, room);
            lo.refresh(out, j);
        }
    }
    // The band's limits in f32, the stop test exactly StopBand::stops's.
    let lim = (at_most32(band.bottom_m), at_least32(band.top_m));
    #[cfg(target_arch = "x86_64")]
    while LOCK && live == LANES32 {
        // The step is called, not inlined (through a pointer the compiler
        // cannot follow; `#[inline(never)]` was not honoured): inlined, the
        // lanes' 14 vectors were hoisted out of the steps between refills,
        // spilled, and copied back and forth at every refill (≈ 1/4 of the
        // walk).
        let step: unsafe fn(&mut Lanes32, &Cells, (f32, f32), &mut LaneOut<LANES32>) -> u32 =
            step_band32_avx2;
        let step = std::hint::black_box(step);
        // SAFETY: LOCK is set only by the AVX2 caller; the world's cell
        // arrays are not empty and w·h < 2²⁰ (walk_hits_many_band32).
        let ended = unsafe { step(&mut l, &g, lim, &mut lo) };
        // The lanes that ended, lowest first (a bit scan, not a test of
        // each lane: which lanes end is random).
        let mut ended = ended;
        while ended != 0 {
            let j = ended.trailing_zeros() as usize;
            ended &= ended - 1;
            out.finish(j, lo.base[j], lo.n[j], ids[j]);
            lo.base[j] += lo.n[j];
            lo.n[j] = 0;
            match queue.next() {
                Some((w, id)) => {
                    l.set(j, w);
                    ids[j] = *id;
                    out.room(j, lo.base[j], room);
                    lo.refresh(out, j);
                }
                None => {
                    ids[j] = usize::MAX;
                    live -= 1;
                }
            }
        }
    }
    let mut alone = |j: usize, mut wk: Walker32, id: usize, b: usize, mut k: usize| {
        out.room(j, b, room);
        loop {
            let (c, e, go) = wk.step(&g);
            let hit = !e.is_empty();
            if hit {
                if let Some(slot) = out.lane[j].get_mut(b + k) {
                    *slot = (c, e);
                    k += 1;
                }
            }
            if !go || (hit && band.stops(&e)) {
                break;
            }
        }
        out.finish(j, b, k, id);
        b + k
    };
    let mut base = lo.base;
    for j in 0..LANES32 {
        if ids[j] != usize::MAX {
            base[j] = alone(j, l.get(j), ids[j], base[j], lo.n[j]);
        }
    }
    for &(w, id) in queue {
        base[0] = alone(0, w, id, base[0], 0);
    }
    out.walkers32 = walkers;
}

/// One lockstep step of the eight lanes of the f32 walk, as
/// [`Walker32::step`] (the same operations in the same order), stopping at
/// crossings within the band limits `(bottom, top)` (f32, see
/// [`at_most32`]). Returns the lanes whose rays end (bit j: lane j).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn step_band32_avx2(
    l: &mut Lanes32,
    g: &Cells,
    (blo, bhi): (f32, f32),
    lo: &mut LaneOut<LANES32>,
) -> u32 {
    use std::arch::x86_64::*;
    const FLOOR: i32 = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC;
    // Two extents as one 8-byte load: their fields' places.
    const _: () = assert!(std::mem::size_of::<Extent>() == 8);
    const BOTTOM_FIRST: bool = std::mem::offset_of!(Extent, bottom_m) == 0;
    let n_cells = g.clear.len().min(g.ext.len());
    let last = _mm256_set1_epi32(n_cells.saturating_sub(1).min(i32::MAX as usize) as i32);
    let ld = |a: &[f32; LANES32]| -> __m256 {
        // SAFETY: a is eight f32s (unaligned load).
        unsafe { _mm256_loadu_ps(a.as_ptr()) }
    };
    let st = |a: &mut [f32; LANES32], v: __m256| {
        // SAFETY: a is eight f32s (unaligned store).
        unsafe { _mm256_storeu_ps(a.as_mut_ptr(), v) }
    };
    let (wv, hv, zero) = (
        _mm256_set1_ps(g.w as f32),
        _mm256_set1_ps(g.h as f32),
        _mm256_setzero_ps(),
    );
    let (c, r, t0) = (ld(&l.c), ld(&l.r), ld(&l.t));
    // The cells' indices r·w + c (exact: w·h < 2²⁴), clamped to the cells
    // there are (a no-op: every lane's cell is in the grid).
    let idx = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(r, wv), c));
    let idx = _mm256_min_epi32(_mm256_max_epi32(idx, _mm256_setzero_si256()), last);
    let (ia, ib) = (
        _mm256_castsi256_si128(idx),
        _mm256_extracti128_si256::<1>(idx),
    );
    let ii = [
        _mm_cvtsi128_si32(ia) as usize,
        _mm_extract_epi32::<1>(ia) as usize,
        _mm_extract_epi32::<2>(ia) as usize,
        _mm_extract_epi32::<3>(ia) as usize,
        _mm_cvtsi128_si32(ib) as usize,
        _mm_extract_epi32::<1>(ib) as usize,
        _mm_extract_epi32::<2>(ib) as usize,
        _mm_extract_epi32::<3>(ib) as usize,
    ];
    // SAFETY: 0 ≤ ii[q] ≤ last < the lengths of both cell arrays.
    let kq =
        |q: usize| unsafe { *JUMP_CELLS32.get_unchecked(*g.clear.get_unchecked(ii[q]) as usize) };
    let k = _mm256_setr_ps(kq(0), kq(1), kq(2), kq(3), kq(4), kq(5), kq(6), kq(7));
    let tx = _mm256_add_ps(
        _mm256_mul_ps(_mm256_sub_ps(c, ld(&l.ox)), ld(&l.ax)),
        _mm256_mul_ps(k, ld(&l.jx)),
    );
    let ty = _mm256_add_ps(
        _mm256_mul_ps(_mm256_sub_ps(r, ld(&l.oy)), ld(&l.ay)),
        _mm256_mul_ps(k, ld(&l.jy)),
    );
    let te = _mm256_min_ps(tx, ty);
    // The next cell: the square's neighbour along the exit face's axis,
    // the clamped floor of the exit point along the other.
    let kp = _mm256_add_ps(k, _mm256_set1_ps(1.0));
    let fx = _mm256_round_ps::<FLOOR>(_mm256_add_ps(ld(&l.px), _mm256_mul_ps(te, ld(&l.dx))));
    let fy = _mm256_round_ps::<FLOOR>(_mm256_add_ps(ld(&l.py), _mm256_mul_ps(te, ld(&l.dy))));
    let cx = _mm256_min_ps(_mm256_max_ps(fx, _mm256_sub_ps(c, k)), _mm256_add_ps(c, k));
    let ry = _mm256_min_ps(_mm256_max_ps(fy, _mm256_sub_ps(r, k)), _mm256_add_ps(r, k));
    let x_exits = _mm256_cmp_ps::<_CMP_LT_OQ>(tx, ty);
    let cn = _mm256_blendv_ps(cx, _mm256_add_ps(c, _mm256_mul_ps(ld(&l.sx), kp)), x_exits);
    let rn = _mm256_blendv_ps(_mm256_add_ps(r, _mm256_mul_ps(ld(&l.sy), kp)), ry, x_exits);
    let to = _mm256_max_ps(te, t0);
    let max = ld(&l.max);
    st(&mut l.c, cn);
    st(&mut l.r, rn);
    st(&mut l.t, to);
    let inside = _mm256_and_ps(
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(cn, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(cn, wv),
        ),
        _mm256_and_ps(
            _mm256_cmp_ps::<_CMP_GE_OQ>(rn, zero),
            _mm256_cmp_ps::<_CMP_LT_OQ>(rn, hv),
        ),
    );
    let moved = _mm256_or_ps(
        _mm256_cmp_ps::<_CMP_NEQ_UQ>(cn, c),
        _mm256_cmp_ps::<_CMP_NEQ_UQ>(rn, r),
    );
    let go = _mm256_and_ps(
        inside,
        _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(to, max), moved),
    );
    // The extents, two per 8-byte load: lanes (0 1 | 4 5) and (2 3 | 6 7),
    // then their first and second fields in lane order.
    let ep = g.ext.as_ptr() as *const f64;
    // SAFETY: ii[q] ≤ last < the extents there are; 8-byte extents.
    let pair = |a: usize, b: usize| unsafe {
        _mm_castpd_ps(_mm_loadh_pd(_mm_load_sd(ep.add(ii[a])), ep.add(ii[b])))
    };
    let v = _mm256_set_m128(pair(4, 5), pair(0, 1));
    let w = _mm256_set_m128(pair(6, 7), pair(2, 3));
    let (first, second) = (
        _mm256_shuffle_ps::<0x88>(v, w),
        _mm256_shuffle_ps::<0xDD>(v, w),
    );
    let (bot, top) = if BOTTOM_FIRST {
        (first, second)
    } else {
        (second, first)
    };
    let hit = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NLE_UQ>(top, bot)) as u32;
    let stop = _mm256_movemask_ps(_mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LE_OQ>(bot, _mm256_set1_ps(blo)),
        _mm256_cmp_ps::<_CMP_GE_OQ>(top, _mm256_set1_ps(bhi)),
    )) as u32;
    let go = _mm256_movemask_ps(go) as u32;
    let ended = (!go | (hit & stop)) & 0xff;
    // The crossings: from the entry cell, entry and exit distances in f64.
    let res = _mm256_set1_pd(g.res);
    let ex32 = _mm256_min_ps(to, max);
    let mut en = [0.0f64; LANES32];
    let mut ex = [0.0f64; LANES32];
    let mut ci = [0i32; LANES32];
    let mut ri = [0i32; LANES32];
    // SAFETY: eight-value arrays (unaligned stores).
    unsafe {
        let lo4 = |v: __m256| _mm256_cvtps_pd(_mm256_castps256_ps128(v));
        let hi4 = |v: __m256| _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(v));
        _mm256_storeu_pd(en.as_mut_ptr(), _mm256_mul_pd(lo4(t0), res));
        _mm256_storeu_pd(en.as_mut_ptr().add(4), _mm256_mul_pd(hi4(t0), res));
        _mm256_storeu_pd(ex.as_mut_ptr(), _mm256_mul_pd(lo4(ex32), res));
        _mm256_storeu_pd(ex.as_mut_ptr().add(4), _mm256_mul_pd(hi4(ex32), res));
        _mm256_storeu_si256(ci.as_mut_ptr() as *mut __m256i, _mm256_cvttps_epi32(c));
        _mm256_storeu_si256(ri.as_mut_ptr() as *mut __m256i, _mm256_cvttps_epi32(r));
    }
    for q in 0..LANES32 {
        // SAFETY: as for kq.
        let e = unsafe { *g.ext.get_unchecked(ii[q]) };
        let slot = (
            CellCrossing {
                col: ci[q] as i64,
                row: ri[q] as i64,
                enter_m: en[q],
                exit_m: ex[q],
            },
            e,
        );
        lo.put(q, slot, (hit >> q) & 1 == 1);
    }
    ended
}

/// Distance to the first cell whose obstacle contains `height_m`, or `None`
/// within `max_m`.
pub fn cast_at_height(
    world: &World,
    x: f64,
    y: f64,
    angle_rad: f64,
    height_m: f64,
    max_m: f64,
) -> Option<f64> {
    let w = world.width();
    let ext = world.extents();
    walk(world, x, y, angle_rad, max_m, |c| {
        if ext[c.row as usize * w + c.col as usize].contains_height(height_m) {
            ControlFlow::Break(c.enter_m)
        } else {
            ControlFlow::Continue(())
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Extent;
    use sweeper_map::{CellState, OccupancyGrid, Pose2};

    fn boxed() -> World {
        let g =
            OccupancyGrid::new(40, 40, 0.1, Pose2::new(-2.0, -2.0, 0.0), CellState::Free).unwrap();
        let mut e = vec![Extent::EMPTY; 1600];
        for i in 0..40 {
            e[i] = Extent::WALL;
            e[39 * 40 + i] = Extent::WALL;
            e[i * 40] = Extent::WALL;
            e[i * 40 + 39] = Extent::WALL;
        }
        World::from_extents(g, e, None).unwrap()
    }

    #[test]
    fn hits_walls_at_their_faces() {
        let w = boxed();
        // Inner faces at ±1.9 m.
        let r = cast_at_height(&w, 0.0, 0.0, 0.0, 0.3, 10.0).unwrap();
        assert!((r - 1.9).abs() < 1e-9, "{r}");
        let r = cast_at_height(&w, 0.0, 0.0, std::f64::consts::PI, 0.3, 10.0).unwrap();
        assert!((r - 1.9).abs() < 1e-9, "{r}");
        let r = cast_at_height(&w, 0.0, 0.0, std::f64::consts::FRAC_PI_4, 0.3, 10.0).unwrap();
        assert!((r - 1.9 * 2f64.sqrt()).abs() < 1e-9, "{r}");
        assert!(cast_at_height(&w, 0.0, 0.0, 0.0, 0.3, 1.0).is_none());
    }

    #[test]
    fn jumping_walk_crosses_the_same_solids() {
        // Stretches of consecutive cells with one non-empty extent, as
        // (extent, enter, exit): cell by cell and with jumps.
        fn solids(world: &World, cells: &[CellCrossing]) -> Vec<(crate::world::Extent, f64, f64)> {
            let mut out: Vec<(crate::world::Extent, f64, f64)> = Vec::new();
            for c in cells {
                let e = world.extent(c.col, c.row).unwrap();
                match out.last_mut() {
                    Some(last) if last.0 == e && (last.2 - c.enter_m).abs() < 1e-9 => {
                        last.2 = c.exit_m
                    }
                    _ => out.push((e, c.enter_m, c.exit_m)),
                }
            }
            out
        }
        let world = crate::worlds::builtin("conference_room").unwrap();
        let mut compared = 0;
        for i in 0..2000 {
            let (x, y) = (0.5 + (i % 37) as f64 * 0.26, 2.1 + (i % 29) as f64 * 0.27);
            let a = i as f64 * 0.7311;
            let mut all = Vec::new();
            walk(&world, x, y, a, 8.0, |c| {
                if !world.extent(c.col, c.row).unwrap().is_empty() {
                    all.push(c);
                }
                ControlFlow::<()>::Continue(())
            });
            let mut hits = Vec::new();
            walk_hits(&world, x, y, a, 8.0, |c| {
                hits.push(c);
                ControlFlow::<()>::Continue(())
            });
            let (sa, sh) = (solids(&world, &all), solids(&world, &hits));
            // A jump may land exactly on a corner and skip a corner-touching
            // cell; otherwise the solids agree to rounding.
            if sa.len() != sh.len() {
                assert!(
                    sa.len().abs_diff(sh.len()) <= 1,
                    "ray {i}: {sa:?} vs {sh:?}"
                );
                continue;
            }
            for (p, q) in sa.iter().zip(&sh) {
                assert_eq!(p.0, q.0, "ray {i}");
                assert!(
                    (p.1 - q.1).abs() < 1e-9 && (p.2 - q.2).abs() < 1e-9,
                    "ray {i}: {p:?} vs {q:?}"
                );
            }
            compared += sh.len();
        }
        assert!(compared > 3_000, "{compared}");
    }

    /// The rays of the lane tests: from a lattice of starts in and around
    /// the conference room (some outside the grid), of lengths 0.2–11 m.
    fn specs(n: usize) -> Vec<RaySpec> {
        (0..n)
            .map(|i| {
                let a = i as f64 * 0.7311;
                RaySpec {
                    x: -0.3 + (i % 41) as f64 * 0.27,
                    y: 1.9 + (i % 31) as f64 * 0.28,
                    dir: (a.cos(), a.sin()),
                    max_m: 0.2 + (i % 13) as f64 * 0.9,
                }
            })
            .collect()
    }

    /// One ray by [`Walker::step`] alone, stopping as [`walk_hits_many`].
    fn one_by_one(
        world: &World,
        s: &RaySpec,
        stop: impl Fn(&Extent) -> bool,
    ) -> Vec<(CellCrossing, Extent)> {
        let mut want = Vec::new();
        let Some(ray) = Ray::with_dir(world, s.x, s.y, s.dir, s.max_m) else {
            return want;
        };
        let mut wk = Walker::start(&ray);
        loop {
            let (c, e, more) = wk.step(&Cells::of(world));
            if !e.is_empty() {
                want.push((c, e));
                if stop(&e) {
                    break;
                }
            }
            if !more {
                break;
            }
        }
        want
    }

    #[test]
    fn lanes_walk_exactly_as_single_rays() {
        let world = crate::worlds::builtin("conference_room").unwrap();
        let wall = |e: &Extent| e.top_m == f32::INFINITY;
        let mut out = RayHits::default();
        // Ray counts below, at and above the lane count, and many (lanes
        // refilled in every order); stopping at walls or never.
        for n in [0, 1, 3, LANES, LANES + 1, 2 * LANES + 3, 2000] {
            let specs = specs(n);
            for stop_at_walls in [true, false] {
                let stop = |e: &Extent| stop_at_walls && wall(e);
                walk_hits_many(&world, &specs, stop, &mut out);
                assert_eq!(out.len(), n);
                let mut outside = 0;
                for (j, s) in specs.iter().enumerate() {
                    let want = one_by_one(&world, s, stop);
                    assert_eq!(out.ray(j), &want[..], "ray {j} of {n}");
                    outside += (world.grid().world_to_cell(s.x, s.y).is_none()) as usize;
                    for (c, e) in out.ray(j) {
                        assert_eq!(world.extent(c.col, c.row), Some(*e));
                    }
                }
                if n == 2000 {
                    assert!(outside > 50, "{outside} rays start outside");
                    let crossings: usize = (0..n).map(|j| out.ray(j).len()).sum();
                    assert!(crossings > 2000, "{crossings}");
                }
            }
        }
        // walk_hits visits the same crossings without a stop.
        for (i, s) in specs(500).iter().enumerate() {
            let a = s.dir.1.atan2(s.dir.0);
            let mut cells = Vec::new();
            walk_hits(&world, s.x, s.y, a, s.max_m, |c| {
                cells.push(c);
                ControlFlow::<()>::Continue(())
            });
            let want = one_by_one(&world, s, |_| false);
            assert_eq!(want.len(), cells.len(), "ray {i}");
            for ((c, _), d) in want.iter().zip(&cells) {
                assert_eq!((c.col, c.row), (d.col, d.row), "ray {i}");
                assert!((c.enter_m - d.enter_m).abs() < 1e-9 && (c.exit_m - d.exit_m).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn band_walk_is_the_walk_with_the_band_stop() {
        // The vector band step (AVX2 here when the CPU has it) gives
        // exactly the crossings of the one-ray step with the same stop.
        let world = crate::worlds::builtin("conference_room").unwrap();
        let mut out = RayHits::default();
        let bands = [
            // The Kinect's full-image stop: walls only.
            StopBand {
                bottom_m: 0.0,
                top_m: 2.6,
            },
            // The lidar's at 0.3 m: legs, chairs and walls.
            StopBand {
                bottom_m: 0.3,
                top_m: 0.3,
            },
            // Never.
            StopBand {
                bottom_m: -1.0,
                top_m: f64::INFINITY,
            },
        ];
        let mut stopped = [0usize; 3];
        for (b, band) in bands.iter().enumerate() {
            for n in [0, 1, 3, LANES, LANES + 1, 2 * LANES + 3, 2000] {
                let specs = specs(n);
                walk_hits_many_band(&world, &specs, *band, &mut out);
                assert_eq!(out.len(), n);
                // The portable lanes, as on a CPU without AVX2.
                let mut portable = RayHits::default();
                walk_many::<false>(&world, &specs, |e| band.stops(e), None, &mut portable);
                for (j, s) in specs.iter().enumerate() {
                    let want = one_by_one(&world, s, |e| band.stops(e));
                    assert_eq!(out.ray(j), &want[..], "band {b}, ray {j} of {n}");
                    assert_eq!(portable.ray(j), &want[..], "band {b}, ray {j} of {n}");
                    let last = out.ray(j).last();
                    stopped[b] += last.is_some_and(|(_, e)| band.stops(e)) as usize;
                }
            }
        }
        assert!(stopped[0] > 500 && stopped[1] > stopped[0], "{stopped:?}");
        assert_eq!(stopped[2], 0);
    }

    /// One ray by [`Walker32::step`] alone, stopping at `band`.
    fn one_by_one32(world: &World, s: &RaySpec, band: StopBand) -> Vec<(CellCrossing, Extent)> {
        let mut want = Vec::new();
        let Some(ray) = Ray::with_dir(world, s.x, s.y, s.dir, s.max_m) else {
            return want;
        };
        let mut wk = Walker32::start(&ray);
        loop {
            let (c, e, more) = wk.step(&Cells::of(world));
            if !e.is_empty() {
                want.push((c, e));
                if band.stops(&e) {
                    break;
                }
            }
            if !more {
                break;
            }
        }
        want
    }

    #[test]
    fn f32_lanes_walk_exactly_as_f32_single_rays() {
        // The f32 lanes (AVX2 here when the CPU has it) and the portable
        // f32 walk give exactly the one-ray f32 step's crossings.
        let world = crate::worlds::builtin("conference_room").unwrap();
        let bands = [
            StopBand {
                bottom_m: 0.0,
                top_m: 2.6,
            },
            StopBand {
                bottom_m: 0.3,
                top_m: 0.3,
            },
            StopBand {
                bottom_m: -1.0,
                top_m: f64::INFINITY,
            },
        ];
        let (mut out, mut portable) = (RayHits::default(), RayHits::default());
        let mut stopped = [0usize; 3];
        let mut crossings = 0;
        for (b, band) in bands.iter().enumerate() {
            for n in [0, 1, 3, LANES, LANES + 1, 2 * LANES + 3, 2000] {
                let specs = specs(n);
                walk_hits_many_band32(&world, &specs, *band, &mut out);
                walk_many32::<false>(&world, &specs, *band, &mut portable);
                assert_eq!((out.len(), portable.len()), (n, n));
                for (j, s) in specs.iter().enumerate() {
                    let want = one_by_one32(&world, s, *band);
                    assert_eq!(out.ray(j), &want[..], "band {b}, ray {j} of {n}");
                    assert_eq!(portable.ray(j), &want[..], "band {b}, ray {j} of {n}");
                    for (c, e) in out.ray(j) {
                        assert_eq!(world.extent(c.col, c.row), Some(*e));
                    }
                    crossings += want.len();
                    stopped[b] += want.last().is_some_and(|(_, e)| band.stops(e)) as usize;
                }
            }
        }
        assert!(stopped[0] > 500 && stopped[1] > stopped[0], "{stopped:?}");
        assert_eq!(stopped[2], 0);
        assert!(crossings > 10_000, "{crossings}");
    }

    #[test]
    fn f32_set_up_is_the_ray_set_up() {
        // The shared-start set-up gives Walker32::start(&Ray::with_dir(..))
        // bit for bit, rays from one point or many, in a rotated grid too.
        let room = crate::worlds::builtin("conference_room").unwrap();
        let g = room.grid();
        let turned = World::from_extents(
            OccupancyGrid::new(
                g.width(),
                g.height(),
                0.05,
                Pose2::new(0.3, -0.2, 0.7),
                CellState::Free,
            )
            .unwrap(),
            room.extents().to_vec(),
            None,
        )
        .unwrap();
        let bits = |w: &Walker32| {
            [
                w.c, w.r, w.t, w.max, w.ox, w.ax, w.oy, w.ay, w.jx, w.jy, w.px, w.py, w.dx, w.dy,
                w.sx, w.sy,
            ]
            .map(f32::to_bits)
        };
        for world in [&room, &turned] {
            let mut rays = specs(3000);
            // Runs of rays from one point, some along the axes.
            for (i, r) in rays.iter_mut().enumerate().skip(1000) {
                (r.x, r.y) = (1.3 + (i / 100) as f64 * 0.41, 2.2 + (i / 100) as f64 * 0.13);
                if i % 7 == 0 {
                    r.dir = [(1.0, 0.0), (0.0, -1.0), (-1.0, 0.0), (0.0, 1e-30)][i % 4];
                }
            }
            let mut got = Vec::new();
            set_up32(world, &rays, &mut got);
            let want: Vec<(Walker32, usize)> = rays
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    Ray::with_dir(world, s.x, s.y, s.dir, s.max_m).map(|r| (Walker32::start(&r), i))
                })
                .collect();
            assert_eq!(got.len(), want.len());
            assert!(want.len() > 500, "{}", want.len());
            for ((a, i), (b, j)) in got.iter().zip(&want) {
                assert_eq!((i, bits(a)), (j, bits(b)));
            }
        }
    }

    #[test]
    fn f32_band_limits_test_as_the_f64_band() {
        // x ≤ at_most32(b) exactly when x as f64 ≤ b, and likewise above.
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            bits
        };
        let specials = [
            0.0,
            -0.0,
            1e-6,
            2.6,
            0.3,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
        ];
        for i in 0..200_000 {
            let b = match i % 3 {
                0 => specials[(next() % specials.len() as u64) as usize],
                1 => (next() % 4_000_000) as f64 * 1e-6 - 1.0,
                _ => f64::from_bits(next()),
            };
            let x = match i % 2 {
                0 => b as f32,
                _ => f32::from_bits(next() as u32),
            };
            let x = if i % 5 == 0 {
                x.next_up()
            } else if i % 7 == 0 {
                x.next_down()
            } else {
                x
            };
            assert_eq!(x <= at_most32(b), f64::from(x) <= b, "{x} {b}");
            assert_eq!(x >= at_least32(b), f64::from(x) >= b, "{x} {b}");
        }
    }

    /// The jumping walk as it was before the branch-free step (a jump to the
    /// floor of the exit point, a cell step by Amanatides & Woo's running
    /// exit distances), kept to check the new walk against.
    fn previous_walk(world: &World, s: &RaySpec) -> Vec<(CellCrossing, Extent)> {
        let mut out = Vec::new();
        let Some(ray) = Ray::with_dir(world, s.x, s.y, s.dir, s.max_m) else {
            return out;
        };
        let (clear, ext) = (world.clearance(), world.extents());
        let Ray {
            res,
            gx,
            gy,
            dx,
            dy,
            w,
            h,
            max_cells,
            step_c,
            step_r,
            t_dx,
            t_dy,
            ..
        } = ray;
        let (mut col, mut row, mut t) = (ray.col0, ray.row0, 0.0);
        let mut t_max_x = ray.exit_x(col as f64);
        let mut t_max_y = ray.exit_y(row as f64);
        loop {
            let i = (row * w + col) as usize;
            let (r, e) = (clear[i], ext[i]);
            let t_out = if r >= 2 {
                let k = (r - 1) as f64;
                let tx = ray.exit_x(col as f64 + k * step_c as f64);
                let ty = ray.exit_y(row as f64 + k * step_r as f64);
                tx.min(ty)
            } else {
                t_max_x.min(t_max_y)
            };
            if !e.is_empty() {
                let c = CellCrossing {
                    col,
                    row,
                    enter_m: t * res,
                    exit_m: t_out.min(max_cells) * res,
                };
                out.push((c, e));
            }
            if t_out >= max_cells {
                return out;
            }
            if r >= 2 {
                col = floor_i64(gx + t_out * dx);
                row = floor_i64(gy + t_out * dy);
                if col < 0 || row < 0 || col >= w || row >= h {
                    return out;
                }
                t_max_x = ray.exit_x(col as f64).max(t_out);
                t_max_y = ray.exit_y(row as f64).max(t_out);
            } else if t_max_x < t_max_y {
                col += step_c;
                t_max_x += t_dx;
            } else {
                row += step_r;
                t_max_y += t_dy;
            }
            t = t_out;
            if col < 0 || row < 0 || col >= w || row >= h {
                return out;
            }
        }
    }

    /// Runs of consecutive crossings with one extent that join up (as the
    /// Kinect merges them into solids): (extent, enter, exit).
    fn runs(cells: &[(CellCrossing, Extent)]) -> Vec<(Extent, f64, f64)> {
        let mut out: Vec<(Extent, f64, f64)> = Vec::new();
        for (c, e) in cells {
            match out.last_mut() {
                Some(last) if last.0 == *e && (last.2 - c.enter_m).abs() <= 1e-9 => {
                    last.2 = c.exit_m
                }
                _ => out.push((*e, c.enter_m, c.exit_m)),
            }
        }
        out
    }

    #[test]
    fn branch_free_walk_crosses_as_the_previous_walk() {
        // The previous walk landed a jump on the floor of the exit point,
        // which, where the ray leaves downwards or leftwards, is the cell on
        // either side of the face as rounding falls (the one left is still
        // in the square: the same extent): the two walks split a solid into
        // crossings differently, so the solids are compared.
        let world = crate::worlds::builtin("conference_room").unwrap();
        let specs = specs(20_000);
        let mut out = RayHits::default();
        walk_hits_many(&world, &specs, |_| false, &mut out);
        let (mut same, mut compared) = (0, 0);
        for (j, s) in specs.iter().enumerate() {
            let (got, want) = (runs(out.ray(j)), runs(&previous_walk(&world, s)));
            compared += got.len();
            if got.len() == want.len()
                && got.iter().zip(&want).all(|(p, q)| {
                    p.0 == q.0 && (p.1 - q.1).abs() < 1e-9 && (p.2 - q.2).abs() < 1e-9
                })
            {
                same += 1;
            } else {
                eprintln!("ray {j}: {got:?}\n  vs {want:?}");
            }
        }
        assert!(compared > 20_000, "{compared}");
        assert_eq!(same, specs.len());
    }
}
