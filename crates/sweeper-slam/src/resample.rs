//! Weights and resampling: normalised weights from log-weights, the effective
//! sample size `N_eff = 1/Σw²`, and low-variance (systematic) resampling.

use rand::Rng;

/// Normalised weights from log-weights scaled by `gain` (GMapping smooths the
/// likelihoods with `gain = 1/(ogain·N)`): `w_i ∝ exp(gain·(l_i − max l))`.
pub fn normalized_weights(log_w: &[f64], gain: f64) -> Vec<f64> {
    let max = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return vec![1.0 / log_w.len().max(1) as f64; log_w.len()];
    }
    let w: Vec<f64> = log_w.iter().map(|l| (gain * (l - max)).exp()).collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|x| x / s).collect()
}

/// Effective number of particles, `1/Σw²`, for normalised weights.
pub fn n_eff(w: &[f64]) -> f64 {
    let s: f64 = w.iter().map(|x| x * x).sum();
    if s > 0.0 {
        1.0 / s
    } else {
        0.0
    }
}

/// Low-variance resampling (Thrun, Burgard, Fox, "Probabilistic Robotics",
/// Table 4.4): one random offset, N equally spaced pointers. Returns the
/// index of the parent of each new particle, in non-decreasing order.
pub fn low_variance<R: Rng + ?Sized>(w: &[f64], rng: &mut R) -> Vec<usize> {
    let n = w.len();
    if n == 0 {
        return Vec::new();
    }
    let step = 1.0 / n as f64;
    let r: f64 = rng.random::<f64>() * step;
    let mut out = Vec::with_capacity(n);
    let mut c = w[0];
    let mut i = 0;
    for m in 0..n {
        let u = r + m as f64 * step;
        while u > c && i + 1 < n {
            i += 1;
            c += w[i];
        }
        out.push(i);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn neff_of_uniform_and_degenerate_weights() {
        assert!((n_eff(&[0.25; 4]) - 4.0).abs() < 1e-12);
        assert!((n_eff(&[1.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn low_variance_keeps_proportions() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let w = [0.5, 0.25, 0.25, 0.0];
        let idx = low_variance(&w, &mut rng);
        let count = |k| idx.iter().filter(|&&i| i == k).count();
        assert_eq!((count(0), count(1), count(2), count(3)), (2, 1, 1, 0));
        // Uniform weights keep every particle exactly once.
        assert_eq!(low_variance(&[0.25; 4], &mut rng), vec![0, 1, 2, 3]);
    }

    #[test]
    fn normalised_weights_are_exp_of_gain_times_log_weight_differences() {
        // With gain 1/90, log-weights 90·ln 2 and 90 below the best give
        // weights 1/2 and 1/e of the best's.
        let gain = 1.0 / 90.0;
        let w = normalized_weights(&[-10.0, -10.0 - 90.0 * 2f64.ln(), -100.0], gain);
        let e = (-1.0f64).exp();
        let want = [1.0 / (1.5 + e), 0.5 / (1.5 + e), e / (1.5 + e)];
        for (got, want) in w.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{w:?}");
        }
        // Only differences of log-weights matter.
        let shifted = normalized_weights(&[1e3, 1e3 - 90.0 * 2f64.ln(), 1e3 - 90.0], gain);
        for (a, b) in w.iter().zip(&shifted) {
            assert!((a - b).abs() < 1e-12);
        }
        let w2 = normalized_weights(&[f64::NEG_INFINITY; 2], 1.0);
        assert_eq!(w2, vec![0.5, 0.5]);
    }
}
