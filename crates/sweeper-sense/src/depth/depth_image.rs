//! A depth image in metres.

use super::error::DepthError;

/// A depth image: `width`×`height` depths in metres along the optical axis
/// (the z of the camera frame, not the ray length), row-major with row 0 at
/// the top, as a camera or renderer delivers it.
///
/// No data is 0 or NaN (OpenNI / ROS convention); +∞ means "nothing within
/// range" and is treated like no data by the conversion, as are negative values.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    width: u32,
    height: u32,
    data_m: Vec<f32>,
}

impl DepthImage {
    /// Wraps row-major depths in metres; `data_m.len()` must be width·height.
    pub fn new(width: u32, height: u32, data_m: Vec<f32>) -> Result<Self, DepthError> {
        let expected = width as usize * height as usize;
        if data_m.len() != expected {
            return Err(DepthError::DataLength {
                got: data_m.len(),
                expected,
                width,
                height,
            });
        }
        Ok(Self {
            width,
            height,
            data_m,
        })
    }

    /// An image with every pixel at `depth_m`.
    pub fn filled(width: u32, height: u32, depth_m: f32) -> Self {
        Self {
            width,
            height,
            data_m: vec![depth_m; width as usize * height as usize],
        }
    }

    /// Converts raw 16-bit depths: metres = raw / `units_per_m`, 0 stays 0
    /// (no data). Kinect/OpenNI images count millimetres (1000 per metre),
    /// TUM RGB-D images 5000 per metre.
    pub fn from_u16(
        width: u32,
        height: u32,
        raw: &[u16],
        units_per_m: f64,
    ) -> Result<Self, DepthError> {
        if !(units_per_m.is_finite() && units_per_m > 0.0) {
            return Err(DepthError::InvalidDepthScale(units_per_m));
        }
        let expected = width as usize * height as usize;
        if raw.len() != expected {
            return Err(DepthError::DataLength {
                got: raw.len(),
                expected,
                width,
                height,
            });
        }
        Ok(Self::from_u16_trusted(width, height, raw, units_per_m))
    }

    /// [`Self::from_u16`] for callers that guarantee `raw.len()` =
    /// width·height and a finite positive scale (e.g. a `DepthImageMm`).
    pub(crate) fn from_u16_trusted(width: u32, height: u32, raw: &[u16], units_per_m: f64) -> Self {
        debug_assert_eq!(raw.len(), width as usize * height as usize);
        let mut data_m = Vec::with_capacity(raw.len());
        scale_u16(&mut data_m, raw, units_per_m);
        Self {
            width,
            height,
            data_m,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// All depths, row-major, metres.
    pub fn data(&self) -> &[f32] {
        &self.data_m
    }

    /// All depths, mutable (for renderers filling the image in place).
    pub fn data_mut(&mut self) -> &mut [f32] {
        &mut self.data_m
    }

    /// Row `v` (0 = top), or `None` outside the image.
    pub fn row(&self, v: u32) -> Option<&[f32]> {
        self.data_m.get(row_range(self.width, self.height, v)?)
    }

    /// Depth at column `u`, row `v`, or `None` outside the image.
    pub fn get(&self, u: u32, v: u32) -> Option<f32> {
        self.data_m
            .get(pixel_index(self.width, self.height, u, v)?)
            .copied()
    }

    /// Sets the depth at (u, v); returns false (and changes nothing) outside
    /// the image.
    pub fn set(&mut self, u: u32, v: u32, depth_m: f32) -> bool {
        let i = pixel_index(self.width, self.height, u, v);
        match i.and_then(|i| self.data_m.get_mut(i)) {
            Some(p) => {
                *p = depth_m;
                true
            }
            None => false,
        }
    }

    /// True for a usable measurement: finite and > 0.
    #[inline]
    pub fn is_valid_depth(depth_m: f32) -> bool {
        depth_m.is_finite() && depth_m > 0.0
    }

    /// Number of pixels with a usable measurement.
    pub fn valid_count(&self) -> usize {
        self.data_m
            .iter()
            .filter(|&&d| Self::is_valid_depth(d))
            .count()
    }
}

/// The index range of row `v` in a row-major `width`×`height` image, or
/// `None` outside it (shared by the metre and millimetre images).
pub(crate) fn row_range(width: u32, height: u32, v: u32) -> Option<std::ops::Range<usize>> {
    if v >= height {
        return None;
    }
    let w = width as usize;
    let start = v as usize * w;
    Some(start..start + w)
}

/// The index of pixel (u, v) in a row-major `width`×`height` image, or
/// `None` outside it.
pub(crate) fn pixel_index(width: u32, height: u32, u: u32, v: u32) -> Option<usize> {
    (u < width && v < height).then(|| v as usize * width as usize + u as usize)
}

/// Appends raw[i]/scale to `out`, rounded once to f32: every u16 is exact in
/// f32, so when the scale is too (1000, 5000, …) one f32 division is the
/// correctly rounded quotient; other scales divide in f64.
fn scale_u16(out: &mut Vec<f32>, raw: &[u16], scale: f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above), the only
            // requirement of calling a `target_feature(enable = "avx2")` fn.
            unsafe { scale_u16_avx2(out, raw, scale) };
            return;
        }
    }
    scale_u16_body(out, raw, scale);
}

/// [`scale_u16_body`] compiled for AVX2 (8 divisions per instruction).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn scale_u16_avx2(out: &mut Vec<f32>, raw: &[u16], scale: f64) {
    scale_u16_body(out, raw, scale);
}

#[inline(always)]
fn scale_u16_body(out: &mut Vec<f32>, raw: &[u16], scale: f64) {
    let s32 = scale as f32;
    if s32 as f64 == scale {
        out.extend(raw.iter().map(|&d| d as f32 / s32));
    } else {
        out.extend(raw.iter().map(|&d| (d as f64 / scale) as f32));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u16_scaling_is_the_correctly_rounded_quotient() {
        let all: Vec<u16> = (0..=u16::MAX).collect();
        for scale in [1000.0f64, 5000.0, 1.0, 4096.0, 1234.5678] {
            let d = DepthImage::from_u16(256, 256, &all, scale).unwrap();
            let exact = scale as f32 as f64 == scale;
            for (&raw, &z) in all.iter().zip(d.data()) {
                // f32 division of exact operands rounds once.
                let want = if exact {
                    raw as f32 / scale as f32
                } else {
                    (raw as f64 / scale) as f32
                };
                assert_eq!(z, want, "{raw} / {scale}");
            }
            let mut plain = Vec::new();
            scale_u16_body(&mut plain, &all, scale);
            assert_eq!(plain, d.data());
            // f64 division rounded to f32 agrees too (no double-rounding
            // case among 16-bit quotients at these scales).
            for (&raw, &z) in all.iter().zip(d.data()) {
                assert_eq!(z, (raw as f64 / scale) as f32, "{raw} / {scale}");
            }
        }
    }

    #[test]
    fn construction_checks_sizes_and_scale() {
        assert!(DepthImage::new(3, 2, vec![0.0; 5]).is_err());
        assert!(DepthImage::from_u16(2, 1, &[0, 5000], 0.0).is_err());
        assert!(DepthImage::from_u16(2, 1, &[0, 5000], f64::NAN).is_err());
        let d = DepthImage::from_u16(2, 1, &[0, 5000], 5000.0).unwrap();
        assert_eq!(d.data(), &[0.0, 1.0]);
        assert_eq!(d.valid_count(), 1);
        assert_eq!(d.get(1, 0), Some(1.0));
        assert_eq!(d.get(2, 0), None);
        assert_eq!(d.get(0, 1), None);
        let mut d = d;
        assert!(d.set(0, 0, 2.5));
        assert!(!d.set(0, 1, 2.5));
        assert_eq!(d.row(0), Some(&[2.5, 1.0][..]));
    }
}
