//! The simulated Kinect v1: a depth image rendered from the 2D world
//! extruded to its obstacles' heights, then turned into a scan by the same
//! [`DepthToScan`] the robot runs.
//!
//! # Rendering
//! The camera looks horizontally (no pitch, as depthimage_to_laserscan
//! assumes). All pixels of image column u lie in one vertical plane, so one
//! 2D ray per column finds everything the column can see (row v's ray is at
//! height h − z·(v − cy)/fy at depth z). The ray jumps across empty space
//! ([`crate::raycast::walk_hits_many_band32`]); each run of crossed cells with one extent is a solid
//! whose face (at the depth where the ray enters it), top and underside
//! claim intervals of still-unfilled rows, found from the rows' slopes and
//! settled exactly at their ends. A column is thus a handful of runs: a face
//! (one depth for all its rows), a horizontal surface (floor, top,
//! underside: depth (h − height)·fy/(v − cy), which depends only on the row),
//! or nothing (no data). The walk stops when every row is claimed or has met
//! the floor. Depth is along the optical axis (z), as a depth image stores it.
//!
//! # Filling the image
//! Every column's runs are found first (one ray per column); each run becomes
//! a start event at its first row and an end event after its last. The image
//! is then written row by row, in memory order, from per-column state that
//! only the events change. A face's range is checked once per run, a
//! surface's rows in range are found by bisection (its depth is monotone
//! along the run).
//!
//! # The image: millimetres or metres
//! With the millimetre rounding and no disparity steps (the `low`, `kobuki`
//! and `high` presets) the image is 16-bit millimetres, 0 = no data (ROS
//! 16UC1, what the Kinect's OpenNI driver publishes), drawn by the integer
//! kernel ([`crate::depth_sampler::mm`]): per column the face's depth and σ
//! as three 16-bit numbers, set once per run, or the index of the
//! horizontal surface seen, whose numbers each row looks up (they depend
//! only on the row). The scan comes from it through sweeper-sense's
//! `DepthToScan::convert_mm_into`, as depthimage_to_laserscan converts a
//! 16UC1 image. Otherwise (no noise, noise kept in metres) the image is f32
//! metres: per column the depth of the run covering it is a + b·t with
//! t = 1/slope of the row (a face: a = z, b = 0; a horizontal surface:
//! a = 0, b = h − height; nothing, or a depth outside the camera's range:
//! NaN, no data), one fused multiply-add per pixel. With the disparity
//! steps the f32 kernel's rows are rounded into the millimetre image.
//! [`Kinect::image`] says which one the last frame has.
//!
//! # Noise
//! Nguyen et al. 2012's σ(z) = 0.0012 + 0.0019(z − 0.4)² m, millimetres,
//! missing returns, and optionally the Kinect's disparity steps, per pixel
//! with a near-normal deviate from four table terms of random nibbles (see
//! [`crate::depth_sampler`]). Random numbers come from counter-mode AES
//! rounds keyed per (seed, frame, row), so a pixel's noise does not depend on
//! which other pixels were rendered.

//! # Rows rendered
//! [`KinectRender::ScanRows`] (the default) renders only the rows the scan
//! conversion reads and leaves the rest as no data; [`KinectRender::Full`]
//! renders the whole 640×480 image. The scan is bit-identical either way
//! (tested) and always comes from the image through sweeper-sense's
//! depth-to-scan, as on the robot.
//!
//! # Speed, and why the full image is not the default
//! All 640 columns' rays are walked together, eight in lockstep
//! ([`walk_hits_many_band32`], in f32), so their serial walks overlap, and
//! the columns' runs are traced in code compiled for AVX2. A
//! conference-room lap with the full image and the `kobuki` noise costs
//! about 313–335 µs of CPU per frame, 1/100–1/107 of the simulated time
//! (median 1/103), on the shared 2-core Zen 1 VM (four runs; 475–500 µs,
//! 1/67–1/70, with the f32 noise kernel and the previous walk and tracing;
//! 0.80 ms, 1/42, before the branch-free walk and the nibble-table noise).
//! Of a lap frame about a third is the millimetre noise of 307 200 pixels
//! (≈ 16 cycles per 16 pixels, [`crate::depth_sampler::mm`]), a quarter the
//! walk, a seventh tracing the columns' runs, and about 15 % per-row and
//! per-run work (dropout, row keys, the kernel's column state). The issue's
//! target, 1/100, needs ≈ 333 µs per frame for everything: the full image
//! meets it on this machine with a thin margin (in three benchmark runs of
//! four; the fourth was 1/99.6). The rows-only render meets it with room to
//! spare (≈ 85–92 µs per frame, 1/362–1/393, ray casting dominating).
//! `cargo bench -p sweeper-sim --bench sim` prints both laps, and the CPU
//! time per frame of each sensor setting.

use crate::depth_sampler::{frame_key, row_key, DepthSampler, MmColumns};
use crate::noise::DepthNoise;
use crate::raycast::{walk_hits_many_band32, CellCrossing, RayHits, RaySpec, StopBand};
use crate::world::{Extent, World};
use sweeper_map::Pose2;
use sweeper_sense::depth::{
    CameraIntrinsics, DepthError, DepthImage, DepthImageMm, DepthToScan, DepthToScanConfig,
    KinectResolution, KinectV1,
};
use sweeper_sense::LaserScan;

/// Which pixels the simulated camera renders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KinectRender {
    /// Every pixel of the image.
    Full,
    /// Only the rows the depth-to-scan conversion reads (the default; the
    /// scan is the same).
    ScanRows,
}

/// The simulated camera's configuration. Defaults: the Kinect v1 preset
/// (640×480, 57° × 43°, 0.8–6.0 m, 30 Hz, thesis table 3.1) with
/// depthimage_to_laserscan's one-row scan, mounted where TurtleBot 2 carries
/// it (turtlebot_description: x = −0.087 m, height 0.287 m).
#[derive(Debug, Clone, PartialEq)]
pub struct KinectConfig {
    pub camera: CameraIntrinsics,
    pub scan: DepthToScanConfig,
    /// Frames per second.
    pub rate_hz: f64,
    /// Pose of the camera (and the scan frame) in the robot frame.
    pub offset: Pose2,
    /// Height of the optical centre above the floor, m.
    pub height_m: f64,
    pub render: KinectRender,
}

impl Default for KinectConfig {
    fn default() -> Self {
        KinectConfig {
            camera: KinectV1::intrinsics(KinectResolution::Vga),
            scan: KinectV1::scan_config(),
            rate_hz: KinectV1::FRAME_RATE_HZ,
            offset: Pose2::new(-0.087, 0.0, 0.0),
            height_m: 0.287,
            render: KinectRender::ScanRows,
        }
    }
}

/// What a run of rows of one column sees.
#[derive(Debug, Clone, Copy)]
enum Seen {
    /// A vertical obstacle face at depth z (the same for every row).
    Face(f64),
    /// A horizontal surface at this height (floor 0, a top, an underside):
    /// depth (h − height)/slope per row.
    Plane(f64),
}

/// Rows `v0..v1` of a column see `seen`.
#[derive(Debug, Clone, Copy)]
struct Run {
    v0: u32,
    v1: u32,
    seen: Seen,
}

/// Per-column scratch buffers.
#[derive(Debug, Clone, Default)]
struct Scratch {
    unfilled: Vec<(u32, u32)>,
    unfilled_next: Vec<(u32, u32)>,
    runs: Vec<Run>,
    /// This frame's rows in range per horizontal surface seen (keyed by
    /// the bits of b = h − height): the floor is the same for every column.
    planes: Vec<(u32, Option<(usize, usize)>)>,
}

/// A column starts seeing something at a row: depth = a + b·(1/slope);
/// `plane` is the frame's index of the horizontal surface seen (1, 2, …;
/// 0 for a face).
#[derive(Debug, Clone, Copy)]
struct Start {
    col: u32,
    a: f32,
    b: f32,
    plane: u16,
}

/// The last frame's image: in millimetres when the noise rounds to them
/// (ROS 16UC1, as the OpenNI driver publishes it), else in metres.
#[derive(Debug, Clone, Copy)]
pub enum KinectImage<'a> {
    Metres(&'a DepthImage),
    Millimetres(&'a DepthImageMm),
}

impl KinectImage<'_> {
    /// The image in metres (a copy; millimetres as every 16-bit image is
    /// read, [`sweeper_sense::depth::mm_to_m`]).
    pub fn to_metres(&self) -> DepthImage {
        match self {
            KinectImage::Metres(m) => (*m).clone(),
            KinectImage::Millimetres(mm) => mm.to_metres(),
        }
    }

    /// Number of pixels with data.
    pub fn valid_count(&self) -> usize {
        match self {
            KinectImage::Metres(m) => m.valid_count(),
            KinectImage::Millimetres(mm) => mm.valid_count(),
        }
    }
}

/// The camera and its conversion, with buffers reused frame to frame.
#[derive(Debug, Clone)]
pub struct Kinect {
    config: KinectConfig,
    converter: DepthToScan,
    image: DepthImage,
    image_mm: DepthImageMm,
    /// True when the last frame was rendered in millimetres.
    in_mm: bool,
    mm: MmColumns,
    /// One row in metres, for noises rounded to millimetres by the f32
    /// kernel.
    row_m: Vec<f32>,
    /// Rows rendered.
    rows: std::ops::Range<u32>,
    /// Per row: (v − cy)/fy and its inverse (0 where infinite: no surface
    /// of a row looking level is horizontal).
    row_slope: Vec<f64>,
    row_inv_slope: Vec<f32>,
    /// Per column: (cos, sin) of the bearing offset and the r/z factor.
    col_dir: Vec<(f64, f64)>,
    col_k: Vec<f64>,
    /// Nearest and farthest depth the camera reports.
    z_min: f64,
    z_max: f64,
    scratch: Scratch,
    /// Per column: the non-empty crossings of its ray ([`walk_hits_many`]).
    hits: RayHits,
    /// Per row: the columns whose run starts there, and those whose run
    /// ends there.
    starts: Vec<Vec<Start>>,
    ends: Vec<Vec<u32>>,
    /// The row being filled: per column depth = a + b·(1/slope) (NaN: no
    /// data).
    a: Vec<f32>,
    b: Vec<f32>,
    /// The noise prepared for the last frame's setting.
    sampler: Option<DepthSampler>,
    seed: u64,
}

impl Kinect {
    /// A camera; fails when the camera or scan configuration is invalid.
    pub fn new(config: KinectConfig, seed: u64) -> Result<Kinect, DepthError> {
        let converter = DepthToScan::new(&config.camera, &config.scan)?;
        let cam = config.camera;
        let (w, h) = (cam.width, cam.height);
        let rows = match config.render {
            KinectRender::Full => 0..h,
            KinectRender::ScanRows => converter.rows(),
        };
        let row_slope: Vec<f64> = (0..h).map(|v| (v as f64 - cam.cy) / cam.fy).collect();
        let row_inv_slope = row_slope
            .iter()
            .map(|s| {
                let i = 1.0 / s;
                if i.is_finite() {
                    i as f32
                } else {
                    0.0
                }
            })
            .collect();
        let col_angle: Vec<f64> = (0..w)
            .map(|u| -((u as f64 - cam.cx) / cam.fx).atan())
            .collect();
        let col_dir = col_angle.iter().map(|a| (a.cos(), a.sin())).collect();
        let col_k = (0..w)
            .map(|u| {
                let x = (u as f64 - cam.cx) / cam.fx;
                (1.0 + x * x).sqrt()
            })
            .collect();
        Ok(Kinect {
            image: DepthImage::filled(w, h, 0.0),
            image_mm: DepthImageMm::filled(w, h, 0),
            in_mm: false,
            mm: MmColumns::default(),
            row_m: vec![0.0; w as usize],
            converter,
            rows,
            row_slope,
            row_inv_slope,
            col_dir,
            col_k,
            z_min: config.scan.range_min_m.min(KinectV1::RANGE_MIN_M),
            z_max: config.scan.range_max_m.max(KinectV1::RANGE_MAX_M),
            scratch: Scratch::default(),
            hits: Default::default(),
            starts: vec![Vec::new(); h as usize + 1],
            ends: vec![Vec::new(); h as usize + 1],
            a: vec![0.0; w as usize],
            b: vec![0.0; w as usize],
            sampler: None,
            config,
            seed,
        })
    }

    pub fn config(&self) -> &KinectConfig {
        &self.config
    }

    /// The depth image of the last [`Kinect::render`]: millimetres when
    /// the noise rounds to them (the `low`, `kobuki` and `high` presets),
    /// metres otherwise (no noise, or noise kept in metres).
    pub fn image(&self) -> KinectImage<'_> {
        if self.in_mm {
            KinectImage::Millimetres(&self.image_mm)
        } else {
            KinectImage::Metres(&self.image)
        }
    }

    /// Renders frame number `frame` from robot pose `robot` into the image:
    /// every column's runs first (one ray each), then the image row by row,
    /// each column's depth in a row being a + b/slope of the run covering it,
    /// so the image is written in memory order.
    pub fn render(&mut self, world: &World, robot: &Pose2, noise: &DepthNoise, frame: u64) {
        let cam = self.config.camera;
        let w = cam.width as usize;
        let pose = robot.compose(&self.config.offset);
        let hc = self.config.height_m;
        let (r0, r1) = (self.rows.start as usize, self.rows.end as usize);
        if self.sampler.as_ref().map(|s| &s.noise) != Some(noise) {
            self.sampler = Some(DepthSampler::new(*noise, self.z_min, self.z_max));
        }
        let Some(sampler) = self.sampler.as_ref() else {
            return;
        };
        let noisy = sampler.is_noisy();
        let first_down = first_row_above(&self.row_slope, 0.0);
        // Rows looking up: slope < 0.
        let up_rows = self.row_slope.partition_point(|&s| s < 0.0) as u32;
        self.scratch.planes.clear();
        for v in r0..=r1 {
            self.starts[v].clear();
            self.ends[v].clear();
        }
        // A crossing whose extent covers every rendered row that has not met
        // the floor, at any depth the rays reach, ends a column: its face
        // claims them all (rows' heights are hc − slope·z, extreme at the
        // farthest depth; margins keep the test on the safe side).
        let stop = {
            let z_far = self.z_max + 0.2;
            let (s_lo, s_hi) = match (self.row_slope.get(r0), r1.checked_sub(1)) {
                (Some(&a), Some(l)) => (a, self.row_slope.get(l).copied().unwrap_or(a)),
                _ => (0.0, 0.0),
            };
            StopBand {
                bottom_m: (hc - s_hi * z_far).min(hc).max(0.0) - 1e-6,
                top_m: (hc - s_lo * z_far).max(hc) + 1e-6,
            }
        };
        // Column u's heading is yaw + its bearing offset: its direction is the
        // column's (cos, sin) turned by the yaw, without trigonometry.
        let (syaw, cyaw) = pose.yaw.sin_cos();
        let specs: Vec<RaySpec> = (self.col_dir.iter().zip(&self.col_k))
            .map(|(&(ca, sa), &k)| RaySpec {
                x: pose.x,
                y: pose.y,
                dir: (cyaw * ca - syaw * sa, syaw * ca + cyaw * sa),
                max_m: self.z_max * k + 0.1,
            })
            .collect();
        walk_hits_many_band32(world, &specs, stop, &mut self.hits);
        let columns = Columns {
            hits: &self.hits,
            col_k: &self.col_k[..w.min(specs.len())],
            hc,
            slopes: &self.row_slope,
            cam: (cam.cy, cam.fy),
            rows: r0 as u32..r1 as u32,
            first_down,
            up_rows,
            sampler,
            row_inv_slope: &self.row_inv_slope,
        };
        trace_columns(
            &columns,
            &mut self.scratch,
            (&mut self.starts, &mut self.ends),
        );
        self.in_mm = noisy && noise.quantize_mm;
        let fkey = frame_key(self.seed, frame);
        if self.in_mm && sampler.mm().is_some() {
            // The integer millimetre kernel (crate::depth_sampler's `mm`).
            let mm = &mut self.mm;
            mm.reset(
                w,
                self.scratch.planes.iter().map(|&(b, _)| f32::from_bits(b)),
                sampler,
            );
            let data = self.image_mm.data_mut();
            for v in r0..r1 {
                for &u in &self.ends[v] {
                    mm.end(u as usize);
                }
                for s in &self.starts[v] {
                    mm.start(s.col as usize, s.plane, s.a);
                }
                mm.fill_table(v, self.row_inv_slope[v]);
                let Some(out) = data.get_mut(v * w..(v + 1) * w) else {
                    continue;
                };
                let key = row_key(fkey, v as u64);
                sampler.noisy_row_mm(key, &mm.row(), out);
            }
            return;
        }
        self.a.fill(f32::NAN);
        self.b.fill(0.0);
        let (data, data_mm) = (self.image.data_mut(), self.image_mm.data_mut());
        for v in r0..r1 {
            // Runs ending here first: a run may start where another ends.
            for &u in &self.ends[v] {
                if let (Some(a), Some(b)) = (self.a.get_mut(u as usize), self.b.get_mut(u as usize))
                {
                    (*a, *b) = (f32::NAN, 0.0);
                }
            }
            for s in &self.starts[v] {
                if let (Some(a), Some(b)) = (
                    self.a.get_mut(s.col as usize),
                    self.b.get_mut(s.col as usize),
                ) {
                    (*a, *b) = (s.a, s.b);
                }
            }
            let inv = self.row_inv_slope[v];
            let key = row_key(fkey, v as u64);
            if self.in_mm {
                // Millimetres through the f32 kernel (the disparity steps).
                if let Some(out) = data_mm.get_mut(v * w..(v + 1) * w) {
                    sampler.noisy_row_f32_to_mm(key, &self.a, &self.b, inv, &mut self.row_m, out);
                }
                continue;
            }
            let Some(out) = data.get_mut(v * w..(v + 1) * w) else {
                continue;
            };
            if noisy {
                sampler.noisy_row(key, &self.a, &self.b, inv, out);
            } else {
                sampler.clean_row(&self.a, &self.b, inv, out);
            }
        }
    }

    /// Renders frame `frame` and converts it to a scan (in the camera's frame).
    pub fn scan(
        &mut self,
        world: &World,
        robot: &Pose2,
        noise: &DepthNoise,
        frame: u64,
    ) -> LaserScan {
        self.render(world, robot, noise, frame);
        let mut scan = self.converter.empty_scan();
        // The image always matches the converter's camera, so this cannot fail.
        let converted = if self.in_mm {
            self.converter.convert_mm_into(&self.image_mm, &mut scan)
        } else {
            self.converter.convert_into(&self.image, &mut scan)
        };
        if converted.is_err() {
            scan.ranges.fill(f32::INFINITY);
        }
        scan
    }
}

/// The rows of `rows` where a horizontal surface at b = h − height sees a
/// depth in the camera's range: z = b·t with t = 1/slope, computed exactly
/// as the sampler computes it, is monotone along rows whose slopes have one
/// sign, so the rows in range are one interval found by bisection.
fn plane_rows_in_range(
    sampler: &DepthSampler,
    b: f32,
    inv_slope: &[f32],
    rows: std::ops::Range<usize>,
) -> Option<(usize, usize)> {
    let ts = inv_slope.get(rows.clone())?;
    let (first, last) = (*ts.first()?, *ts.last()?);
    // The sampler's fma(b, t, 0) rounds b·t once, as this product does.
    let z = |t: f32| b * t;
    let (lo, hi) = if z(first) <= z(last) {
        // Depth grows with the row.
        let lo = ts.partition_point(|&t| z(t) < sampler.z_min());
        let hi = ts.partition_point(|&t| z(t) <= sampler.z_max());
        (lo, hi)
    } else {
        let lo = ts.partition_point(|&t| z(t) > sampler.z_max());
        let hi = ts.partition_point(|&t| z(t) >= sampler.z_min());
        (lo, hi)
    };
    (lo < hi).then_some((rows.start + lo, rows.start + hi))
}

/// ⌊x⌋ as `f64::floor` gives it, inline: with `ROUND` one instruction (in
/// code compiled for SSE4.1 and up), else by truncation (the baseline
/// x86-64 target has no rounding instruction, so `floor` is a library
/// call).
#[inline(always)]
fn floor_f<const ROUND: bool>(x: f64) -> f64 {
    if ROUND {
        return x.floor();
    }
    // From 2⁵² on every f64 is an integer.
    if x.abs() < 4_503_599_627_370_496.0 {
        let i = x as i64 as f64;
        if i > x {
            i - 1.0
        } else if i == x {
            // Integers (and ±0) are their own floor.
            x
        } else {
            i
        }
    } else {
        x
    }
}

/// ⌈x⌉ as `f64::ceil` gives it, inline.
#[inline(always)]
fn ceil_f<const ROUND: bool>(x: f64) -> f64 {
    -floor_f::<ROUND>(-x)
}

/// First row whose slope exceeds `s` (rows are sorted by slope).
fn first_row_above(slopes: &[f64], s: f64) -> u32 {
    slopes.partition_point(|&x| x <= s) as u32
}

/// The rows where `pred` holds, given that they form one interval lying
/// within [⌊approx_lo⌋, ⌈approx_hi⌉] (the real-valued bounds are exact up to
/// rounding, which the predicate settles).
#[inline(always)]
fn row_span<const ROUND: bool>(
    n: u32,
    approx_lo: f64,
    approx_hi: f64,
    pred: impl Fn(u32) -> bool,
) -> Option<(u32, u32)> {
    if n == 0 {
        return None;
    }
    let a0 = floor_f::<ROUND>(approx_lo).max(0.0);
    let b0 = ceil_f::<ROUND>(approx_hi).min(n as f64 - 1.0);
    if a0.is_nan() || b0.is_nan() || a0 > b0 {
        return None;
    }
    let (mut a, mut b) = (a0 as u32, b0 as u32);
    while a <= b && !pred(a) {
        a += 1;
    }
    if a > b {
        return None;
    }
    while b > a && !pred(b) {
        b -= 1;
    }
    Some((a, b + 1))
}

/// Gives rows [a, b) that are still unfilled to `seen`.
fn claim(sc: &mut Scratch, a: u32, b: u32, seen: Seen) {
    sc.unfilled_next.clear();
    for &(x, y) in &sc.unfilled {
        let (ia, ib) = (x.max(a), y.min(b));
        if ia < ib {
            sc.runs.push(Run {
                v0: ia,
                v1: ib,
                seen,
            });
            if x < ia {
                sc.unfilled_next.push((x, ia));
            }
            if ib < y {
                sc.unfilled_next.push((ib, y));
            }
        } else {
            sc.unfilled_next.push((x, y));
        }
    }
    std::mem::swap(&mut sc.unfilled, &mut sc.unfilled_next);
}

/// Splits a column's rows `rows` into runs of what they see (module doc),
/// from the non-empty crossings of its ray in order (`hits`, from
/// [`walk_hits_many`]); rows left in `sc.unfilled` see no obstacle.
#[inline(always)]
fn trace_column<const ROUND: bool>(
    hits: &[(CellCrossing, Extent)],
    k: f64,
    hc: f64,
    slopes: &[f64],
    (cy, fy): (f64, f64),
    rows: std::ops::Range<u32>,
    sc: &mut Scratch,
) {
    sc.runs.clear();
    sc.unfilled.clear();
    if rows.start < rows.end {
        sc.unfilled.push((rows.start, rows.end));
    }
    // Runs of crossed cells with the same extent are one solid: its face is
    // where the ray enters the first, its top and underside span them all.
    // Distances stay along the ray (m) until a solid is complete, then turn
    // into depths with one multiply each: 1/k per column instead of two
    // divisions per crossing (depths may differ from m/k by an ulp).
    let inv_k = 1.0 / k;
    // Crossings join up when they meet within 1e-9 m of depth.
    let join_m = 1e-9 * k;
    let mut pending: Option<(Extent, f64, f64)> = None;
    let mut next = hits.iter();
    // One place calls `solid` (inlined): after the last crossing too.
    loop {
        let hit = next.next().copied();
        if let (Some((pe, p_in, p_out)), Some((c, e))) = (pending, hit) {
            if pe == e && (c.enter_m - p_out).abs() <= join_m {
                pending = Some((pe, p_in, c.exit_m));
                continue;
            }
        }
        if let Some((pe, p_in, p_out)) = pending {
            if solid::<ROUND>(sc, &pe, p_in * inv_k, p_out * inv_k, hc, slopes, (cy, fy)) {
                return;
            }
        }
        let Some((c, e)) = hit else { return };
        pending = Some((e, c.enter_m, c.exit_m));
    }
}

/// The inputs of [`trace_columns`]: every column's crossings and camera
/// geometry, and the frame's setting (see [`Kinect::render`]).
struct Columns<'a> {
    hits: &'a RayHits,
    /// Per column: the r/z factor (one per column traced).
    col_k: &'a [f64],
    hc: f64,
    slopes: &'a [f64],
    /// (cy, fy).
    cam: (f64, f64),
    rows: std::ops::Range<u32>,
    first_down: u32,
    up_rows: u32,
    sampler: &'a DepthSampler,
    row_inv_slope: &'a [f32],
}

/// Every column's runs ([`trace_column`]) and their events
/// ([`column_events`]); with AVX2 compiled for it, so that the rows'
/// floors and ceilings are one instruction each (same values).
fn trace_columns(c: &Columns, sc: &mut Scratch, events: (&mut [Vec<Start>], &mut [Vec<u32>])) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { trace_columns_avx2(c, sc, events) };
            return;
        }
    }
    trace_columns_with::<false>(c, sc, events)
}

/// [`trace_columns_with`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn trace_columns_avx2(
    c: &Columns,
    sc: &mut Scratch,
    events: (&mut [Vec<Start>], &mut [Vec<u32>]),
) {
    trace_columns_with::<true>(c, sc, events)
}

/// [`trace_columns`]'s body; `ROUND`: floors in one instruction.
#[inline(always)]
fn trace_columns_with<const ROUND: bool>(
    c: &Columns,
    sc: &mut Scratch,
    (starts, ends): (&mut [Vec<Start>], &mut [Vec<u32>]),
) {
    for (u, &k) in c.col_k.iter().enumerate() {
        trace_column::<ROUND>(c.hits.ray(u), k, c.hc, c.slopes, c.cam, c.rows.clone(), sc);
        column_events(
            u as u32,
            sc,
            c.first_down,
            c.up_rows,
            c.hc,
            c.sampler,
            c.row_inv_slope,
            (&mut *starts, &mut *ends),
        );
    }
}

/// Turns column `u`'s runs (in `sc`, after [`trace_column`]) into start and
/// end events of the rows whose depth is in range: rows still unfilled that
/// look down see the floor; every other pixel keeps no data (NaN), as the
/// sampler asks.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn column_events(
    u: u32,
    sc: &mut Scratch,
    first_down: u32,
    up_rows: u32,
    hc: f64,
    sampler: &DepthSampler,
    row_inv_slope: &[f32],
    (starts, ends): (&mut [Vec<Start>], &mut [Vec<u32>]),
) {
    let Scratch {
        unfilled,
        runs,
        planes,
        ..
    } = sc;
    for &(a, b) in unfilled.iter() {
        let a = a.max(first_down);
        if a < b {
            runs.push(Run {
                v0: a,
                v1: b,
                seen: Seen::Plane(0.0),
            });
        }
    }
    for run in runs.iter() {
        let (v0, v1, a, b, plane) = match run.seen {
            Seen::Face(z) => {
                let z = z as f32;
                if !sampler.in_range(z) {
                    continue;
                }
                (run.v0 as usize, run.v1 as usize, z, 0.0, 0)
            }
            Seen::Plane(p) => {
                let b = (hc - p) as f32;
                // The surface's rows in range over the whole half of the
                // image that can see it (rows looking down at a surface
                // below the camera, up at one above), once per frame.
                let key = b.to_bits();
                let (index, span) = match planes.iter().position(|x| x.0 == key) {
                    Some(i) => (i + 1, planes[i].1),
                    None => {
                        let half = if b > 0.0 {
                            first_down as usize..row_inv_slope.len()
                        } else {
                            0..up_rows as usize
                        };
                        let span = plane_rows_in_range(sampler, b, row_inv_slope, half);
                        planes.push((key, span));
                        (planes.len(), span)
                    }
                };
                let Some((lo, hi)) = span else { continue };
                let (v0, v1) = ((run.v0 as usize).max(lo), (run.v1 as usize).min(hi));
                if v0 >= v1 {
                    continue;
                }
                (v0, v1, 0.0, b, index.min(u16::MAX as usize) as u16)
            }
        };
        if let (Some(s), Some(e)) = (starts.get_mut(v0), ends.get_mut(v1)) {
            s.push(Start {
                col: u,
                a,
                b,
                plane,
            });
            e.push(u);
        }
    }
}

/// Gives the unfilled rows that meet a solid of extent `e` spanning depths
/// [z_in, z_out] along the column's ray to it (its face at z_in, its top or
/// underside); true when no row can see anything farther.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn solid<const ROUND: bool>(
    sc: &mut Scratch,
    e: &Extent,
    z_in: f64,
    z_out: f64,
    hc: f64,
    slopes: &[f64],
    (cy, fy): (f64, f64),
) -> bool {
    let n = slopes.len() as u32;
    let (Some(&(u_lo, _)), Some(&(_, u_hi))) = (sc.unfilled.first(), sc.unfilled.last()) else {
        return true;
    };
    let (u_lo, u_hi) = (u_lo as f64 - 2.0, u_hi as f64 + 2.0);
    let (b, t) = (e.bottom_m as f64, e.top_m as f64);
    if z_in <= 0.0 {
        // The camera stands inside this obstacle: it sees nothing.
        if b <= hc && hc <= t {
            claim(sc, 0, n, Seen::Face(0.0));
            return true;
        }
        return false;
    }
    let z_out = z_out.max(z_in);
    let (inv_in, inv_out) = (fy / z_in, fy / z_out);
    // Real-valued row of slope (hc − height)/z: cy + (hc − height)·fy/z.
    // The face: rows whose height at z_in lies in [b, t].
    let lo = if t.is_finite() {
        cy + (hc - t) * inv_in
    } else {
        f64::NEG_INFINITY
    };
    let hi = cy + (hc - b) * inv_in;
    if hi >= u_lo && lo <= u_hi {
        let face = |v: u32| {
            let h_in = hc - slopes[v as usize] * z_in;
            h_in <= t && h_in >= b
        };
        if let Some((a, bb)) = row_span::<ROUND>(n, lo, hi, face) {
            claim(sc, a, bb, Seen::Face(z_in));
        }
    }
    // The top, met from above by rays going down.
    if t.is_finite() && hc > t {
        let (lo, hi) = (cy + (hc - t) * inv_out, cy + (hc - t) * inv_in);
        if hi >= u_lo && lo <= u_hi {
            let top = |v: u32| {
                let s = slopes[v as usize];
                s > 0.0 && hc - s * z_in > t && hc - t <= s * z_out
            };
            if let Some((a, bb)) = row_span::<ROUND>(n, lo, hi, top) {
                claim(sc, a, bb, Seen::Plane(t));
            }
        }
    }
    // The underside, met from below by rays going up.
    if b > hc {
        let (lo, hi) = (cy + (hc - b) * inv_in, cy + (hc - b) * inv_out);
        if hi >= u_lo && lo <= u_hi {
            let under = |v: u32| {
                let s = slopes[v as usize];
                s < 0.0 && hc - s * z_in < b && hc - b >= s * z_out
            };
            if let Some((a, bb)) = row_span::<ROUND>(n, lo, hi, under) {
                claim(sc, a, bb, Seen::Plane(b));
            }
        }
    }
    // Done when every unfilled row has met the floor before this solid: a
    // row has when slope·z_in > hc, which holds from some row on (slopes
    // grow with the row and rounding keeps the product's order), so it is
    // enough to ask the first unfilled row.
    let Some(&(a, _)) = sc.unfilled.first() else {
        return true;
    };
    slopes.get(a as usize).is_none_or(|&s| s * z_in > hc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inline_floor_and_ceil_match_std() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            239.999_999_999,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            4.5e15 + 0.5,
        ];
        xs.extend((0..2000).map(|i| (i as f64 - 1000.0) * 0.377_7));
        for x in xs {
            assert_eq!(
                floor_f::<false>(x).to_bits(),
                x.floor().to_bits(),
                "floor {x}"
            );
            assert_eq!(ceil_f::<false>(x).to_bits(), x.ceil().to_bits(), "ceil {x}");
            assert_eq!(
                floor_f::<true>(x).to_bits(),
                x.floor().to_bits(),
                "floor {x}"
            );
        }
        assert!(floor_f::<false>(f64::NAN).is_nan() && ceil_f::<false>(f64::NAN).is_nan());
    }
}
