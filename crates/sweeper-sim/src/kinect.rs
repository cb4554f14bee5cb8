//! The simulated Kinect v1: a depth image rendered from the 2D world
//! extruded to its obstacles' heights, then turned into a scan by the same
//! [`DepthToScan`] the robot runs.
//!
//! # Rendering
//! The camera looks horizontally (no pitch, as depthimage_to_laserscan
//! assumes). All pixels of image column u lie in one vertical plane, so one
//! 2D ray per column finds everything the column can see: the ray is walked
//! through the grid (the crate's one ray walk), and each run of crossed cells
//! with one extent becomes a *solid* spanning depths [z_in, z_out]. Row v
//! looks along slope s = (v − cy)/fy, its ray at height h − s·z at depth z
//! (h: the optical centre's height). A pixel sees, in the solids' order, the
//! first of: the floor (s > 0, at z = h/s) if it comes before the solid; the
//! solid's face (its height at z_in lies within the extent); its top (met
//! from above inside [z_in, z_out]: z = (h − top)/s); its underside (met from
//! below: z = (h − bottom)/s). Past the last solid it sees the floor or
//! nothing. Depth is along the optical axis (z), as a depth image stores it;
//! depths outside the camera's range are no data. The walk of a column ends
//! at a solid that every rendered row would meet as a face.
//!
//! # The image: millimetres or metres
//! With the millimetre rounding (the `low`, `kobuki` and `high` presets) the
//! image is 16-bit millimetres, 0 = no data (ROS 16UC1, what the Kinect's
//! OpenNI driver publishes), and the scan comes from it through
//! sweeper-sense's `DepthToScan::convert_mm_into`, as depthimage_to_laserscan
//! converts a 16UC1 image. Otherwise (no noise, or noise kept in metres) the
//! image is f32 metres. [`Kinect::image`] says which one the last frame has.
//!
//! # Noise
//! Nguyen et al. 2012's axial σ(z) = 0.0012 + 0.0019(z − 0.4)² m, dropout,
//! optionally the Kinect's disparity steps, and the millimetre rounding,
//! drawn per pixel from a stream keyed by (seed, frame, pixel), so a pixel's
//! noise does not depend on which other pixels were rendered. Nguyen fitted
//! σ(z) to the camera's output, steps and rounding included, so the Gaussian
//! drawn before them is narrowed by their spread (Sheppard's correction:
//! σ_g² = σ² − Δ(z)²/12 − (1 mm)²/12, Δ(z) the disparity step at z) and the
//! output's spread is σ(z) (tested).
//!
//! # Rows rendered
//! [`KinectRender::ScanRows`] (the default) renders only the rows the scan
//! conversion reads and leaves the rest as no data; [`KinectRender::Full`]
//! renders the whole 640×480 image. The scan is bit-identical either way
//! (tested). The full image is a reference for what the camera sees and is
//! slower (milliseconds per frame); nothing downstream of the scan reads it.

use crate::depth_sampler::{frame_key, DepthSampler, PixelStream};
use crate::noise::DepthNoise;
use crate::raycast::{walk_hits, CellCrossing, RayStart};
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

/// A run of crossed cells with one extent, as depths along the optical axis.
#[derive(Debug, Clone, Copy)]
struct Solid {
    z_in: f64,
    z_out: f64,
    bottom_m: f64,
    top_m: f64,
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
    /// Rows rendered.
    rows: std::ops::Range<u32>,
    /// Per row: (v − cy)/fy.
    row_slope: Vec<f64>,
    /// Per column: (cos, sin) of the bearing offset, and the factor k with
    /// distance along the column's 2D ray = k · depth.
    col_dir: Vec<(f64, f64)>,
    col_k: Vec<f64>,
    /// Nearest and farthest depth the camera reports.
    z_min: f64,
    z_max: f64,
    /// The walk's crossings of one column.
    hits: Vec<(CellCrossing, Extent)>,
    /// Every column's solids, column u's at `solids[col_start[u]..col_start[u + 1]]`.
    solids: Vec<Solid>,
    col_start: Vec<usize>,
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
        let row_slope = (0..h).map(|v| (v as f64 - cam.cy) / cam.fy).collect();
        let col_dir = (0..w)
            .map(|u| {
                let a = -((u as f64 - cam.cx) / cam.fx).atan();
                (a.cos(), a.sin())
            })
            .collect();
        let col_k = (0..w)
            .map(|u| (u as f64 - cam.cx) / cam.fx)
            .map(|x| (1.0 + x * x).sqrt())
            .collect();
        Ok(Kinect {
            image: DepthImage::filled(w, h, 0.0),
            image_mm: DepthImageMm::filled(w, h, 0),
            in_mm: false,
            converter,
            rows,
            row_slope,
            col_dir,
            col_k,
            z_min: config.scan.range_min_m.min(KinectV1::RANGE_MIN_M),
            z_max: config.scan.range_max_m.max(KinectV1::RANGE_MAX_M),
            hits: Vec::new(),
            solids: Vec::new(),
            col_start: Vec::new(),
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

    /// Renders frame number `frame` from robot pose `robot` into the image
    /// (module doc): every column's solids first, then the rendered rows.
    pub fn render(&mut self, world: &World, robot: &Pose2, noise: &DepthNoise, frame: u64) {
        let pose = robot.compose(&self.config.offset);
        self.trace_columns(world, &pose);
        if self.sampler.as_ref().map(|s| &s.noise) != Some(noise) {
            self.sampler = Some(DepthSampler::new(*noise, self.z_min, self.z_max));
        }
        let Some(sampler) = self.sampler.as_ref() else {
            return;
        };
        let noisy = sampler.is_noisy();
        self.in_mm = noisy && noise.quantize_mm;
        let hc = self.config.height_m;
        let w = self.config.camera.width as usize;
        let key = frame_key(self.seed, frame);
        let (data, data_mm) = (self.image.data_mut(), self.image_mm.data_mut());
        for v in self.rows.start as usize..self.rows.end as usize {
            let s = self.row_slope[v];
            for u in 0..w {
                let i = v * w + u;
                let solids = &self.solids[self.col_start[u]..self.col_start[u + 1]];
                let z = pixel_depth(solids, s, hc).filter(|&z| sampler.in_range(z));
                let d = match z {
                    Some(z) if noisy => sampler.sample(z, &mut PixelStream::new(key, i as u64)),
                    z => z,
                };
                if self.in_mm {
                    if let Some(out) = data_mm.get_mut(i) {
                        *out = d.and_then(|d| sampler.to_mm(d)).unwrap_or(0);
                    }
                } else if let Some(out) = data.get_mut(i) {
                    *out = d.map_or(0.0, |d| d as f32);
                }
            }
        }
    }

    /// Walks every column's ray from the camera pose `pose` and keeps its
    /// solids.
    fn trace_columns(&mut self, world: &World, pose: &Pose2) {
        let hc = self.config.height_m;
        let (r0, r1) = (self.rows.start as usize, self.rows.end as usize);
        // A solid whose extent covers every rendered row's height at any
        // depth the rays reach ends a column: every row meets its face
        // (rows' heights are hc − slope·z, extreme at the farthest depth;
        // margins keep the test on the safe side).
        let z_far = self.z_max + 0.2;
        let (s_lo, s_hi) = match (self.row_slope.get(r0), r1.checked_sub(1)) {
            (Some(&a), Some(l)) => (a, self.row_slope.get(l).copied().unwrap_or(a)),
            _ => (0.0, 0.0),
        };
        let band_bottom = (hc - s_hi * z_far).min(hc).max(0.0) - 1e-6;
        let band_top = (hc - s_lo * z_far).max(hc) + 1e-6;
        let stop =
            |e: &Extent| f64::from(e.bottom_m) <= band_bottom && f64::from(e.top_m) >= band_top;
        let (syaw, cyaw) = pose.yaw.sin_cos();
        self.solids.clear();
        self.col_start.clear();
        let from = RayStart::new(world, (pose.x, pose.y));
        for (&(ca, sa), &k) in self.col_dir.iter().zip(&self.col_k) {
            self.col_start.push(self.solids.len());
            // The column's heading is the yaw plus its bearing offset.
            let dir = (cyaw * ca - syaw * sa, syaw * ca + cyaw * sa);
            self.hits.clear();
            let max_m = self.z_max * k + 0.1;
            walk_hits(world, &from, dir, max_m, stop, true, &mut self.hits);
            // Crossings join into one solid when they meet within 1e-9 m of
            // depth and hold the same extent.
            let mut last: Option<(Extent, f64, f64)> = None;
            for &(c, e) in &self.hits {
                match &mut last {
                    Some((le, _, out)) if *le == e && (c.enter_m - *out).abs() <= 1e-9 * k => {
                        *out = c.exit_m
                    }
                    _ => {
                        if let Some(l) = last {
                            self.solids.push(solid(l, k));
                        }
                        last = Some((e, c.enter_m, c.exit_m));
                    }
                }
            }
            if let Some(l) = last {
                self.solids.push(solid(l, k));
            }
        }
        self.col_start.push(self.solids.len());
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

/// A solid from its extent and its distances along a column's ray (m),
/// with k = distance / depth for the column.
fn solid((e, in_m, out_m): (Extent, f64, f64), k: f64) -> Solid {
    Solid {
        z_in: in_m / k,
        z_out: out_m.max(in_m) / k,
        bottom_m: f64::from(e.bottom_m),
        top_m: f64::from(e.top_m),
    }
}

/// The noise-free depth a pixel of slope `s` sees through its column's
/// `solids`, with the optical centre `hc` above the floor (module doc);
/// None: nothing.
fn pixel_depth(solids: &[Solid], s: f64, hc: f64) -> Option<f64> {
    for o in solids {
        if s > 0.0 && s * o.z_in > hc {
            // The row met the floor before this solid.
            break;
        }
        if o.z_in <= 0.0 {
            // The camera stands in this cell: inside the obstacle it sees nothing.
            if o.bottom_m <= hc && hc <= o.top_m {
                return None;
            }
            continue;
        }
        let h_in = hc - s * o.z_in;
        if o.bottom_m <= h_in && h_in <= o.top_m {
            return Some(o.z_in);
        }
        if h_in > o.top_m && s > 0.0 && hc - o.top_m <= s * o.z_out {
            return Some((hc - o.top_m) / s);
        }
        if h_in < o.bottom_m && s < 0.0 && hc - o.bottom_m >= s * o.z_out {
            return Some((hc - o.bottom_m) / s);
        }
    }
    (s > 0.0).then(|| hc / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pixel_sees_the_floor_a_face_a_top_and_an_underside() {
        let hc = 0.3;
        // A table top [0.7, 0.75] m high from 2 to 3 m, then a wall at 5 m.
        let top = Solid {
            z_in: 2.0,
            z_out: 3.0,
            bottom_m: 0.7,
            top_m: 0.75,
        };
        let wall = Solid {
            z_in: 5.0,
            z_out: 5.05,
            bottom_m: 0.0,
            top_m: f64::INFINITY,
        };
        let solids = [top, wall];
        // Level: under the table, to the wall.
        assert_eq!(pixel_depth(&solids, 0.0, hc), Some(5.0));
        // Down steeply: the floor at hc/s.
        assert_eq!(pixel_depth(&solids, 0.5, hc), Some(0.6));
        // Up at 0.15: at 2 m the row is at 0.6 (under the table), and meets
        // the underside (0.7) within [2, 3] m, at z = 0.4 / 0.15.
        let z = pixel_depth(&solids, -0.15, hc).unwrap();
        assert!((z - 0.4 / 0.15).abs() < 1e-12, "{z}");
        // Up at 0.21: the face at 2 m is at 0.72, inside the top slab.
        assert_eq!(pixel_depth(&solids, -0.21, hc), Some(2.0));
        // Up steeply: over the table, to the wall.
        assert_eq!(pixel_depth(&solids, -0.3, hc), Some(5.0));
        // A camera above a low block looks down on its top.
        let block = Solid {
            z_in: 1.0,
            z_out: 2.0,
            bottom_m: 0.0,
            top_m: 0.1,
        };
        let z = pixel_depth(&[block], 0.15, hc).unwrap();
        assert!((z - 0.2 / 0.15).abs() < 1e-12, "{z}");
        // Nothing ahead and looking up: no data.
        assert_eq!(pixel_depth(&[], -0.1, hc), None);
    }
}
