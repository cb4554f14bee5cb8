//! A depth image in 16-bit millimetres (ROS `16UC1`).

use super::depth_image::{pixel_index, row_range, DepthImage};
use super::error::DepthError;

/// Millimetres → metres: `mm as f32 / 1000.0`, one IEEE division of exact
/// operands, so the result is the correctly rounded quotient (0 stays 0 = no
/// data). This is THE conversion used everywhere a millimetre depth becomes
/// metres: [`DepthImageMm::to_metres`], [`DepthImage::from_u16`] with 1000
/// units per metre, and [`super::DepthToScan::convert_mm`]. It is monotone
/// (a ≤ b ⇒ mm_to_m(a) ≤ mm_to_m(b)), which the scan conversion relies on.
#[inline(always)]
pub fn mm_to_m(mm: u16) -> f32 {
    mm as f32 / 1000.0
}

/// A depth image as the Kinect v1's OpenNI driver publishes it (ROS
/// `sensor_msgs/Image` encoding `16UC1`): `width`×`height` unsigned 16-bit
/// depths in millimetres along the optical axis (the z of the camera frame),
/// row-major with row 0 at the top; 0 = no data.
///
/// Half the memory of [`DepthImage`] and integer arithmetic for renderers;
/// [`super::DepthToScan::convert_mm`] turns it into a scan without converting
/// the whole image to metres first, giving the same scan bit for bit as
/// converting [`Self::to_metres`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DepthImageMm {
    width: u32,
    height: u32,
    data_mm: Vec<u16>,
}

impl DepthImageMm {
    /// Wraps row-major depths in millimetres; `data_mm.len()` must be
    /// width·height (else [`DepthError::DataLength`], as [`DepthImage::new`]).
    pub fn new(width: u32, height: u32, data_mm: Vec<u16>) -> Result<Self, DepthError> {
        let expected = width as usize * height as usize;
        if data_mm.len() != expected {
            return Err(DepthError::DataLength {
                got: data_mm.len(),
                expected,
                width,
                height,
            });
        }
        Ok(Self {
            width,
            height,
            data_mm,
        })
    }

    /// An image with every pixel at `mm` millimetres.
    pub fn filled(width: u32, height: u32, mm: u16) -> Self {
        Self {
            width,
            height,
            data_mm: vec![mm; width as usize * height as usize],
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// All depths, row-major, millimetres.
    pub fn data(&self) -> &[u16] {
        &self.data_mm
    }

    /// All depths, mutable (for renderers filling the image in place).
    pub fn data_mut(&mut self) -> &mut [u16] {
        &mut self.data_mm
    }

    /// Row `v` (0 = top), or `None` outside the image.
    pub fn row(&self, v: u32) -> Option<&[u16]> {
        self.data_mm.get(row_range(self.width, self.height, v)?)
    }

    /// Depth in millimetres at column `u`, row `v`, or `None` outside the
    /// image.
    pub fn get(&self, u: u32, v: u32) -> Option<u16> {
        self.data_mm
            .get(pixel_index(self.width, self.height, u, v)?)
            .copied()
    }

    /// Sets the depth at (u, v) in millimetres; returns false (and changes
    /// nothing) outside the image.
    pub fn set(&mut self, u: u32, v: u32, mm: u16) -> bool {
        let i = pixel_index(self.width, self.height, u, v);
        match i.and_then(|i| self.data_mm.get_mut(i)) {
            Some(p) => {
                *p = mm;
                true
            }
            None => false,
        }
    }

    /// Number of pixels with data (non-zero).
    pub fn valid_count(&self) -> usize {
        self.data_mm.iter().filter(|&&d| d != 0).count()
    }

    /// The same image in metres, each pixel [`mm_to_m`]: exactly
    /// `DepthImage::from_u16(width, height, data, 1000.0)`.
    pub fn to_metres(&self) -> DepthImage {
        DepthImage::from_u16_trusted(self.width, self.height, &self.data_mm, 1000.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mm_to_m_is_the_correctly_rounded_quotient() {
        for mm in 0..=u16::MAX {
            let z = mm_to_m(mm);
            assert_eq!(z, (mm as f64 / 1000.0) as f32, "{mm}");
            if mm > 0 {
                assert!(mm_to_m(mm - 1) < z, "{mm} not strictly increasing");
            }
        }
        assert_eq!(mm_to_m(0), 0.0);
        assert_eq!(mm_to_m(1000), 1.0);
        assert_eq!(mm_to_m(800), 0.8);
        assert_eq!(mm_to_m(6000), 6.0);
    }

    #[test]
    fn construction_and_accessors() {
        assert!(matches!(
            DepthImageMm::new(3, 2, vec![0; 5]),
            Err(DepthError::DataLength {
                got: 5,
                expected: 6,
                width: 3,
                height: 2
            })
        ));
        // The same error as DepthImage.
        assert_eq!(
            DepthImageMm::new(3, 2, vec![0; 7]).unwrap_err().to_string(),
            DepthImage::new(3, 2, vec![0.0; 7]).unwrap_err().to_string()
        );
        let mut d = DepthImageMm::new(3, 2, vec![0, 1000, 2500, 0, 0, 65535]).unwrap();
        assert_eq!((d.width(), d.height()), (3, 2));
        assert_eq!(d.valid_count(), 3);
        assert_eq!(d.get(1, 0), Some(1000));
        assert_eq!(d.get(2, 1), Some(65535));
        assert_eq!(d.get(3, 0), None);
        assert_eq!(d.get(0, 2), None);
        assert_eq!(d.row(1), Some(&[0, 0, 65535][..]));
        assert_eq!(d.row(2), None);
        assert!(d.set(0, 1, 7));
        assert!(!d.set(3, 0, 7));
        assert!(!d.set(0, 2, 7));
        assert_eq!(d.data(), &[0, 1000, 2500, 7, 0, 65535]);
        d.data_mut()[0] = 9;
        assert_eq!(d.get(0, 0), Some(9));
        assert_eq!(d.valid_count(), 5);
        let f = DepthImageMm::filled(4, 3, 1234);
        assert_eq!(f.data().len(), 12);
        assert!(f.data().iter().all(|&x| x == 1234));
        assert_eq!(DepthImageMm::filled(4, 3, 0).valid_count(), 0);
        // Degenerate sizes are fine (an empty image).
        assert_eq!(
            DepthImageMm::new(0, 5, vec![]).unwrap().row(0),
            Some(&[][..])
        );
    }

    #[test]
    fn to_metres_is_from_u16_at_1000_per_metre() {
        let all: Vec<u16> = (0..=u16::MAX).collect();
        let mm = DepthImageMm::new(256, 256, all.clone()).unwrap();
        let m = mm.to_metres();
        assert_eq!(m, DepthImage::from_u16(256, 256, &all, 1000.0).unwrap());
        for (&raw, &z) in all.iter().zip(m.data()) {
            assert_eq!(z.to_bits(), mm_to_m(raw).to_bits(), "{raw}");
        }
        assert_eq!(m.valid_count(), mm.valid_count());
        // Odd sizes (not a multiple of the vector width).
        let odd = DepthImageMm::new(7, 3, (0..21).map(|i| i * 977).collect()).unwrap();
        assert_eq!(
            odd.to_metres(),
            DepthImage::from_u16(7, 3, odd.data(), 1000.0).unwrap()
        );
    }
}
