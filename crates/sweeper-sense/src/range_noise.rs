//! How a range sensor's noise grows with range, read from its own scans.
//!
//! A laser's range noise is about flat (a SICK LMS: ≈ 1 cm at any range); a
//! depth camera that triangulates (the Kinect v1: depth from the disparity
//! of a projected pattern) has a noise that grows with the square of the
//! range, σ(z) ∝ z² (Khoshelham & Oude Elberink 2012, "Accuracy and
//! resolution of Kinect depth data"; Nguyen et al. 2012 fit
//! σ(z) = 0.0012 + 0.0019·(z − 0.4)² m, disparity steps included), and
//! depthimage_to_laserscan passes that noise into its scan unchanged. The
//! [`RangeNoise`] model σ(r) = a + b·r² covers both.
//!
//! It is estimated from the scans, not declared: on a smooth surface, a
//! beam's range minus the mean of its two neighbours' is the noise of three
//! independent readings, of variance 1.5·σ(r)², as long as the surface's
//! own bend between the beams is far smaller. That holds where neighbouring
//! endpoints lie within 1 cm of each other (a depth camera's 0.09° columns
//! out to 6 m; a 1° laser's within 0.6 m): farther apart, furniture and
//! clutter bend the surface between beams and would be read as noise
//! (on the Intel log a 1° laser would seem to have 2 cm of noise at 5 m).
//! The residuals are binned by range, each bin's variance taken after
//! trimming outliers (edges, mixed pixels), and a + b·r² fitted to the bins
//! by least squares.

use crate::LaserScan;

/// Width of the range bins of the estimate, m.
const BIN_M: f64 = 0.5;
/// Samples a bin needs to enter the fit.
const MIN_BIN_SAMPLES: usize = 30;
/// Samples kept per bin (the first ones: the estimate is a spread, it does
/// not need every beam of a long log).
const MAX_BIN_SAMPLES: usize = 20_000;
/// A triple is on one smooth surface when its outer ranges differ by at most
/// this fraction of the middle one (an edge or a mixed pixel differs more).
const SMOOTH_FRACTION: f64 = 0.05;
/// Largest gap between neighbouring endpoints (range × beam increment) at
/// which the surface between them is taken as flat, m.
const MAX_SPACING_M: f64 = 0.01;

/// Range noise σ(r) = `sigma_m` + `growth_per_m`·r², with the farthest
/// range it was observed at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RangeNoise {
    /// a: the noise at zero range, m.
    pub sigma_m: f64,
    /// b: growth with the square of the range, 1/m.
    pub growth_per_m: f64,
    /// Centre of the farthest range bin the estimate used, m (0: none).
    pub observed_to_m: f64,
}

impl RangeNoise {
    /// No noise model (every reading exact).
    pub const NONE: RangeNoise = RangeNoise {
        sigma_m: 0.0,
        growth_per_m: 0.0,
        observed_to_m: 0.0,
    };

    /// Standard deviation of a reading at range `r_m`, m.
    #[inline]
    pub fn sigma_at(&self, r_m: f64) -> f64 {
        self.sigma_m + self.growth_per_m * r_m * r_m
    }

    /// The noise model the scans show (see the module docs);
    /// [`RangeNoise::NONE`] when no range bin has enough smooth triples.
    pub fn estimate<'a>(scans: impl IntoIterator<Item = &'a LaserScan>) -> RangeNoise {
        let mut bins: Vec<Vec<f64>> = Vec::new();
        for scan in scans {
            let n = scan.ranges.len();
            let increment = scan.angle_increment.abs();
            for i in 1..n.saturating_sub(1) {
                if !(scan.is_hit(i - 1) && scan.is_hit(i) && scan.is_hit(i + 1)) {
                    continue;
                }
                let (a, r, c) = (
                    scan.ranges[i - 1] as f64,
                    scan.ranges[i] as f64,
                    scan.ranges[i + 1] as f64,
                );
                if (c - a).abs() > SMOOTH_FRACTION * r || r * increment > MAX_SPACING_M {
                    continue;
                }
                let k = (r / BIN_M) as usize;
                if k >= bins.len() {
                    bins.resize_with(k + 1, Vec::new);
                }
                if bins[k].len() < MAX_BIN_SAMPLES {
                    bins[k].push(r - 0.5 * (a + c));
                }
            }
        }
        // (range², σ, samples) per bin with enough samples.
        let mut pts: Vec<(f64, f64, f64)> = Vec::new();
        let mut far = 0.0f64;
        for (k, e) in bins.iter().enumerate() {
            if e.len() < MIN_BIN_SAMPLES {
                continue;
            }
            let r = (k as f64 + 0.5) * BIN_M;
            pts.push((r * r, (trimmed_mean_square(e) / 1.5).sqrt(), e.len() as f64));
            far = far.max(r);
        }
        if pts.is_empty() {
            return RangeNoise::NONE;
        }
        let (a, b) = fit_line(&pts);
        RangeNoise {
            sigma_m: a,
            growth_per_m: b,
            observed_to_m: far,
        }
    }
}

/// Mean square of `e` after two rounds of dropping values beyond three
/// root-mean-squares (edges and mixed pixels that passed the smoothness
/// test).
fn trimmed_mean_square(e: &[f64]) -> f64 {
    let mut ms = e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64;
    for _ in 0..2 {
        let cut = 9.0 * ms;
        let (s, n) = e
            .iter()
            .map(|v| v * v)
            .filter(|&v| v <= cut)
            .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
        if n == 0 {
            break;
        }
        ms = s / n as f64;
    }
    ms
}

/// Weighted least squares of y = a + b·x over (x, y, weight), with a and b
/// kept non-negative (a noise neither negative at zero range nor shrinking
/// with range).
fn fit_line(pts: &[(f64, f64, f64)]) -> (f64, f64) {
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, y, w) in pts {
        sw += w;
        sx += w * x;
        sy += w * y;
        sxx += w * x * x;
        sxy += w * x * y;
    }
    let det = sw * sxx - sx * sx;
    let (a, b) = if det > 1e-12 * sw * sxx.max(1e-12) {
        ((sxx * sy - sx * sxy) / det, (sw * sxy - sx * sy) / det)
    } else {
        (sy / sw, 0.0)
    };
    if b < 0.0 {
        (sy / sw, 0.0)
    } else if a < 0.0 {
        (0.0, if sxx > 0.0 { sxy / sxx } else { 0.0 })
    } else {
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scan of a wall 0.5 m … 6 m ahead with reading noise `sigma(r)`.
    fn noisy_scans(sigma: impl Fn(f64) -> f64, steps: Option<f64>) -> Vec<LaserScan> {
        // A small deterministic generator (xorshift), normal by Box–Muller.
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = Vec::new();
        for k in 0..40 {
            let d = 0.8 + 0.13 * k as f64;
            let ranges = (0..1000)
                .map(|i| {
                    let b = -0.5 + i as f64 / 1000.0;
                    let r = d / f64::cos(b);
                    let (u1, u2) = (uniform().max(1e-12), uniform());
                    let g = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    let v = r + sigma(r) * g;
                    match steps {
                        // Inverse-range steps, as a disparity camera's.
                        Some(q) => (1.0 / ((1.0 / v / q).round() * q)) as f32,
                        None => v as f32,
                    }
                })
                .collect();
            out.push(LaserScan {
                angle_min: -0.5,
                angle_max: 0.5,
                angle_increment: 1.0 / 1000.0,
                range_min: 0.5,
                range_max: 8.0,
                ranges,
            });
        }
        out
    }

    #[test]
    fn a_flat_noise_is_read_as_flat() {
        let n = RangeNoise::estimate(&noisy_scans(|_| 0.01, None));
        assert!((n.sigma_at(1.0) - 0.01).abs() < 0.002, "{n:?}");
        assert!((n.sigma_at(5.0) - 0.01).abs() < 0.003, "{n:?}");
        assert!(n.observed_to_m > 5.0, "{n:?}");
    }

    #[test]
    fn a_kinect_like_noise_is_read_as_growing_with_the_square_of_range() {
        let nguyen = |r: f64| 0.0012 + 0.0019 * (r - 0.4) * (r - 0.4);
        for steps in [None, Some(0.00307)] {
            let n = RangeNoise::estimate(&noisy_scans(nguyen, steps));
            for r in [2.0, 4.0, 6.0] {
                let want = nguyen(r);
                let got = n.sigma_at(r);
                assert!(
                    (got - want).abs() < 0.25 * want + 0.002,
                    "{steps:?} at {r} m: {got} against {want} ({n:?})"
                );
            }
        }
    }

    #[test]
    fn beams_too_far_apart_for_a_flat_surface_are_not_read() {
        // The same wall seen by a 1° laser: only its nearest bins qualify.
        let mut scans = noisy_scans(|_| 0.01, None);
        for s in &mut scans {
            s.angle_increment = 1f64.to_radians();
        }
        let n = RangeNoise::estimate(&scans);
        assert!(n.observed_to_m <= 0.75, "{n:?}");
    }

    #[test]
    fn no_smooth_surface_gives_no_model() {
        assert_eq!(RangeNoise::estimate(&[]), RangeNoise::NONE);
        let mut s = noisy_scans(|_| 0.01, None).remove(0);
        s.ranges
            .iter_mut()
            .step_by(2)
            .for_each(|r| *r = f32::INFINITY);
        assert_eq!(RangeNoise::estimate(&[s]), RangeNoise::NONE);
    }
}
