//! The simulated Kinect's depth noise, one pixel at a time.
//!
//! # The model
//! A pixel with a surface in range returns nothing with probability
//! `dropout`. Otherwise its depth is z + σ_g(z)·N, N standard normal, then
//! snapped to the Kinect's disparity steps when they are on — inverse depth
//! takes the values offset − step·D for integer raw disparities D — and
//! rounded to the driver's millimetres when asked. Nguyen et al. 2012 fitted
//! their σ(z) = a + b(z − c)² to the camera's *output*, which already carries
//! the steps and the rounding, so the Gaussian is narrowed by their own
//! spread (Sheppard's correction): σ_g² = σ(z)² − Δ(z)²/12 − (1 mm)²/12, with
//! Δ(z) = step·z² the depth step at z. The output's spread around z is then
//! σ(z) (tested). Depths outside the camera's range, before or after the
//! noise, are no data.
//!
//! # Random numbers
//! Every pixel has its own stream: SplitMix64 (Steele, Lea & Flood 2014)
//! started from a key hashed from (seed, frame, pixel index), so a pixel's
//! noise depends on nothing else — the rows-only render is bit-identical to
//! the full one, and a seed replays a run exactly. N comes from `rand_distr`'s
//! ziggurat normal over that stream, the dropout from a uniform draw before
//! it.

use crate::noise::DepthNoise;
use rand::{Rng, RngCore};
use rand_distr::{Distribution, StandardNormal};

/// SplitMix64's output function: a bijective 64-bit mixer.
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// SplitMix64's increment (the golden ratio in 64 bits).
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The key shared by one frame's pixels.
pub(crate) fn frame_key(seed: u64, frame: u64) -> u64 {
    mix64(mix64(seed ^ GAMMA) ^ frame)
}

/// One pixel's random stream (SplitMix64 from the pixel's key).
pub(crate) struct PixelStream(u64);

impl PixelStream {
    /// The stream of pixel `index` (row-major) of the frame keyed `frame_key`.
    pub(crate) fn new(frame_key: u64, index: u64) -> PixelStream {
        PixelStream(mix64(frame_key ^ index.wrapping_mul(0xd1b5_4a32_d192_ed03)))
    }
}

impl RngCore for PixelStream {
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        mix64(self.0)
    }

    fn fill_bytes(&mut self, dst: &mut [u8]) {
        for chunk in dst.chunks_mut(8) {
            let b = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&b[..chunk.len()]);
        }
    }
}

/// The depth noise prepared for one camera range.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DepthSampler {
    pub noise: DepthNoise,
    z_min: f64,
    z_max: f64,
    /// (1 mm)²/12 with the millimetre rounding, else 0.
    k_mm: f64,
    /// step²/12: the disparity steps' variance is k_step·z⁴.
    k_step: f64,
}

impl DepthSampler {
    pub fn new(noise: DepthNoise, z_min: f64, z_max: f64) -> DepthSampler {
        let mm = if noise.quantize_mm { 1e-3 } else { 0.0 };
        let q = noise.disparity_step_per_m;
        DepthSampler {
            noise,
            z_min,
            z_max,
            k_mm: mm * mm / 12.0,
            k_step: q * q / 12.0,
        }
    }

    /// True when the noise changes anything.
    pub fn is_noisy(&self) -> bool {
        let n = &self.noise;
        n.axial_scale > 0.0 || n.dropout > 0.0 || n.quantize_mm || n.disparity_step_per_m > 0.0
    }

    /// True when a depth is one the camera reports.
    pub fn in_range(&self, z: f64) -> bool {
        z >= self.z_min && z <= self.z_max
    }

    /// Standard deviation of the Gaussian before the steps and rounding.
    pub fn sigma_g(&self, z: f64) -> f64 {
        let s = self.noise.sigma_m(z);
        let z2 = z * z;
        (s * s - self.k_mm - self.k_step * z2 * z2).max(0.0).sqrt()
    }

    /// The reported depth (m) of a pixel whose noise-free depth is `z` (in
    /// range), drawn from its stream; None = no data.
    pub fn sample(&self, z: f64, rng: &mut PixelStream) -> Option<f64> {
        let n = &self.noise;
        if n.dropout > 0.0 && rng.random::<f64>() < n.dropout {
            return None;
        }
        let mut d = z;
        if n.axial_scale > 0.0 {
            let g: f64 = StandardNormal.sample(rng);
            d += self.sigma_g(z) * g;
        }
        if n.disparity_step_per_m > 0.0 {
            let (step, offset) = (n.disparity_step_per_m, n.disparity_offset_per_m);
            let level = ((offset - 1.0 / d) / step).round_ties_even();
            let w = offset - level * step;
            d = if w > 0.0 { 1.0 / w } else { f64::INFINITY };
        }
        self.in_range(d).then_some(d)
    }

    /// The millimetres reported for depth `d` (m), rounded to the nearest;
    /// None when the rounded depth leaves the camera's range.
    pub fn to_mm(&self, d: f64) -> Option<u16> {
        let k = (d * 1000.0).round_ties_even();
        if !(1.0..=f64::from(u16::MAX)).contains(&k) {
            return None;
        }
        let k = k as u16;
        self.in_range(f64::from(sweeper_sense::depth::mm_to_m(k)))
            .then_some(k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kobuki() -> DepthNoise {
        DepthNoise {
            axial_scale: 1.0,
            quantize_mm: true,
            dropout: 0.01,
            ..DepthNoise::OFF
        }
    }

    /// Residuals / σ(z) over many pixels at depths spread ±5 cm around
    /// `z0` (the disparity steps bias any one depth): (mean, sd, dropout).
    fn stats(s: &DepthSampler, z0: f64, mm: bool) -> (f64, f64, f64) {
        let (mut n, mut s1, mut s2, mut drop) = (0usize, 0.0, 0.0, 0usize);
        let key = frame_key(7, (z0 * 1000.0) as u64);
        let total = 200_000;
        for i in 0..total {
            let z = z0 + 0.1 * (i as f64 / total as f64 - 0.5);
            let mut rng = PixelStream::new(key, i);
            let Some(d) = s.sample(z, &mut rng) else {
                drop += 1;
                continue;
            };
            let d = match mm {
                true => f64::from(sweeper_sense::depth::mm_to_m(s.to_mm(d).unwrap())),
                false => d,
            };
            let e = (d - z) / s.noise.sigma_m(z);
            n += 1;
            s1 += e;
            s2 += e * e;
        }
        let mean = s1 / n as f64;
        (
            mean,
            (s2 / n as f64 - mean * mean).sqrt(),
            drop as f64 / total as f64,
        )
    }

    #[test]
    fn output_sigma_is_nguyens_at_several_depths_with_rounding_and_steps() {
        let plain = DepthSampler::new(kobuki(), 0.8, 6.0);
        let steps = DepthSampler::new(kobuki().with_disparity_steps(), 0.8, 6.0);
        for z in [1.0, 1.7, 2.5, 3.3, 4.5] {
            let (mean, sd, drop) = stats(&plain, z, true);
            assert!(mean.abs() < 0.02, "z {z}: mean {mean}");
            assert!((sd - 1.0).abs() < 0.02, "z {z}: sd {sd}");
            assert!((drop - 0.01).abs() < 0.001, "z {z}: dropout {drop}");
            // The steps are coarse against σ near: a looser check.
            let (mean, sd, _) = stats(&steps, z, true);
            assert!(mean.abs() < 0.1, "steps z {z}: mean {mean}");
            assert!((sd - 1.0).abs() < 0.06, "steps z {z}: sd {sd}");
        }
    }

    #[test]
    fn normals_have_the_normal_tails_and_neighbours_are_uncorrelated() {
        let key = frame_key(3, 11);
        let draws: Vec<f64> = (0..400_000)
            .map(|i| StandardNormal.sample(&mut PixelStream::new(key, i)))
            .collect();
        let n = draws.len() as f64;
        let frac = |k: f64| draws.iter().filter(|x| x.abs() > k).count() as f64 / n;
        assert!((frac(1.0) - 0.3173).abs() < 0.004, "{}", frac(1.0));
        assert!((frac(2.0) - 0.0455).abs() < 0.0015, "{}", frac(2.0));
        assert!((frac(3.0) - 0.0027).abs() < 0.0004, "{}", frac(3.0));
        let lag1: f64 = draws.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / n;
        assert!(lag1.abs() < 0.01, "neighbour correlation {lag1}");
        // Other frames and seeds draw other numbers.
        let other = |k: u64| StandardNormal.sample(&mut PixelStream::new(k, 5));
        let x: f64 = other(key);
        assert!(x != other(frame_key(3, 12)) && x != other(frame_key(4, 11)));
    }

    #[test]
    fn out_of_range_depths_and_millimetres_are_no_data() {
        let s = DepthSampler::new(DepthNoise::OFF, 0.8, 6.0);
        let mut rng = PixelStream::new(1, 1);
        assert_eq!(s.sample(0.5, &mut rng), None);
        assert_eq!(s.sample(2.0, &mut rng), Some(2.0));
        assert_eq!(s.to_mm(2.0004), Some(2000));
        assert_eq!(s.to_mm(5.9996), Some(6000));
        assert_eq!(s.to_mm(6.0006), None);
        assert_eq!(s.to_mm(0.7994), None);
        assert_eq!(s.to_mm(0.7996), Some(800));
    }
}
