//! Depth image → laser scan: the thesis's pinhole conversion (section 3.1.3,
//! eqs. 3.7–3.10) with ROS `depthimage_to_laserscan`'s beam geometry.
//!
//! # Frames
//! The camera optical frame has z forward (the depth), x right, y down. The
//! laser frame (REP 103) has x forward, y left, angles counter-clockwise:
//! x_laser = z, y_laser = −x_cam, and the camera's y (height) is dropped, so
//! every row of the band is projected flat onto the scan plane. A point in
//! column u at depth z lies at x_cam = (u − cx)·z/fx (eq. 3.7); its bearing in
//! the camera is atan2(x_cam, z) (eq. 3.8), i.e. θ = −atan2(x_cam, z) in the
//! laser frame, and its range is r = √(x_cam² + z²) (eq. 3.10). Image column 0
//! (the left edge) therefore has the largest angle.
//!
//! # Beams
//! As depthimage_to_laserscan: β = angle_max is the bearing of column 0 and
//! α = angle_min that of the last column, both through the principal point
//! (atan((cx − 0)/fx) and −atan((w − 1 − cx)/fx)); there are N beams (default:
//! one per column), Δ = (β − α)/(N − 1) and a pixel goes to beam
//! n = ⌊(θ − α)/Δ⌋ (eq. 3.9 counted over the N − 1 intervals). Because θ is
//! not linear in u, central columns can share a beam and some outer beams get
//! no column — exactly as in ROS. A beam keeps the nearest valid range of all
//! its pixels; a range outside [range_min, range_max], a zero, NaN, infinite or
//! negative depth is no return, and a beam without any return is +∞ (REP 117).
//!
//! # Encodings
//! Like depthimage_to_laserscan, both ROS depth encodings convert: 32FC1
//! metres ([`DepthImage`], [`DepthToScan::convert`]) and 16UC1 millimetres
//! ([`DepthImageMm`], [`DepthToScan::convert_mm`]), the latter giving exactly
//! the scan of its metre image ([`mm_to_m`] per pixel) without building it.
//!
//! # Differences from depthimage_to_laserscan (documented on purpose)
//! - ROS leaves beams with no data as NaN; we use +∞ as REP 117 and
//!   [`LaserScan`] ask.
//! - Rows: by default exactly depthimage_to_laserscan's (ROS 1): the
//!   `scan_height` rows from `(int)(cy − scan_height/2)`, the halving in
//!   integers, refused when `scan_height/2` exceeds cy or height − cy (and,
//!   where ROS would read past the last row, refused too). As an option
//!   ([`ScanRows::Centered`]) the `h` rows whose centres are nearest cy,
//!   shifted inside the image, so `scan_height` = image height uses every row.
//! - ⌊·⌋ gets a 1e-9-beam guard so rounding never moves column 0 off the last
//!   beam.
//! - Distortion is ignored (see [`super::camera`]).

use super::camera::CameraIntrinsics;
use super::depth_image::DepthImage;
use super::depth_image_mm::{mm_to_m, DepthImageMm};
use super::error::DepthError;
use crate::LaserScan;
use std::ops::Range;

/// Which image rows feed the scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ScanRows {
    /// depthimage_to_laserscan's choice (the default): `scan_height` rows
    /// from `(int)(cy − scan_height/2)` with `scan_height/2` in integers, as
    /// its `convert` computes the offset; refused, as it refuses them, when
    /// `scan_height/2 > cy` or `scan_height/2 > height − cy`.
    Ros { scan_height: u32 },
    /// `scan_height` rows centred on the principal point row cy (the rows
    /// whose centres are nearest it), shifted inside the image when they
    /// would leave it.
    Centered { scan_height: u32 },
    /// An explicit band: rows `first_row .. first_row + rows` (0 = top).
    Band { first_row: u32, rows: u32 },
}

impl Default for ScanRows {
    /// depthimage_to_laserscan's default: `scan_height: 1`, its row choice.
    fn default() -> Self {
        ScanRows::Ros { scan_height: 1 }
    }
}

/// Parameters of the conversion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DepthToScanConfig {
    /// Nearest accepted range, metres. Default 0.45: depthimage_to_laserscan's
    /// `range_min` default (the Kinect preset uses the thesis's 0.8).
    pub range_min_m: f64,
    /// Farthest accepted range, metres. Default 10.0: depthimage_to_laserscan's
    /// `range_max` default (the Kinect preset uses the thesis's 6.0).
    pub range_max_m: f64,
    /// Rows used. Default: depthimage_to_laserscan's 1 row at
    /// `(int)(cy − 0)`.
    pub rows: ScanRows,
    /// Number of beams N ≥ 2; `None` = one per image column
    /// (depthimage_to_laserscan).
    pub beams: Option<usize>,
}

impl Default for DepthToScanConfig {
    fn default() -> Self {
        Self {
            range_min_m: 0.45,
            range_max_m: 10.0,
            rows: ScanRows::default(),
            beams: None,
        }
    }
}

impl DepthToScanConfig {
    /// The same configuration with `scan_height` rows chosen as
    /// depthimage_to_laserscan chooses them ([`ScanRows::Ros`]).
    pub fn with_scan_height(mut self, scan_height: u32) -> Self {
        self.rows = ScanRows::Ros { scan_height };
        self
    }

    /// The same configuration with `scan_height` rows centred on cy
    /// ([`ScanRows::Centered`]).
    pub fn with_centered_rows(mut self, scan_height: u32) -> Self {
        self.rows = ScanRows::Centered { scan_height };
        self
    }
}

/// Most beams a scan may have (a sanity bound, far above any camera width).
pub const MAX_BEAMS: usize = 1_000_000;

/// Guard added to (θ − α)/Δ before flooring, in beams.
const INDEX_GUARD: f64 = 1e-9;

/// A conversion prepared for one camera and configuration: the per-column
/// beam index, range factor and depth threshold are computed once, so
/// converting a frame is a single pass over the rows used.
#[derive(Debug, Clone)]
pub struct DepthToScan {
    camera: CameraIntrinsics,
    config: DepthToScanConfig,
    range_min_m: f64,
    range_max_m: f64,
    rows: Range<u32>,
    beams: usize,
    angle_min: f64,
    angle_max: f64,
    angle_increment: f64,
    /// Beam of each column.
    col_beam: Vec<u32>,
    /// r/z of each column: √(1 + ((u − cx)/fx)²).
    col_k: Vec<f64>,
    /// Smallest depth of each column that can reach range_min (rounded down,
    /// and never below the smallest positive f32 so 0 never passes).
    col_zmin: Vec<f32>,
    /// The same threshold for millimetre images: the smallest mm ≥ 1 whose
    /// [`mm_to_m`] is ≥ `col_zmin` (so mm ≥ it ⇔ metres ≥ `col_zmin`), or
    /// u16::MAX when no u16 qualifies (then `col_mm_max_counts` is false).
    col_mm_min: Vec<u16>,
    /// Whether a 65535 mm pixel of the column passes `col_zmin` and is not
    /// beyond range_max: only then can a millimetre column minimum of
    /// u16::MAX (also pass 1's "nothing passed") be a real return.
    col_mm_max_counts: Vec<bool>,
}

/// Bearing (laser frame) of column `u`: −atan2(u − cx, fx).
#[inline]
fn column_angle(u: f64, cam: &CameraIntrinsics) -> f64 {
    -((u - cam.cx) / cam.fx).atan()
}

/// The largest f32 not above `x` (x ≥ 0 finite).
fn f32_at_or_below(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) <= x || f == 0.0 {
        f
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

/// The smallest millimetre depth ≥ 1 whose metres reach `zmin_m` (> 0), or
/// `None` when even u16::MAX falls short. Exact: starts from ⌈1000·zmin⌉ and
/// steps to the boundary with [`mm_to_m`] itself.
fn mm_threshold(zmin_m: f32) -> Option<u16> {
    if mm_to_m(u16::MAX) < zmin_m {
        return None;
    }
    let mut t = (zmin_m as f64 * 1000.0).ceil().clamp(1.0, u16::MAX as f64) as u16;
    while t > 1 && mm_to_m(t - 1) >= zmin_m {
        t -= 1;
    }
    // Terminates: mm_to_m(u16::MAX) >= zmin_m.
    while mm_to_m(t) < zmin_m {
        t += 1;
    }
    Some(t)
}

/// Resolves the row selection against an image height.
fn resolve_rows(rows: ScanRows, cam: &CameraIntrinsics) -> Result<Range<u32>, DepthError> {
    let h = cam.height;
    match rows {
        ScanRows::Centered { scan_height } => {
            if scan_height == 0 {
                return Err(DepthError::InvalidRows(
                    "scan height must be at least 1".into(),
                ));
            }
            if scan_height > h {
                return Err(DepthError::ScanHeightTooLarge {
                    scan_height,
                    image_height: h,
                });
            }
            if !(cam.cy >= -0.5 && cam.cy < h as f64 - 0.5) {
                return Err(DepthError::InvalidRows(format!(
                    "principal point row cy {} lies outside the image (height {h})",
                    cam.cy
                )));
            }
            let start = (cam.cy - (scan_height as f64 - 1.0) / 2.0 + 0.5).floor();
            let start = start.clamp(0.0, (h - scan_height) as f64) as u32;
            Ok(start..start + scan_height)
        }
        ScanRows::Ros { scan_height } => {
            if scan_height == 0 {
                return Err(DepthError::InvalidRows(
                    "scan height must be at least 1".into(),
                ));
            }
            if scan_height > h {
                return Err(DepthError::ScanHeightTooLarge {
                    scan_height,
                    image_height: h,
                });
            }
            // depthimage_to_laserscan's `scan_height` is an int: the
            // halving is integer division, the subtraction in double, and
            // the cast to int truncates (toward zero; cy − half ≥ 0 here).
            let half = (scan_height / 2) as f64;
            if half > cam.cy || half > h as f64 - cam.cy {
                return Err(DepthError::InvalidRows(format!(
                    "scan height {scan_height} is too large for the image height {h} \
                     with cy {} (depthimage_to_laserscan refuses it too)",
                    cam.cy
                )));
            }
            let start = (cam.cy - half).trunc() as u32;
            // An odd height with cy on the last row's far edge would make ROS
            // read one row past the image: refuse rather than clamp.
            match start.checked_add(scan_height) {
                Some(end) if end <= h => Ok(start..end),
                _ => Err(DepthError::InvalidRows(format!(
                    "rows {start}..{} from cy {} leave the image (height {h})",
                    start as u64 + scan_height as u64,
                    cam.cy
                ))),
            }
        }
        ScanRows::Band { first_row, rows } => {
            if rows == 0 {
                return Err(DepthError::InvalidRows(
                    "row band must hold at least 1 row".into(),
                ));
            }
            if rows > h {
                return Err(DepthError::ScanHeightTooLarge {
                    scan_height: rows,
                    image_height: h,
                });
            }
            match first_row.checked_add(rows) {
                Some(end) if end <= h => Ok(first_row..end),
                _ => Err(DepthError::InvalidRows(format!(
                    "rows {first_row}..{} lie outside the image (height {h})",
                    first_row as u64 + rows as u64
                ))),
            }
        }
    }
}

impl DepthToScan {
    /// Prepares the conversion; fails on bad intrinsics, range limits, rows
    /// or beam count.
    pub fn new(camera: &CameraIntrinsics, config: &DepthToScanConfig) -> Result<Self, DepthError> {
        camera.validate()?;
        let (rmin, rmax) = (config.range_min_m, config.range_max_m);
        if !(rmin.is_finite() && rmax.is_finite() && rmin >= 0.0 && rmin <= rmax) {
            return Err(DepthError::InvalidRangeLimits {
                range_min_m: rmin,
                range_max_m: rmax,
            });
        }
        let rows = resolve_rows(config.rows, camera)?;
        let w = camera.width as usize;
        let beams = config.beams.unwrap_or(w);
        if !(2..=MAX_BEAMS).contains(&beams) {
            return Err(DepthError::BeamCount(beams));
        }
        let angle_max = column_angle(0.0, camera);
        let angle_min = column_angle((w - 1) as f64, camera);
        let angle_increment = (angle_max - angle_min) / (beams - 1) as f64;
        let last = (beams - 1) as f64;
        let mut col_beam = Vec::with_capacity(w);
        let mut col_k = Vec::with_capacity(w);
        let mut col_zmin = Vec::with_capacity(w);
        let mut col_mm_min = Vec::with_capacity(w);
        let mut col_mm_max_counts = Vec::with_capacity(w);
        for u in 0..w {
            let theta = column_angle(u as f64, camera);
            let n = ((theta - angle_min) / angle_increment + INDEX_GUARD).floor();
            col_beam.push(n.clamp(0.0, last) as u32);
            let t = (u as f64 - camera.cx) / camera.fx;
            let k = (1.0 + t * t).sqrt();
            col_k.push(k);
            let zmin = f32_at_or_below(rmin / k).max(f32::from_bits(1));
            col_zmin.push(zmin);
            let mm_min = mm_threshold(zmin);
            col_mm_min.push(mm_min.unwrap_or(u16::MAX));
            col_mm_max_counts.push(mm_min.is_some() && mm_to_m(u16::MAX) as f64 * k <= rmax);
        }
        Ok(Self {
            camera: *camera,
            config: *config,
            range_min_m: rmin,
            range_max_m: rmax,
            rows,
            beams,
            angle_min,
            angle_max,
            angle_increment,
            col_beam,
            col_k,
            col_zmin,
            col_mm_min,
            col_mm_max_counts,
        })
    }

    /// The camera this conversion is for.
    pub fn camera(&self) -> &CameraIntrinsics {
        &self.camera
    }

    /// The image rows used (0 = top).
    pub fn rows(&self) -> Range<u32> {
        self.rows.clone()
    }

    /// Number of beams N.
    pub fn beam_count(&self) -> usize {
        self.beams
    }

    /// The beam image column `u` feeds, or `None` outside the image.
    pub fn column_beam(&self, u: u32) -> Option<usize> {
        self.col_beam.get(u as usize).map(|&n| n as usize)
    }

    /// An empty scan (every beam +∞) with this conversion's geometry.
    pub fn empty_scan(&self) -> LaserScan {
        LaserScan {
            angle_min: self.angle_min,
            angle_max: self.angle_max,
            angle_increment: self.angle_increment,
            range_min: self.range_min_m,
            range_max: self.range_max_m,
            ranges: vec![f32::INFINITY; self.beams],
        }
    }

    /// Converts one depth image.
    pub fn convert(&self, image: &DepthImage) -> Result<LaserScan, DepthError> {
        let mut scan = self.empty_scan();
        self.convert_into(image, &mut scan)?;
        Ok(scan)
    }

    /// Converts one depth image into `scan`, reusing its buffer (geometry
    /// fields are overwritten).
    pub fn convert_into(&self, image: &DepthImage, scan: &mut LaserScan) -> Result<(), DepthError> {
        self.check_size(image.width(), image.height())?;
        let w = self.camera.width as usize;
        let data = image.data();
        // Pass 1: per column, the smallest depth that can be in range. Range
        // is z·k with k fixed per column, so the nearest range of a column is
        // k times its smallest depth ≥ range_min/k; the upper limit can wait.
        let mut zmin = vec![<f32 as DepthPixel>::NONE; w];
        let rows = self.rows.start as usize..self.rows.end as usize;
        column_minima(&mut zmin, &self.col_zmin, data, w, rows);
        // +∞ is never a valid depth, so "nothing passed" is unambiguous.
        self.ranges_from_minima(&zmin, data, w, |_| false, scan);
        Ok(())
    }

    /// Converts one 16-bit millimetre image (ROS 16UC1, what the Kinect's
    /// OpenNI driver publishes): the same scan, bit for bit, as
    /// [`Self::convert`] of [`DepthImageMm::to_metres`].
    pub fn convert_mm(&self, image: &DepthImageMm) -> Result<LaserScan, DepthError> {
        let mut scan = self.empty_scan();
        self.convert_mm_into(image, &mut scan)?;
        Ok(scan)
    }

    /// [`Self::convert_mm`] into `scan`, reusing its buffer (geometry fields
    /// are overwritten). Never builds the metre image: pass 1 takes the
    /// per-column minimum in u16 against the millimetre threshold, and only
    /// the minima become metres. Because [`mm_to_m`] is monotone, the metres
    /// of the smallest passing millimetre value are the smallest passing
    /// metres (min-then-convert = convert-then-min), and mm ≥ the threshold
    /// exactly when its metres pass the f32 threshold; pass 2 is shared.
    pub fn convert_mm_into(
        &self,
        image: &DepthImageMm,
        scan: &mut LaserScan,
    ) -> Result<(), DepthError> {
        self.check_size(image.width(), image.height())?;
        let w = self.camera.width as usize;
        let data = image.data();
        let mut mm_min = vec![<u16 as DepthPixel>::NONE; w];
        let rows = self.rows.start as usize..self.rows.end as usize;
        column_minima(&mut mm_min, &self.col_mm_min, data, w, rows.clone());
        // A minimum of u16::MAX is "nothing passed" unless a 65535 mm pixel
        // could be a return (range_max ≳ 65 m) and the column holds one.
        let max_is_data = |u: usize| {
            self.col_mm_max_counts.get(u).copied().unwrap_or(false)
                && rows.clone().any(|v| data.get(v * w + u) == Some(&u16::MAX))
        };
        self.ranges_from_minima(&mm_min, data, w, max_is_data, scan);
        Ok(())
    }

    /// The image must have the camera's size.
    fn check_size(&self, width: u32, height: u32) -> Result<(), DepthError> {
        if width != self.camera.width || height != self.camera.height {
            return Err(DepthError::SizeMismatch {
                image_width: width,
                image_height: height,
                camera_width: self.camera.width,
                camera_height: self.camera.height,
            });
        }
        Ok(())
    }

    /// Pass 2, shared by both encodings: column minima → beams, exact range
    /// test in f64. `none_is_data(u)` says whether a minimum equal to
    /// `P::NONE` is nevertheless a real pixel of column `u`.
    #[inline(always)]
    fn ranges_from_minima<P: DepthPixel>(
        &self,
        minima: &[P],
        data: &[P],
        w: usize,
        none_is_data: impl Fn(usize) -> bool,
        scan: &mut LaserScan,
    ) {
        scan.angle_min = self.angle_min;
        scan.angle_max = self.angle_max;
        scan.angle_increment = self.angle_increment;
        scan.range_min = self.range_min_m;
        scan.range_max = self.range_max_m;
        scan.ranges.clear();
        scan.ranges.resize(self.beams, f32::INFINITY);
        for ((u, &m), (&k, &n)) in minima
            .iter()
            .enumerate()
            .zip(self.col_k.iter().zip(&self.col_beam))
        {
            if m.is_none() && !none_is_data(u) {
                continue;
            }
            let mut r = m.metres() as f64 * k;
            if r < self.range_min_m {
                // The rounded-down threshold let in a depth a hair below
                // range_min: redo this column exactly.
                match self.exact_column(data, u, w) {
                    Some(r2) => r = r2,
                    None => continue,
                }
            }
            if r > self.range_max_m {
                continue;
            }
            let rf = r as f32;
            if let Some(slot) = scan.ranges.get_mut(n as usize) {
                if rf < *slot {
                    *slot = rf;
                }
            }
        }
    }

    /// Nearest range in [range_min, range_max] of column `u` over the rows
    /// used, evaluated pixel by pixel.
    fn exact_column<P: DepthPixel>(&self, data: &[P], u: usize, w: usize) -> Option<f64> {
        let k = *self.col_k.get(u)?;
        let mut best: Option<f64> = None;
        for v in self.rows.clone() {
            let z = data.get(v as usize * w + u)?.metres();
            if !DepthImage::is_valid_depth(z) {
                continue;
            }
            let r = z as f64 * k;
            if r >= self.range_min_m && r <= self.range_max_m && best.is_none_or(|b| r < b) {
                best = Some(r);
            }
        }
        best
    }
}

/// A depth pixel encoding the conversion works on: metres in f32 or
/// millimetres in u16 (ROS 32FC1 / 16UC1). Pass 1 and pass 2 are written
/// once over it.
trait DepthPixel: Copy {
    /// Pass 1's accumulator start, "no pixel passed".
    const NONE: Self;
    /// Whether a pass-1 minimum is [`Self::NONE`].
    fn is_none(self) -> bool;
    /// The depth in metres.
    fn metres(self) -> f32;
    /// `self` if it passes the column threshold `lo`, else NONE
    /// (branch-free).
    fn gate(self, lo: Self) -> Self;
    /// The smaller of two gated values (one vector min instruction).
    fn min2(self, other: Self) -> Self;
}

impl DepthPixel for f32 {
    const NONE: Self = f32::INFINITY;

    #[inline(always)]
    fn is_none(self) -> bool {
        // Only NONE (+∞) can come out of pass 1; NaN never passes the gate.
        !self.is_finite()
    }

    #[inline(always)]
    fn metres(self) -> f32 {
        self
    }

    /// NaN, 0 and negative depths fail `z >= lo` (lo > 0), so holes never
    /// count.
    #[inline(always)]
    fn gate(self, lo: Self) -> Self {
        if self >= lo {
            self
        } else {
            f32::INFINITY
        }
    }

    /// min without NaN handling (neither argument is NaN here), so it
    /// compiles to one vector min instruction.
    #[inline(always)]
    fn min2(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
}

impl DepthPixel for u16 {
    const NONE: Self = u16::MAX;

    #[inline(always)]
    fn is_none(self) -> bool {
        self == Self::NONE
    }

    #[inline(always)]
    fn metres(self) -> f32 {
        mm_to_m(self)
    }

    /// Holes (0) fail `mm >= lo` (lo ≥ 1).
    #[inline(always)]
    fn gate(self, lo: Self) -> Self {
        if self >= lo {
            self
        } else {
            u16::MAX
        }
    }

    #[inline(always)]
    fn min2(self, other: Self) -> Self {
        self.min(other)
    }
}

/// Smallest depth ≥ `lo[u]` per column `u` over `rows` of the row-major
/// `data` (`w` columns), folded into `acc` (see [`DepthPixel::gate`]).
fn column_minima<P: DepthPixel>(acc: &mut [P], lo: &[P], data: &[P], w: usize, rows: Range<usize>) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above), the only
            // requirement of calling a `target_feature(enable = "avx2")` fn.
            unsafe { column_minima_avx2(acc, lo, data, w, rows) };
            return;
        }
    }
    column_minima_body(acc, lo, data, w, rows);
}

/// [`column_minima_body`] compiled for AVX2 (8 f32 or 16 u16 columns per
/// instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn column_minima_avx2<P: DepthPixel>(
    acc: &mut [P],
    lo: &[P],
    data: &[P],
    w: usize,
    rows: Range<usize>,
) {
    column_minima_body(acc, lo, data, w, rows);
}

/// Plain Rust written so the compiler vectorises it: four rows per sweep
/// keep the accumulator traffic at a quarter.
#[inline(always)]
fn column_minima_body<P: DepthPixel>(
    acc: &mut [P],
    lo: &[P],
    data: &[P],
    w: usize,
    rows: Range<usize>,
) {
    let (Some(acc), Some(lo)) = (acc.get_mut(..w), lo.get(..w)) else {
        return;
    };
    let row = |v: usize| data.get(v * w..(v + 1) * w);
    let mut v = rows.start;
    while v + 4 <= rows.end {
        let (Some(r0), Some(r1), Some(r2), Some(r3)) = (row(v), row(v + 1), row(v + 2), row(v + 3))
        else {
            return;
        };
        let quads = r0.iter().zip(r1).zip(r2).zip(r3);
        for ((a, &l), (((&z0, &z1), &z2), &z3)) in acc.iter_mut().zip(lo).zip(quads) {
            let m = z0
                .gate(l)
                .min2(z1.gate(l))
                .min2(z2.gate(l).min2(z3.gate(l)));
            *a = a.min2(m);
        }
        v += 4;
    }
    while v < rows.end {
        let Some(r) = row(v) else { return };
        for ((a, &l), &z) in acc.iter_mut().zip(lo).zip(r) {
            *a = a.min2(z.gate(l));
        }
        v += 1;
    }
}

/// Converts a depth image to a laser scan (see the module documentation for
/// the geometry). Prepare a [`DepthToScan`] instead when converting many
/// frames of one camera.
///
/// The prepared conversion of the last camera and configuration is kept per
/// thread, so calling this frame after frame costs the same as
/// [`DepthToScan::convert`].
pub fn depth_to_scan(
    image: &DepthImage,
    camera: &CameraIntrinsics,
    config: &DepthToScanConfig,
) -> Result<LaserScan, DepthError> {
    thread_local! {
        static LAST: std::cell::RefCell<Option<DepthToScan>> = const { std::cell::RefCell::new(None) };
    }
    LAST.with(|last| {
        let mut last = last.borrow_mut();
        if let Some(conv) = last.as_ref() {
            if conv.camera == *camera && conv.config == *config {
                return conv.convert(image);
            }
        }
        let conv = DepthToScan::new(camera, config)?;
        let scan = conv.convert(image);
        *last = Some(conv);
        scan
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> CameraIntrinsics {
        // TUM Freiburg 2 intrinsics: an off-centre principal point.
        CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764).unwrap()
    }

    /// Renders planes given in the laser frame (x forward, y left) as
    /// x·cos ψ + y·sin ψ = d: every pixel gets the depth of the first plane
    /// its ray crosses (the view from inside a convex room).
    fn render_planes(cam: &CameraIntrinsics, planes: &[(f64, f64)]) -> DepthImage {
        let mut img = DepthImage::filled(cam.width, cam.height, 0.0);
        for v in 0..cam.height {
            for u in 0..cam.width {
                // Ray per unit z in the laser frame: (1, −(u − cx)/fx).
                let ly = -(u as f64 - cam.cx) / cam.fx;
                let mut best = f64::INFINITY;
                for &(psi, d) in planes {
                    let denom = psi.cos() + ly * psi.sin();
                    if denom > 1e-12 {
                        best = best.min(d / denom);
                    }
                }
                if best.is_finite() {
                    img.set(u, v, best as f32);
                }
            }
        }
        img
    }

    /// Analytic nearest range per beam: min over the beam's columns of the
    /// ray length to the first plane.
    fn analytic(
        cam: &CameraIntrinsics,
        conv: &DepthToScan,
        planes: &[(f64, f64)],
        rmin: f64,
        rmax: f64,
    ) -> Vec<f64> {
        let mut out = vec![f64::INFINITY; conv.beam_count()];
        for u in 0..cam.width {
            let theta = -((u as f64 - cam.cx) / cam.fx).atan();
            let mut r = f64::INFINITY;
            for &(psi, d) in planes {
                let c = (theta - psi).cos();
                if c > 1e-12 {
                    r = r.min(d / c);
                }
            }
            let n = conv.column_beam(u).unwrap();
            if r >= rmin && r <= rmax && r < out[n] {
                out[n] = r;
            }
        }
        out
    }

    fn assert_close(scan: &LaserScan, want: &[f64], tol_m: f64) {
        assert_eq!(scan.ranges.len(), want.len());
        for (i, (&got, &w)) in scan.ranges.iter().zip(want).enumerate() {
            if w.is_finite() {
                assert!(
                    (got as f64 - w).abs() <= tol_m,
                    "beam {i}: got {got}, analytic {w}"
                );
            } else {
                assert_eq!(got, f32::INFINITY, "beam {i} should have no return");
            }
        }
    }

    #[test]
    fn geometry_matches_depthimage_to_laserscan() {
        let k = cam();
        let conv = DepthToScan::new(&k, &DepthToScanConfig::default()).unwrap();
        let s = conv.empty_scan();
        assert!((s.angle_max - (k.cx / k.fx).atan()).abs() < 1e-15);
        assert!((s.angle_min + ((639.0 - k.cx) / k.fx).atan()).abs() < 1e-15);
        assert!((s.angle_increment - (s.angle_max - s.angle_min) / 639.0).abs() < 1e-18);
        assert_eq!(s.ranges.len(), 640);
        // Column 0 (left) is the largest angle, the last column the smallest.
        assert_eq!(conv.column_beam(0), Some(639));
        assert_eq!(conv.column_beam(639), Some(0));
        // Bearings are not linear in u: the centre packs two columns into
        // some beams, the edges leave some beams empty.
        let mut hits = vec![0; 640];
        for u in 0..640 {
            hits[conv.column_beam(u).unwrap()] += 1;
        }
        assert!(hits.contains(&2));
        assert!(hits.contains(&0));
        assert_eq!(hits.iter().sum::<i32>(), 640);
        // Default rows: depthimage_to_laserscan's (int)(cy − 1/2) with the
        // halving in integers: (int)249.70 = 249.
        assert_eq!(conv.rows(), 249..250);
        // Centred on cy: the row nearest 249.70, and bands shifted inside.
        let centred = |h| DepthToScan::new(&k, &DepthToScanConfig::default().with_centered_rows(h));
        assert_eq!(centred(1).unwrap().rows(), 250..251);
        assert_eq!(centred(480).unwrap().rows(), 0..480);
        assert_eq!(centred(10).unwrap().rows(), 245..255);
        // The halving is integer division: with cy = 249.3, one row is
        // (int)(249.3 − 0) = 249 (not (int)248.8), three rows start at
        // (int)(249.3 − 1) = 248.
        let k3 = CameraIntrinsics { cy: 249.3, ..k };
        let rows_of = |h| {
            DepthToScan::new(&k3, &DepthToScanConfig::default().with_scan_height(h))
                .unwrap()
                .rows()
        };
        assert_eq!(rows_of(1), 249..250);
        assert_eq!(rows_of(2), 248..250);
        assert_eq!(rows_of(3), 248..251);
        // cy on the far edge of the last row: an odd band would end past it.
        let edge = CameraIntrinsics { cy: 479.0, ..k };
        let band = |h| DepthToScan::new(&edge, &DepthToScanConfig::default().with_scan_height(h));
        assert_eq!(band(2).unwrap().rows(), 478..480);
        assert!(matches!(band(3), Err(DepthError::InvalidRows(_))));
        // depthimage_to_laserscan's own rows: trunc(cy − h/2) and refusal.
        let ros = |scan_height| {
            DepthToScan::new(
                &k,
                &DepthToScanConfig {
                    rows: ScanRows::Ros { scan_height },
                    ..DepthToScanConfig::default()
                },
            )
        };
        assert_eq!(ros(1).unwrap().rows(), 249..250);
        assert_eq!(ros(10).unwrap().rows(), 244..254);
        assert_eq!(ros(459).unwrap().rows(), 20..479);
        assert!(matches!(ros(480), Err(DepthError::InvalidRows(_))));
        assert!(matches!(ros(0), Err(DepthError::InvalidRows(_))));
    }

    /// The README's "depth2scan picks the image rows exactly as
    /// depthimage_to_laserscan does ... refused where the package refuses
    /// them", over every scan height of a 480-row image and principal
    /// points across it. The reference is the package's own rule, written
    /// here from its source: refuse when `scan_height/2 > cy` or
    /// `scan_height/2 > height − cy` (integer halving), else read rows
    /// `offset .. offset + scan_height` with `offset = (int)(cy −
    /// scan_height/2)`; sweeper also refuses the one case where those rows
    /// would run past the image, which the package would read out of bounds.
    #[test]
    fn ros_rows_are_depthimage_to_laserscans_for_every_scan_height() {
        let k = cam();
        let mut cys: Vec<f64> = (0..=96).map(|i| i as f64 * 4.99).collect();
        cys.extend([0.0, 0.5, 1.0, k.cy, 239.5, 240.0, 478.99, 479.0, 479.4]);
        let mut checked = 0;
        for cy in cys {
            let kc = CameraIntrinsics { cy, ..k };
            for h in 1..=480u32 {
                let half = (h / 2) as f64;
                let package = if half > cy || half > 480.0 - cy {
                    None
                } else {
                    let offset = (cy - half) as i64;
                    (offset + h as i64 <= 480).then_some(offset as u32..offset as u32 + h)
                };
                let cfg = DepthToScanConfig::default().with_scan_height(h);
                let ours = DepthToScan::new(&kc, &cfg).ok().map(|c| c.rows());
                assert_eq!(ours, package, "cy {cy}, scan_height {h}");
                checked += 1;
            }
        }
        assert_eq!(checked, 106 * 480);
    }

    #[test]
    fn flat_wall_at_an_angle_within_1_mm() {
        let k = cam();
        for (psi_deg, d) in [(0.0, 2.0), (20.0, 1.5), (-35.0, 3.2), (10.0, 5.5)] {
            let planes = [(f64::to_radians(psi_deg), d)];
            let img = render_planes(&k, &planes);
            for h in [1, 7, 480] {
                let cfg = DepthToScanConfig::default().with_centered_rows(h);
                let conv = DepthToScan::new(&k, &cfg).unwrap();
                let scan = conv.convert(&img).unwrap();
                let want = analytic(&k, &conv, &planes, cfg.range_min_m, cfg.range_max_m);
                assert_close(&scan, &want, 1e-3);
                // Every return lies on the wall line along one of its
                // beam's columns.
                for u in 0..640 {
                    let n = conv.column_beam(u).unwrap();
                    let r = scan.ranges[n] as f64;
                    assert!(r.is_finite());
                    let on_wall = (0..640)
                        .filter(|&c| conv.column_beam(c) == Some(n))
                        .any(|c| {
                            let theta = -((c as f64 - k.cx) / k.fx).atan();
                            (r * (theta - planes[0].0).cos() - d).abs() < 1e-3
                        });
                    assert!(on_wall, "beam {n} at {r} m is off the wall");
                }
            }
        }
    }

    #[test]
    fn kinect_presets_on_a_slanted_wall() {
        use crate::depth::{KinectResolution, KinectV1};
        for res in [KinectResolution::Vga, KinectResolution::Qvga] {
            let k = KinectV1::intrinsics(res);
            let cfg = KinectV1::scan_config();
            let planes = [(f64::to_radians(25.0), 2.5)];
            let img = render_planes(&k, &planes);
            let conv = DepthToScan::new(&k, &cfg).unwrap();
            let scan = conv.convert(&img).unwrap();
            // Symmetric principal point: the beams span ±28.5° less half a pixel.
            let half = ((k.width as f64 - 1.0) / 2.0 / k.fx).atan();
            assert!((scan.angle_max - half).abs() < 1e-12);
            assert!((scan.angle_min + half).abs() < 1e-12);
            assert!(half < 28.5f64.to_radians());
            assert_close(&scan, &analytic(&k, &conv, &planes, 0.8, 6.0), 1e-3);
        }
    }

    #[test]
    fn corner_within_1_mm_and_fewer_beams() {
        let k = cam();
        // A room corner: a wall 3 m ahead and a wall 1 m to the right.
        let planes = [(0.0, 3.0), (-std::f64::consts::FRAC_PI_2, 1.0)];
        let img = render_planes(&k, &planes);
        let cfg = DepthToScanConfig::default();
        let conv = DepthToScan::new(&k, &cfg).unwrap();
        let scan = depth_to_scan(&img, &k, &cfg).unwrap();
        assert_close(&scan, &analytic(&k, &conv, &planes, 0.45, 10.0), 1e-3);
        // The corner itself, at bearing −atan(1/3), is the farthest point
        // right of the optical axis.
        let far = (0..scan.ranges.len())
            .filter(|&i| scan.angle(i) < 0.0 && scan.ranges[i].is_finite())
            .max_by(|&a, &b| scan.ranges[a].total_cmp(&scan.ranges[b]))
            .unwrap();
        assert!((scan.angle(far) + (1.0f64 / 3.0).atan()).abs() < 2.0 * scan.angle_increment);
        assert!((scan.ranges[far] as f64 - 10f64.sqrt()).abs() < 2e-3);
        // With 100 beams each beam takes the nearest of its ~6 columns.
        let cfg100 = DepthToScanConfig {
            beams: Some(100),
            ..cfg
        };
        let conv100 = DepthToScan::new(&k, &cfg100).unwrap();
        let s100 = conv100.convert(&img).unwrap();
        assert_eq!(s100.ranges.len(), 100);
        assert!((s100.angle_increment - (s100.angle_max - s100.angle_min) / 99.0).abs() < 1e-15);
        assert_close(&s100, &analytic(&k, &conv100, &planes, 0.45, 10.0), 1e-3);
        assert!(s100.ranges.iter().all(|r| r.is_finite()));
    }

    #[test]
    fn holes_range_limits_and_nearest_row() {
        let k = cam();
        let planes = [(0.0, 2.0)];
        let mut img = render_planes(&k, &planes);
        let cfg = DepthToScanConfig::default().with_centered_rows(5);
        let conv = DepthToScan::new(&k, &cfg).unwrap();
        let rows = conv.rows();
        // Column 100: holes (0, NaN, −1, +∞) in every row used → no return
        // unless another column shares its beam.
        let holes = [0.0, f32::NAN, -1.0, f32::INFINITY, 0.0];
        for (v, &z) in rows.clone().zip(&holes) {
            img.set(100, v, z);
        }
        // Column 200: holes in all but one row → that row's value.
        for v in rows.clone().skip(1) {
            img.set(200, v, 0.0);
        }
        // Column 300: an obstacle at 1 m in one row wins; one at 0.3 m
        // (below range_min) in another row is ignored.
        img.set(300, rows.start + 2, 1.0);
        img.set(300, rows.start + 4, 0.3);
        // Column 400 and every column sharing its beam: beyond range_max in
        // every row → no return.
        let beam400 = conv.column_beam(400);
        for u in (0..640).filter(|&u| conv.column_beam(u) == beam400) {
            for v in rows.clone() {
                img.set(u, v, 12.0);
            }
        }
        let scan = conv.convert(&img).unwrap();
        let beam = |u| conv.column_beam(u).unwrap();
        let shared = |u: u32| (0..640).filter(|&c| beam(c) == beam(u)).count();
        assert_eq!(shared(100), 1);
        assert_eq!(scan.ranges[beam(100)], f32::INFINITY);
        let r200 = 2.0 * (1.0 + ((200.0 - k.cx) / k.fx).powi(2)).sqrt();
        assert!((scan.ranges[beam(200)] as f64 - r200).abs() < 1e-6);
        let r300 = (1.0 + ((300.0 - k.cx) / k.fx).powi(2)).sqrt();
        assert!((scan.ranges[beam(300)] as f64 - r300).abs() < 1e-6);
        assert_eq!(scan.ranges[beam(400)], f32::INFINITY);
        // Rows outside the band do not count.
        let mut img2 = render_planes(&k, &planes);
        img2.set(320, rows.end, 1.0);
        img2.set(320, rows.start - 1, 1.0);
        let s2 = conv.convert(&img2).unwrap();
        assert!(s2.ranges[beam(320)] > 1.9);
        // An empty image: every beam +∞.
        let empty = DepthImage::filled(640, 480, 0.0);
        assert!(conv
            .convert(&empty)
            .unwrap()
            .ranges
            .iter()
            .all(|r| *r == f32::INFINITY));
    }

    #[test]
    fn column_minima_kernels_agree_with_a_plain_loop() {
        // Pseudo-random depths with holes, negatives and infinities, on a
        // width that is not a multiple of the vector width, and row counts
        // that leave remainders after the four-row sweeps.
        let (w, h) = (37usize, 11usize);
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        let data: Vec<f32> = (0..w * h)
            .map(|_| match next() % 10 {
                0 => 0.0,
                1 => f32::NAN,
                2 => -1.5,
                3 => f32::INFINITY,
                _ => (next() % 8000) as f32 / 1000.0,
            })
            .collect();
        let lo: Vec<f32> = (0..w).map(|u| 0.3 + u as f32 * 0.05).collect();
        for rows in [0..h, 2..9, 3..4, 5..5] {
            let mut naive = vec![f32::INFINITY; w];
            for v in rows.clone() {
                for u in 0..w {
                    let z = data[v * w + u];
                    if z >= lo[u] && z < naive[u] {
                        naive[u] = z;
                    }
                }
            }
            let mut plain = vec![f32::INFINITY; w];
            column_minima_body(&mut plain, &lo, &data, w, rows.clone());
            let mut dispatched = vec![f32::INFINITY; w];
            column_minima(&mut dispatched, &lo, &data, w, rows.clone());
            assert_eq!(plain, naive, "rows {rows:?}");
            assert_eq!(dispatched, naive, "rows {rows:?}");
        }
    }

    /// A small deterministic generator (no test dependency needed).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) as u32
        }

        /// Uniform in lo..=hi (clamped to u16).
        fn mm_near(&mut self, centre: f64, spread: i64) -> u16 {
            let d = (self.next() as i64 % (2 * spread + 1)) - spread;
            (centre.round() as i64 + d).clamp(0, u16::MAX as i64) as u16
        }
    }

    /// Random millimetre images for `conv`: holes, uniform values, 65535,
    /// and values within a few mm of 0.8 m, 6 m, each column's threshold
    /// and each column's range_min / range_max boundaries.
    fn random_mm(conv: &DepthToScan, rng: &mut Lcg) -> DepthImageMm {
        let (w, h) = (conv.camera.width, conv.camera.height);
        let mut img = DepthImageMm::filled(w, h, 0);
        for v in 0..h {
            for u in 0..w {
                let c = u as usize;
                let k = conv.col_k[c];
                let mm = match rng.next() % 12 {
                    0 | 1 => 0,
                    2 => (rng.next() % 65536) as u16,
                    3 => u16::MAX - (rng.next() % 2) as u16,
                    4 => rng.mm_near(800.0, 3),
                    5 => rng.mm_near(6000.0, 3),
                    6 | 7 => rng.mm_near(conv.col_mm_min[c] as f64, 2),
                    8 => rng.mm_near(conv.range_min_m / k * 1000.0, 2),
                    9 | 10 => rng.mm_near(conv.range_max_m / k * 1000.0, 2),
                    _ => (rng.next() % 7000) as u16,
                };
                img.set(u, v, mm);
            }
        }
        img
    }

    fn assert_same_scan_bits(a: &LaserScan, b: &LaserScan, what: &str) {
        assert_eq!(a.angle_min.to_bits(), b.angle_min.to_bits(), "{what}");
        assert_eq!(a.angle_max.to_bits(), b.angle_max.to_bits(), "{what}");
        assert_eq!(a.angle_increment.to_bits(), b.angle_increment.to_bits());
        assert_eq!(a.range_min.to_bits(), b.range_min.to_bits(), "{what}");
        assert_eq!(a.range_max.to_bits(), b.range_max.to_bits(), "{what}");
        assert_eq!(a.ranges.len(), b.ranges.len(), "{what}");
        for (i, (x, y)) in a.ranges.iter().zip(&b.ranges).enumerate() {
            assert_eq!(x.to_bits(), y.to_bits(), "{what}: beam {i}: {x} vs {y}");
        }
    }

    #[test]
    fn mm_thresholds_are_exact() {
        let k = cam();
        for (rmin, rmax) in [
            (0.8, 6.0),
            (0.45, 10.0),
            (0.0, 2.0),
            (1e-4, 3.0),
            (65.6, 80.0),
        ] {
            let cfg = DepthToScanConfig {
                range_min_m: rmin,
                range_max_m: rmax,
                ..DepthToScanConfig::default()
            };
            let conv = DepthToScan::new(&k, &cfg).unwrap();
            for u in 0..640 {
                let (zmin, t) = (conv.col_zmin[u], conv.col_mm_min[u]);
                match mm_threshold(zmin) {
                    Some(t2) => {
                        assert_eq!(t, t2);
                        assert!(t >= 1 && mm_to_m(t) >= zmin);
                        assert!(t == 1 || mm_to_m(t - 1) < zmin, "column {u}");
                    }
                    None => {
                        assert!(mm_to_m(u16::MAX) < zmin);
                        assert_eq!(t, u16::MAX);
                        assert!(!conv.col_mm_max_counts[u]);
                    }
                }
            }
        }
        // Every u16 against a ladder of thresholds, by brute force.
        for zmin in [
            f32::from_bits(1),
            1e-4,
            0.0005,
            0.0015,
            0.8,
            0.80049,
            6.0,
            65.535,
            65.5351,
        ] {
            let brute = (1..=u16::MAX).find(|&mm| mm_to_m(mm) >= zmin);
            assert_eq!(mm_threshold(zmin), brute, "{zmin}");
        }
    }

    #[test]
    fn u16_column_minima_kernels_agree_with_a_plain_loop() {
        let (w, h) = (53usize, 13usize);
        let mut rng = Lcg(99);
        let data: Vec<u16> = (0..w * h)
            .map(|_| match rng.next() % 6 {
                0 => 0,
                1 => u16::MAX,
                _ => (rng.next() % 9000) as u16,
            })
            .collect();
        let lo: Vec<u16> = (0..w).map(|u| 1 + u as u16 * 97).collect();
        for rows in [0..h, 2..9, 3..4, 5..5, 1..12] {
            let mut naive = vec![u16::MAX; w];
            for v in rows.clone() {
                for u in 0..w {
                    let z = data[v * w + u];
                    if z >= lo[u] && z < naive[u] {
                        naive[u] = z;
                    }
                }
            }
            let mut plain = vec![u16::MAX; w];
            column_minima_body(&mut plain, &lo, &data, w, rows.clone());
            let mut dispatched = vec![u16::MAX; w];
            column_minima(&mut dispatched, &lo, &data, w, rows.clone());
            assert_eq!(plain, naive, "rows {rows:?}");
            assert_eq!(dispatched, naive, "rows {rows:?}");
        }
    }

    #[test]
    fn convert_mm_is_convert_of_to_metres_bit_for_bit() {
        // Small cameras (many images) and the full TUM camera.
        let small = CameraIntrinsics::new(37, 11, 30.0, 30.5, 20.3, 4.7).unwrap();
        let tiny = CameraIntrinsics::new(5, 3, 4.0, 4.0, 1.1, 1.2).unwrap();
        let full = cam();
        let rows_for = |h: u32| {
            vec![
                ScanRows::Centered { scan_height: 1 },
                ScanRows::Centered { scan_height: h },
                ScanRows::Centered {
                    scan_height: (h / 2).max(1),
                },
                ScanRows::Ros { scan_height: 1 },
                ScanRows::Ros {
                    scan_height: (h / 3).max(1),
                },
                ScanRows::Band {
                    first_row: 0,
                    rows: h,
                },
                ScanRows::Band {
                    first_row: h / 3,
                    rows: 3.min(h - h / 3),
                },
                ScanRows::Band {
                    first_row: h - 1,
                    rows: 1,
                },
            ]
        };
        let limits = [
            (0.8, 6.0),
            (0.45, 10.0),
            (0.0, 2.0),
            (0.3, 70.0),
            (0.5, 200.0),
        ];
        let mut rng = Lcg(2026);
        let mut compared = 0usize;
        let mut returns = 0usize;
        for (camera, images) in [(tiny, 40), (small, 12), (full, 1)] {
            let w = camera.width as usize;
            for rows in rows_for(camera.height) {
                for beams in [None, Some(2), Some(w / 3 + 2), Some(3 * w)] {
                    for (rmin, rmax) in limits {
                        let cfg = DepthToScanConfig {
                            range_min_m: rmin,
                            range_max_m: rmax,
                            rows,
                            beams,
                        };
                        let Ok(conv) = DepthToScan::new(&camera, &cfg) else {
                            // Only ROS row choices may be refused here.
                            assert!(matches!(rows, ScanRows::Ros { .. }));
                            continue;
                        };
                        let mut scan_mm = conv.empty_scan();
                        for _ in 0..images {
                            let img = random_mm(&conv, &mut rng);
                            let want = conv.convert(&img.to_metres()).unwrap();
                            let got = conv.convert_mm(&img).unwrap();
                            assert_same_scan_bits(&got, &want, &format!("{cfg:?}"));
                            // The reusing form, with a dirty buffer.
                            scan_mm.ranges.iter_mut().for_each(|r| *r = 0.5);
                            conv.convert_mm_into(&img, &mut scan_mm).unwrap();
                            assert_same_scan_bits(&scan_mm, &want, "convert_mm_into");
                            compared += 1;
                            returns += want.ranges.iter().filter(|r| r.is_finite()).count();
                        }
                    }
                }
            }
        }
        // The test exercises real returns, not empty scans.
        assert!(compared > 1000, "{compared}");
        assert!(
            returns > 10 * compared,
            "{returns} returns in {compared} scans"
        );
    }

    #[test]
    fn convert_mm_edge_cases() {
        let k = CameraIntrinsics::new(4, 3, 500.0, 500.0, 0.5, 1.0).unwrap();
        let band = |rmin, rmax| DepthToScanConfig {
            range_min_m: rmin,
            range_max_m: rmax,
            rows: ScanRows::Band {
                first_row: 0,
                rows: 3,
            },
            beams: None,
        };
        let check = |cfg: &DepthToScanConfig, img: &DepthImageMm| {
            let conv = DepthToScan::new(&k, cfg).unwrap();
            let got = conv.convert_mm(img).unwrap();
            let want = conv.convert(&img.to_metres()).unwrap();
            assert_same_scan_bits(&got, &want, &format!("{cfg:?} {:?}", img.data()));
            got
        };
        // 65535 mm (the pass-1 "nothing" value) as a real return when
        // range_max allows it, and ignored when it does not.
        let mut img = DepthImageMm::filled(4, 3, 0);
        img.set(1, 2, u16::MAX);
        img.set(2, 0, u16::MAX);
        img.set(2, 1, 3000);
        let far = check(&band(0.5, 100.0), &img);
        let conv = DepthToScan::new(&k, &band(0.5, 100.0)).unwrap();
        let b1 = conv.column_beam(1).unwrap();
        assert!((far.ranges[b1] - 65.535).abs() < 1e-3, "{}", far.ranges[b1]);
        let b2 = conv.column_beam(2).unwrap();
        assert!((far.ranges[b2] - 3.0).abs() < 1e-3);
        let near = check(&band(0.5, 10.0), &img);
        assert_eq!(near.ranges[b1], f32::INFINITY);
        // A range_min no u16 reaches: nothing, not 65535.
        assert!(check(&band(66.0, 100.0), &img)
            .ranges
            .iter()
            .all(|r| *r == f32::INFINITY));
        // The exact-column path: range_min a hair above 1 m · k of column
        // 1, so 1000 mm passes the rounded-down threshold but is out of
        // range and the farther 1500 mm pixel is the return.
        let k1 = DepthToScan::new(&k, &band(0.5, 10.0)).unwrap().col_k[1];
        let rmin = k1 * (1.0 + 1e-9);
        let conv = DepthToScan::new(&k, &band(rmin, 10.0)).unwrap();
        assert_eq!(conv.col_mm_min[1], 1000);
        let mut img = DepthImageMm::filled(4, 3, 0);
        img.set(1, 0, 1000);
        img.set(1, 2, 1500);
        let s = check(&band(rmin, 10.0), &img);
        assert_eq!(
            s.ranges[conv.column_beam(1).unwrap()],
            (1.5f32 as f64 * k1) as f32
        );
        // Empty and all-holes images.
        assert!(check(&band(0.0, 5.0), &DepthImageMm::filled(4, 3, 0))
            .ranges
            .iter()
            .all(|r| *r == f32::INFINITY));
        check(&band(0.0, 5.0), &DepthImageMm::filled(4, 3, 1));
    }

    #[test]
    fn convert_mm_size_mismatch_is_the_same_error() {
        let k = cam();
        let conv = DepthToScan::new(&k, &DepthToScanConfig::default()).unwrap();
        for (w, h) in [(320, 240), (640, 479), (641, 480), (0, 0)] {
            let img = DepthImageMm::filled(w, h, 1000);
            let e_mm = conv.convert_mm(&img).unwrap_err();
            let e_m = conv.convert(&img.to_metres()).unwrap_err();
            assert!(matches!(
                e_mm,
                DepthError::SizeMismatch {
                    image_width,
                    image_height,
                    camera_width: 640,
                    camera_height: 480,
                } if (image_width, image_height) == (w, h)
            ));
            assert_eq!(e_mm.to_string(), e_m.to_string());
            let mut scan = conv.empty_scan();
            assert!(conv.convert_mm_into(&img, &mut scan).is_err());
        }
    }

    #[test]
    fn cached_depth_to_scan_follows_camera_and_config() {
        let k = cam();
        let img = render_planes(&k, &[(0.3, 2.0), (-1.2, 1.0)]);
        let a = DepthToScanConfig::default();
        let b = DepthToScanConfig {
            beams: Some(50),
            range_max_m: 2.5,
            ..a.with_centered_rows(30)
        };
        let mut k2 = k;
        k2.fx = 480.0;
        for (cam, cfg) in [(k, a), (k, b), (k, a), (k2, a), (k, a)] {
            let fresh = DepthToScan::new(&cam, &cfg).unwrap().convert(&img).unwrap();
            assert_eq!(depth_to_scan(&img, &cam, &cfg).unwrap(), fresh);
        }
        let mut bad = k;
        bad.fy = -1.0;
        assert!(depth_to_scan(&img, &bad, &a).is_err());
        assert!(depth_to_scan(&img, &k, &a).is_ok());
    }

    #[test]
    fn range_min_edge_is_exact() {
        // A depth whose range rounds just below range_min must not hide a
        // valid farther pixel in the same column.
        let k = CameraIntrinsics::new(2, 2, 500.0, 500.0, 0.5, 0.5).unwrap();
        let kcol = (1.0f64 + (0.5f64 / 500.0).powi(2)).sqrt();
        let rmin = 1.0;
        // The largest depth whose range (in f64) falls strictly below
        // range_min: the case the test is about, asserted rather than
        // assumed.
        let mut z_edge = f32_at_or_below(rmin / kcol);
        while z_edge as f64 * kcol >= rmin {
            z_edge = f32::from_bits(z_edge.to_bits() - 1);
        }
        assert!(z_edge as f64 * kcol < rmin);
        let cfg = DepthToScanConfig {
            range_min_m: rmin,
            range_max_m: 5.0,
            rows: ScanRows::Band {
                first_row: 0,
                rows: 2,
            },
            beams: None,
        };
        let img = DepthImage::new(2, 2, vec![z_edge, z_edge, 2.0, 2.0]).unwrap();
        let scan = depth_to_scan(&img, &k, &cfg).unwrap();
        // The edge pixel is dropped and the farther one (2 m) is the beam.
        let want = (2.0 * kcol) as f32;
        assert_eq!(scan.ranges, vec![want, want]);
        for r in &scan.ranges {
            assert!(*r as f64 >= rmin);
        }
    }

    #[test]
    fn bad_configurations_are_typed_errors() {
        let k = cam();
        let d = DepthToScanConfig::default();
        let err = |cfg: DepthToScanConfig| DepthToScan::new(&k, &cfg).unwrap_err();
        assert!(matches!(
            err(d.with_scan_height(481)),
            DepthError::ScanHeightTooLarge { .. }
        ));
        assert!(matches!(
            err(d.with_scan_height(0)),
            DepthError::InvalidRows(_)
        ));
        let band = |first_row, rows| DepthToScanConfig {
            rows: ScanRows::Band { first_row, rows },
            ..d
        };
        assert!(matches!(err(band(470, 11)), DepthError::InvalidRows(_)));
        assert!(matches!(err(band(u32::MAX, 2)), DepthError::InvalidRows(_)));
        assert!(DepthToScan::new(&k, &band(470, 10)).is_ok());
        for (lo, hi) in [
            (-1.0, 5.0),
            (3.0, 2.0),
            (f64::NAN, 5.0),
            (0.5, f64::INFINITY),
        ] {
            let cfg = DepthToScanConfig {
                range_min_m: lo,
                range_max_m: hi,
                ..d
            };
            assert!(matches!(err(cfg), DepthError::InvalidRangeLimits { .. }));
        }
        for beams in [0, 1, MAX_BEAMS + 1] {
            let cfg = DepthToScanConfig {
                beams: Some(beams),
                ..d
            };
            assert!(matches!(err(cfg), DepthError::BeamCount(_)));
        }
        let mut bad = k;
        bad.fx = 0.0;
        assert!(matches!(
            DepthToScan::new(&bad, &d),
            Err(DepthError::InvalidIntrinsics(_))
        ));
        bad.fx = f64::NAN;
        assert!(DepthToScan::new(&bad, &d).is_err());
        let mut off = k;
        off.cy = 900.0;
        assert!(matches!(
            DepthToScan::new(&off, &d),
            Err(DepthError::InvalidRows(_))
        ));
        let small = DepthImage::filled(320, 240, 1.0);
        assert!(matches!(
            depth_to_scan(&small, &k, &d),
            Err(DepthError::SizeMismatch { .. })
        ));
    }
}
