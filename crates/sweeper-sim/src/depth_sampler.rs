//! Drawing the simulated Kinect's noisy depth fast, one image row at a time.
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
//! Δ(z) = step·z² the depth step at z. Without the steps, σ_g is a quadratic
//! in z fitted (weighted least squares on the relative error, at Chebyshev
//! nodes) to √(σ² − (1 mm)²/12) over the camera's range: for the published
//! σ(z) its largest relative error is below 0.1 %. The output's spread
//! around z is then σ(z) (tested). Depths outside the camera's range are no
//! data (0).
//!
//! # N from four nibbles
//! A pixel's N is the sum of four table terms, one per random nibble (4
//! bits): two from the 16-entry table [`NIBBLE_LO`] (the low nibbles of the
//! pixel's two random bytes), two from [`NIBBLE_HI`] (their high nibbles),
//! divided by the sum's standard deviation (119.1). The tables are
//! symmetric integer tables found by a simulated-annealing search that
//! minimised the largest CDF distance of the sum's exact distribution (16⁴
//! equally likely outcomes) from the normal, at kurtosis 3. That
//! distribution (tested exactly, and on the kernels' output): mean 0,
//! variance 1, kurtosis 3.0004, E(N⁶) = 14.89 (normal: 15), largest CDF
//! distance 0.0024 (Fleishman's cubic of four bytes used before: 0.0021),
//! P(|N| > 2) = 0.0461 (0.0455), P(|N| > 3) = 0.00266 (0.0027). Its known
//! weaknesses: N takes values on a lattice of steps σ/119 (about half of
//! the CDF distance is those steps), it never exceeds ±4.27σ (a normal
//! does with probability 2·10⁻⁵; the cubic reached ±4.04σ), and the tail
//! between ±3σ and the reach follows the normal only on average. Per eight
//! pixels N costs one AES block, two byte shuffles (the table look-ups, in
//! registers: no memory access, no gather), two byte-pair sums and an add,
//! and σ_g/119.1 multiplies the integer sum directly (no cubic).
//!
//! # Random numbers
//! The nibbles come from AES rounds in counter mode: block g of a row (its
//! pixels 8g … 8g + 7, two bytes each) is two AES encryption rounds
//! (`aesenc`, the x86 AES-NI instruction, or the same round in software) of
//! K₀ + g (g added to K₀'s first little-endian 32-bit word) under round
//! keys K₁, K₂; after two rounds every output byte depends non-linearly on
//! every input byte. Each (seed, frame, image row) has its own keys, derived
//! with SplitMix64 (Steele, Lea & Flood 2014) hashing, so a pixel's noise
//! depends on nothing else (the rows-only render is bit-identical to the
//! full one).
//!
//! # Dropout
//! Per row, not per pixel: the number of dropped pixels is drawn from its
//! binomial distribution (inverse CDF, a table per row width with a guide
//! table into it), then that many distinct positions uniformly (above
//! p = 1/2, the kept ones instead) — exactly the distribution of
//! independent per-pixel draws, at ~7 draws per row of 640 at 1 % instead
//! of 640. The draws come from a SplitMix64 sequence seeded by the row's
//! key. Dropped pixels are zeroed after the row's depths are written.
//!
//! # Two kernels
//! With the millimetre rounding and without the disparity steps (the
//! `low`, `kobuki` and `high` presets) the image is drawn in 16-bit
//! millimetres by the integer kernel of [`mm`] (module `mm`: per-run
//! numbers instead of per-pixel z, sixteen pixels per operation). The f32
//! kernel below serves the disparity steps (its rows then rounded to
//! millimetres, [`metres_to_mm`]) and noise kept in metres. Both draw a
//! pixel's N from the same nibbles.
//!
//! # Contract with the renderer (f32 kernel)
//! A row is given as per-pixel a, b and the row's t: the noise-free depth is
//! z = a + b·t (one fused multiply-add), and must be NaN where the pixel sees
//! nothing or z lies outside [z_min, z_max] ([`DepthSampler::in_range`]):
//! the kernel then needs no range test of z, NaN falls out as no data, and
//! a chunk of 64 pixels whose a are all NaN is written as zeros without
//! drawing its noise (counter mode: the other blocks' noise is unchanged).
//!
//! # Speed (f32 kernel)
//! Same-run A/B against the previous kernel (Fleishman cubic of four bytes,
//! a 16-bit dropout draw per pixel, every pixel computed), everything else
//! equal, `cargo bench -p sweeper-sim --bench sim`, CPU per frame, 2-core
//! Zen 1 VM at load ~1: the full 640×480 kobuki frame of the bench pose
//! 631 → 367 µs against 220 µs noise-free (noise 411 → 150 µs, 2.7× less:
//! half its pixels see nothing and are skipped); the conference-room lap
//! with the full image 664 → 483 µs per frame (1/50 → 1/69 of the
//! simulated time; noise ~410 → ~230 µs, 1.8× less: most of its pixels see
//! something); with the disparity steps 1312 → 748 µs; rows only 115 →
//! 113 µs. Rows full of data, the kernel alone (480 rows of 640): 449 →
//! ~298 µs with the dropout, 378 → ~272 µs without (noise-free rows:
//! 45 µs), i.e. 1.5× less per pixel with data. Per 8 pixels with data the
//! kernel takes ~20 cycles; llvm-mca's Zen 1 model puts its throughput
//! bound near 10: the three passes wait on latency in the small FP
//! scheduler more than on execution ports (fewer or cheaper operations —
//! one FMA less, other i16→f32 conversions — measured no faster).

use crate::noise::DepthNoise;
use std::sync::OnceLock;

pub mod mm;
pub use mm::{ctrl_of, metres_to_mm, MmColumns, MmNoise, MmParams, MmRow, CHUNK, CTRL_FACE};

/// SplitMix64's output function.
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The key of one (seed, frame, row) stream.
pub fn stream_key(seed: u64, frame: u64, row: u64) -> u64 {
    row_key(frame_key(seed, frame), row)
}

/// The part of [`stream_key`] common to a frame's rows.
#[inline]
pub fn frame_key(seed: u64, frame: u64) -> u64 {
    mix64(mix64(seed) ^ frame)
}

/// [`stream_key`] from the frame's [`frame_key`].
#[inline]
pub fn row_key(frame_key: u64, row: u64) -> u64 {
    mix64(frame_key ^ row.wrapping_mul(0xd1b5_4a32_d192_ed03))
}

/// The three AES round keys of one row's stream (K₀ plus the block counter
/// is the input, K₁ and K₂ are the two rounds' keys).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RowKeys {
    pub k: [[u8; 16]; 3],
}

impl RowKeys {
    pub fn new(key: u64) -> RowKeys {
        let mut k = [[0u8; 16]; 3];
        for (i, kk) in k.iter_mut().enumerate() {
            let lo = mix64(key ^ (0x243f_6a88_85a3_08d3u64.wrapping_mul(2 * i as u64 + 1)));
            let hi = mix64(key ^ (0x1319_8a2e_0370_7344u64.wrapping_mul(2 * i as u64 + 2)));
            kk[..8].copy_from_slice(&lo.to_le_bytes());
            kk[8..].copy_from_slice(&hi.to_le_bytes());
        }
        RowKeys { k }
    }

    /// Random block `g` of the row's stream: AES rounds of K₀ + g (g added
    /// to K₀'s first little-endian 32-bit word, wrapping) under K₁ then K₂,
    /// in software.
    pub fn block(&self, g: u32) -> [u8; 16] {
        let mut x = self.k[0];
        let w = u32::from_le_bytes([x[0], x[1], x[2], x[3]]).wrapping_add(g);
        x[..4].copy_from_slice(&w.to_le_bytes());
        aes_round(&aes_round(&x, &self.k[1]), &self.k[2])
    }
}

/// The AES S-box, built from its definition (multiplicative inverse in
/// GF(2⁸) modulo x⁸ + x⁴ + x³ + x + 1, then the affine map with 0x63).
fn sbox() -> &'static [u8; 256] {
    static S: OnceLock<[u8; 256]> = OnceLock::new();
    S.get_or_init(|| {
        let mut s = [0u8; 256];
        for (x, out) in s.iter_mut().enumerate() {
            // x^254 = x⁻¹ (0 stays 0).
            let mut inv = 1u8;
            let mut p = x as u8;
            let mut e = 254u32;
            while e > 0 {
                if e & 1 == 1 {
                    inv = gmul(inv, p);
                }
                p = gmul(p, p);
                e >>= 1;
            }
            if x == 0 {
                inv = 0;
            }
            *out = inv
                ^ inv.rotate_left(1)
                ^ inv.rotate_left(2)
                ^ inv.rotate_left(3)
                ^ inv.rotate_left(4)
                ^ 0x63;
        }
        s
    })
}

/// Product in GF(2⁸) with the AES polynomial.
fn gmul(mut a: u8, mut b: u8) -> u8 {
    let mut p = 0u8;
    while b != 0 {
        if b & 1 == 1 {
            p ^= a;
        }
        let hi = a & 0x80;
        a <<= 1;
        if hi != 0 {
            a ^= 0x1b;
        }
        b >>= 1;
    }
    p
}

/// One AES encryption round as x86's `aesenc` computes it: ShiftRows,
/// SubBytes, MixColumns, then xor with the round key (state bytes in column
/// order, byte 4c + r at row r of column c).
pub fn aes_round(x: &[u8; 16], key: &[u8; 16]) -> [u8; 16] {
    let s = sbox();
    let mut t = [0u8; 16];
    for c in 0..4 {
        for r in 0..4 {
            t[4 * c + r] = s[x[4 * ((c + r) % 4) + r] as usize];
        }
    }
    let x2 = |b: u8| (b << 1) ^ if b & 0x80 != 0 { 0x1b } else { 0 };
    let mut out = [0u8; 16];
    for c in 0..4 {
        let [a0, a1, a2, a3] = [t[4 * c], t[4 * c + 1], t[4 * c + 2], t[4 * c + 3]];
        out[4 * c] = x2(a0) ^ x2(a1) ^ a1 ^ a2 ^ a3 ^ key[4 * c];
        out[4 * c + 1] = a0 ^ x2(a1) ^ x2(a2) ^ a2 ^ a3 ^ key[4 * c + 1];
        out[4 * c + 2] = a0 ^ a1 ^ x2(a2) ^ x2(a3) ^ a3 ^ key[4 * c + 2];
        out[4 * c + 3] = x2(a0) ^ a0 ^ a1 ^ a2 ^ x2(a3) ^ key[4 * c + 3];
    }
    out
}

/// Positive halves of the two nibble tables (module doc, "N from
/// nibbles"): nibble 8 + i maps to `POS[i]`, nibble 7 − i to −`POS[i]`.
/// Found by a search over integer tables for the smallest distance of the
/// four-term sum's exact distribution from the normal at kurtosis 3.
const NIBBLE_LO_POS: [i8; 8] = [6, 23, 33, 34, 50, 64, 91, 127];
const NIBBLE_HI_POS: [i8; 8] = [1, 20, 23, 25, 27, 46, 49, 127];

/// A symmetric 16-entry table from its positive half.
const fn mirrored(pos: [i8; 8]) -> [i8; 16] {
    let mut t = [0i8; 16];
    let mut i = 0;
    while i < 8 {
        t[8 + i] = pos[i];
        t[7 - i] = -pos[i];
        i += 1;
    }
    t
}

/// The term of a pixel's sum from a low nibble (index: the nibble).
pub const NIBBLE_LO: [i8; 16] = mirrored(NIBBLE_LO_POS);
/// The term of a pixel's sum from a high nibble.
pub const NIBBLE_HI: [i8; 16] = mirrored(NIBBLE_HI_POS);

/// Standard deviation of a pixel's four-term sum (two terms of each table,
/// independent, mean 0 by symmetry).
pub fn nibble_sum_sd() -> f64 {
    let m2 = |t: &[i8; 16]| t.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / 16.0;
    (2.0 * m2(&NIBBLE_LO) + 2.0 * m2(&NIBBLE_HI)).sqrt()
}

/// The integer sum behind pixel `j` (0..8) of a random block: the table
/// terms of the low and the high nibble of bytes 2j and 2j + 1.
#[inline(always)]
pub fn nibble_sum(block: &[u8; 16], j: usize) -> i32 {
    let (p, q) = (block[2 * j] as usize, block[2 * j + 1] as usize);
    NIBBLE_LO[p & 15] as i32
        + NIBBLE_LO[q & 15] as i32
        + NIBBLE_HI[p >> 4] as i32
        + NIBBLE_HI[q >> 4] as i32
}

/// The least bits (as i32) of a positive NaN: a row or chunk whose a all
/// compare at least this is all NaN, all no data.
const NAN_BITS_MIN: i32 = 0x7f80_0001;

/// True when every a of a row is a (positive) NaN: a min-reduction of the
/// bits the compiler vectorises, no early exit.
#[inline]
fn row_is_dead(a: &[f32]) -> bool {
    let mut least = [i32::MAX; 8];
    let mut chunks = a.chunks_exact(8);
    for c in &mut chunks {
        for (l, &x) in least.iter_mut().zip(c) {
            *l = (*l).min(x.to_bits() as i32);
        }
    }
    let tail = chunks.remainder().iter().map(|x| x.to_bits() as i32);
    least.into_iter().chain(tail).min().unwrap_or(i32::MAX) >= NAN_BITS_MIN
}

/// Rounding to the nearest integer (ties to even) by adding 1.5·2²³, valid
/// for |x| < 2²².
const ROUND_MAGIC: f32 = 12_582_912.0;

/// The millimetre rounding: x = fma(d, 1000, 2²³) is 2²³ + k for the
/// nearest k mm (0 ≤ k < 2²³), and fma(x, 0.001, −2²³·0.001) is then
/// k·0.001 rounded once: 2²³·0.001 (f32) is exact (0.001 as f32 has a
/// 24-bit mantissa; tested), so the fma subtracts it exactly.
const MM_BASE: f32 = 8_388_608.0;
const MM_BASE_M: f32 = MM_BASE * 0.001;

/// Xored into a row's key to seed its dropout generator (any constant
/// unlike the AES keys' derivation).
const DROPOUT_TAG: u64 = 0x5851_f42d_4c95_7f2d;

/// SplitMix64 (Steele, Lea & Flood 2014): the dropout draws of one row.
struct SplitMix(u64);

impl SplitMix {
    #[inline(always)]
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix64(self.0)
    }
}

/// The binomial distribution of a row's dropped-pixel count, for one row
/// width, as an inverse-CDF table.
#[derive(Debug, Clone, PartialEq)]
struct CountTable {
    n: usize,
    /// Entry k: P(count ≤ k)·2⁶⁴ (saturated), k = 0..=n.
    cdf: Vec<u64>,
    /// Entry j: the number of `cdf` entries ≤ j·2⁵⁶, where the search for a
    /// draw r with r >> 56 = j starts.
    guide: Vec<u32>,
}

impl CountTable {
    /// The table for rows of `n` pixels, 0 < p < 1: the probabilities from
    /// the mode outwards by their ratios, then normalised (no underflow of
    /// qⁿ for long rows).
    fn new(n: usize, p: f64) -> CountTable {
        let q = 1.0 - p;
        let mode = (((n as f64 + 1.0) * p).floor() as usize).min(n);
        let mut w = vec![0.0f64; n + 1];
        w[mode] = 1.0;
        for k in mode..n {
            w[k + 1] = w[k] * ((n - k) as f64 / (k + 1) as f64) * (p / q);
            if w[k + 1] < 1e-300 {
                break;
            }
        }
        for k in (0..mode).rev() {
            w[k] = w[k + 1] * ((k + 1) as f64 / (n - k) as f64) * (q / p);
            if w[k] < 1e-300 {
                break;
            }
        }
        let total: f64 = w.iter().sum();
        let mut c = 0.0;
        let cdf: Vec<u64> = w
            .iter()
            .map(|&x| {
                c += x / total;
                // `as` saturates: the last entries reach u64::MAX.
                (c * 18_446_744_073_709_551_616.0) as u64
            })
            .collect();
        let guide = (0..256u64)
            .map(|j| cdf.partition_point(|&c| c <= j << 56) as u32)
            .collect();
        CountTable { n, cdf, guide }
    }

    /// The count for the uniform draw `r`: the smallest k with r < cdf[k].
    #[inline]
    fn count(&self, r: u64) -> usize {
        let mut k = self
            .guide
            .get((r >> 56) as usize)
            .map_or(0, |&g| g as usize);
        while self.cdf.get(k).is_some_and(|&c| c <= r) {
            k += 1;
        }
        k.min(self.n)
    }
}

/// Per-pixel dropout drawn per row (module doc, "Dropout").
#[derive(Debug, Clone, PartialEq)]
struct Dropout {
    p: f64,
    /// The count's table for the first row width asked for.
    table: OnceLock<CountTable>,
}

impl Dropout {
    fn new(p: f64) -> Dropout {
        Dropout {
            p: if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) },
            table: OnceLock::new(),
        }
    }

    /// The number of dropped pixels of a row of `n` for the draw `r`.
    fn count(&self, n: usize, r: u64) -> usize {
        let t = self.table.get_or_init(|| CountTable::new(n, self.p));
        if t.n == n {
            t.count(r)
        } else {
            CountTable::new(n, self.p).count(r)
        }
    }

    /// Zeroes the dropped pixels of a row whose stream key is `key` (depths
    /// in metres or millimetres: 0 is no data in both).
    fn apply<T: Copy + Default>(&self, key: u64, out: &mut [T]) {
        let n = out.len();
        if n == 0 || self.p <= 0.0 {
            return;
        }
        if self.p >= 1.0 {
            out.fill(T::default());
            return;
        }
        let mut rng = SplitMix(mix64(key ^ DROPOUT_TAG));
        let k = self.count(n, rng.next());
        if k == 0 {
            return;
        }
        // Draw the smaller of the dropped and the kept set.
        let drop_drawn = 2 * k <= n;
        let want = if drop_drawn { k } else { n - k };
        let mut small = [0u64; 16];
        let mut large = Vec::new();
        let words = n.div_ceil(64);
        let taken: &mut [u64] = if words <= small.len() {
            &mut small[..words]
        } else {
            large.resize(words, 0u64);
            &mut large
        };
        let mut got = 0;
        while got < want {
            // Uniform in 0..n (multiply-shift; its bias is below n/2⁶⁴).
            let i = ((rng.next() as u128 * n as u128) >> 64) as usize;
            let (wd, bit) = (i / 64, 1u64 << (i % 64));
            if let Some(t) = taken.get_mut(wd) {
                if *t & bit == 0 {
                    *t |= bit;
                    got += 1;
                    if drop_drawn {
                        if let Some(o) = out.get_mut(i) {
                            *o = T::default();
                        }
                    }
                }
            }
        }
        if !drop_drawn {
            for (i, o) in out.iter_mut().enumerate() {
                if taken[i / 64] >> (i % 64) & 1 == 0 {
                    *o = T::default();
                }
            }
        }
    }
}

/// The depth noise prepared for one camera range (f32, as the image).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthSampler {
    pub noise: DepthNoise,
    z_min: f32,
    z_max: f32,
    /// σ(z) = scale·(a + b(z − c)²).
    sa: f32,
    sb: f32,
    c: f32,
    /// σ_g² = σ² − k_mm − k_step·z⁴ (module doc).
    k_mm: f32,
    k_step: f32,
    step: f32,
    offset: f32,
    /// σ_g ≈ g0 + g1·z + g2·z² without the disparity steps (module doc).
    g: [f32; 3],
    /// The same divided by the sum's standard deviation: the factor of the
    /// integer nibble sum.
    gs: [f32; 3],
    /// 1 / the sum's standard deviation (N = sum·inv_sd).
    inv_sd: f32,
    /// With the millimetre rounding, x = fma(d, 1000, 2²³) holds 2²³ + k
    /// for the depth k mm ([`MM_BASE`]): it is reported when its bits minus
    /// `mm_lo` are at most `mm_span` (k_min ≤ k ≤ k_max, the millimetres
    /// whose metres lie in [z_min, z_max]); `mm_any` is false when none do.
    mm_lo: u32,
    mm_span: u32,
    mm_any: bool,
    dropout: Dropout,
    /// The integer millimetre kernel's noise ([`mm`]), when it has one.
    mm: Option<MmNoise>,
}

impl DepthSampler {
    pub fn new(noise: DepthNoise, z_min: f64, z_max: f64) -> DepthSampler {
        let mm = if noise.quantize_mm { 1e-3 } else { 0.0 };
        let q = noise.disparity_step_per_m;
        let k_mm = mm * mm / 12.0;
        let sigma_g = |z: f64| {
            let s = noise.sigma_m(z);
            (s * s - k_mm).max(0.0).sqrt()
        };
        let g = fit_quadratic(sigma_g, z_min, z_max);
        let sd = nibble_sum_sd();
        let (z_min, z_max) = (z_min as f32, z_max as f32);
        // The reported millimetres: the same test as on the metres, k·0.001
        // in [z_min, z_max], as the output is k·0.001 (monotone in k); no
        // negative depth is ever reported.
        let metres = |k: i32| k as f32 * 0.001;
        const K_LIM: i32 = (1 << 23) - 1;
        let mut k_min = ((z_min as f64 * 1000.0).floor() as i32 - 2).clamp(0, K_LIM);
        while k_min < K_LIM && metres(k_min) < z_min {
            k_min += 1;
        }
        let mut k_max = ((z_max as f64 * 1000.0).ceil() as i32 + 2).clamp(0, K_LIM);
        while k_max > 0 && metres(k_max) > z_max {
            k_max -= 1;
        }
        let mm_any = k_min <= k_max && metres(k_min) >= z_min && metres(k_max) <= z_max;
        let mm_lo = MM_BASE.to_bits().wrapping_add(k_min as u32);
        let mut sampler = DepthSampler {
            noise,
            z_min,
            z_max,
            sa: (noise.axial_scale * noise.axial_a_m) as f32,
            sb: (noise.axial_scale * noise.axial_b_per_m) as f32,
            c: noise.axial_c_m as f32,
            k_mm: k_mm as f32,
            k_step: (q * q / 12.0) as f32,
            step: q as f32,
            offset: noise.disparity_offset_per_m as f32,
            g: g.map(|x| x as f32),
            gs: g.map(|x| (x / sd) as f32),
            inv_sd: (1.0 / sd) as f32,
            mm_lo,
            mm_span: if mm_any { (k_max - k_min) as u32 } else { 0 },
            mm_any,
            dropout: Dropout::new(noise.dropout),
            mm: None,
        };
        sampler.mm = MmNoise::new(&sampler);
        sampler
    }

    /// True when the noise changes anything (otherwise use [`Self::clean_row`]).
    pub fn is_noisy(&self) -> bool {
        let n = &self.noise;
        n.axial_scale > 0.0 || n.dropout > 0.0 || n.quantize_mm || n.disparity_step_per_m > 0.0
    }

    /// True when a noise-free depth is one the camera reports; the renderer
    /// passes NaN for every other (module doc).
    #[inline(always)]
    pub fn in_range(&self, z: f32) -> bool {
        z >= self.z_min && z <= self.z_max
    }

    /// Nearest depth reported, m.
    pub fn z_min(&self) -> f32 {
        self.z_min
    }
    /// Farthest depth reported, m.
    pub fn z_max(&self) -> f32 {
        self.z_max
    }

    /// Standard deviation of the Gaussian before the steps and rounding
    /// (exact formula; without the steps the kernels use the fitted
    /// quadratic [`Self::sigma_g_fit`]).
    #[inline(always)]
    pub fn sigma_g(&self, z: f32) -> f32 {
        let d = z - self.c;
        let s = self.sa + self.sb * d * d;
        let z2 = z * z;
        (s * s - self.k_mm - self.k_step * z2 * z2).max(0.0).sqrt()
    }

    /// The quadratic σ_g of the kernels without disparity steps.
    #[inline(always)]
    pub fn sigma_g_fit(&self, z: f32) -> f32 {
        self.g[2].mul_add(z, self.g[1]).mul_add(z, self.g[0])
    }

    /// [`Self::sigma_g_fit`] per unit of the integer nibble sum.
    #[inline(always)]
    fn sigma_g_per_unit(&self, z: f32) -> f32 {
        self.gs[2].mul_add(z, self.gs[1]).mul_add(z, self.gs[0])
    }

    /// Noise-free row: `out[i] = a[i] + b[i]·t`, no data (0) where NaN.
    pub fn clean_row(&self, a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        {
            if have_avx2() {
                // SAFETY: the CPU has AVX2 and FMA (checked just above).
                unsafe { clean_row_avx2(a, b, t, out) };
                return;
            }
        }
        clean_row_any(a, b, t, out)
    }

    /// Noisy depths of one image row (pixel `out[i]` from `a[i] + b[i]·t`,
    /// module doc), with the row's stream `key`.
    pub fn noisy_row(&self, key: u64, a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
        let n = a.len().min(b.len()).min(out.len());
        let (a, b, out) = (&a[..n], &b[..n], &mut out[..n]);
        if self.noise.quantize_mm && !self.mm_any {
            // No millimetre value lies in the camera's range.
            out.fill(0.0);
            return;
        }
        let keys = RowKeys::new(key);
        // A row without any data is all zeros: no dropout to draw.
        if self.noisy_pixels(&keys, a, b, t, out) {
            self.dropout.apply(key, out);
        }
    }

    /// The row's depths before the dropout, by the fastest kernel; false
    /// when no pixel has data (every a a positive NaN).
    #[inline(always)]
    fn noisy_pixels(&self, keys: &RowKeys, a: &[f32], b: &[f32], t: f32, out: &mut [f32]) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            if have_avx2_aes() {
                // SAFETY: the CPU has AVX2, FMA and AES-NI (checked just
                // above), the requirements of the target_feature function.
                return unsafe { self.noisy_row_avx2(keys, a, b, t, out) };
            }
        }
        self.noisy_row_any(keys, a, b, t, out, 0);
        !row_is_dead(a)
    }

    /// The portable kernel for pixels `first..` of a row (`a`, `b`, `out`
    /// start at pixel `first`, a multiple of 8).
    #[inline(always)]
    fn noisy_row_any(
        &self,
        keys: &RowKeys,
        a: &[f32],
        b: &[f32],
        t: f32,
        out: &mut [f32],
        first: usize,
    ) {
        match (self.step > 0.0, self.noise.quantize_mm) {
            (false, false) => self.row_kernel::<false, false>(keys, a, b, t, out, first),
            (false, true) => self.row_kernel::<false, true>(keys, a, b, t, out, first),
            (true, false) => self.row_kernel::<true, false>(keys, a, b, t, out, first),
            (true, true) => self.row_kernel::<true, true>(keys, a, b, t, out, first),
        }
    }

    #[inline(always)]
    fn row_kernel<const STEPS: bool, const MM: bool>(
        &self,
        keys: &RowKeys,
        a: &[f32],
        b: &[f32],
        t: f32,
        out: &mut [f32],
        first: usize,
    ) {
        let h0 = (first / 8) as u32;
        for (((oc, ac), bc), h) in out
            .chunks_mut(8)
            .zip(a.chunks(8))
            .zip(b.chunks(8))
            .zip(h0..)
        {
            // Pixel 8h + j: bytes 2j, 2j + 1 of block h.
            let r = keys.block(h);
            for (j, ((o, &aa), &bb)) in oc.iter_mut().zip(ac).zip(bc).enumerate() {
                let s = nibble_sum(&r, j) as f32;
                let z = bb.mul_add(t, aa);
                *o = self.pixel::<STEPS, MM>(z, s);
            }
        }
    }

    /// One pixel's output from its noise-free depth z (NaN: none) and its
    /// integer nibble sum s (as f32, exact).
    #[inline(always)]
    fn pixel<const STEPS: bool, const MM: bool>(&self, z: f32, s: f32) -> f32 {
        let mut d = if STEPS {
            self.sigma_g(z).mul_add(s * self.inv_sd, z)
        } else {
            self.sigma_g_per_unit(z).mul_add(s, z)
        };
        if STEPS {
            let level = round_even((self.offset - 1.0 / d) / self.step);
            let wq = self.offset - level * self.step;
            d = if wq > 0.0 { 1.0 / wq } else { f32::INFINITY };
        }
        if MM {
            let x = d.mul_add(1000.0, MM_BASE);
            if x.to_bits().wrapping_sub(self.mm_lo) <= self.mm_span {
                x.mul_add(0.001, -MM_BASE_M)
            } else {
                0.0
            }
        } else if d >= self.z_min && d <= self.z_max {
            d
        } else {
            0.0
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,aes")]
    unsafe fn noisy_row_avx2(
        &self,
        keys: &RowKeys,
        a: &[f32],
        b: &[f32],
        t: f32,
        out: &mut [f32],
    ) -> bool {
        match (self.step > 0.0, self.noise.quantize_mm) {
            (false, false) => self.row_avx2::<false, false>(keys, a, b, t, out),
            (false, true) => self.row_avx2::<false, true>(keys, a, b, t, out),
            (true, false) => self.row_avx2::<true, false>(keys, a, b, t, out),
            (true, true) => self.row_avx2::<true, true>(keys, a, b, t, out),
        }
    }

    /// The kernel with explicit AVX2: eight pixels (one AES block) per step,
    /// the same operations in the same order as [`Self::row_kernel`]
    /// (blocks without data are zeros in both); false when no pixel has
    /// data.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,aes")]
    unsafe fn row_avx2<const STEPS: bool, const MM: bool>(
        &self,
        keys: &RowKeys,
        a: &[f32],
        b: &[f32],
        t: f32,
        out: &mut [f32],
    ) -> bool {
        use std::arch::x86_64::*;
        let n = out.len().min(a.len()).min(b.len());
        let [k0, k1, k2] = keys
            .k
            .map(|k| _mm_loadu_si128(k.as_ptr() as *const __m128i));
        let lo_tab = _mm_loadu_si128(NIBBLE_LO.as_ptr() as *const __m128i);
        let hi_tab = _mm_loadu_si128(NIBBLE_HI.as_ptr() as *const __m128i);
        let nib = _mm_set1_epi8(0x0f);
        let ones8 = _mm_set1_epi8(1);
        let [gs0, gs1, gs2] = self.gs.map(|x| _mm256_set1_ps(x));
        let inv_sd = _mm256_set1_ps(self.inv_sd);
        let tv = _mm256_set1_ps(t);
        let (sa, sb, c) = (
            _mm256_set1_ps(self.sa),
            _mm256_set1_ps(self.sb),
            _mm256_set1_ps(self.c),
        );
        let (kmm, kstep) = (_mm256_set1_ps(self.k_mm), _mm256_set1_ps(self.k_step));
        let (offset, step) = (_mm256_set1_ps(self.offset), _mm256_set1_ps(self.step));
        let (zero, onef, inf) = (
            _mm256_setzero_ps(),
            _mm256_set1_ps(1.0),
            _mm256_set1_ps(f32::INFINITY),
        );
        let (zmin, zmax) = (_mm256_set1_ps(self.z_min), _mm256_set1_ps(self.z_max));
        let (k1000, magic, milli) = (
            _mm256_set1_ps(1000.0),
            _mm256_set1_ps(ROUND_MAGIC),
            _mm256_set1_ps(0.001),
        );
        let (mm_base, neg_base_m) = (_mm256_set1_ps(MM_BASE), _mm256_set1_ps(-MM_BASE_M));
        // bits − mm_lo ≤ mm_span unsigned, as a signed compare of both
        // sides shifted by 2³¹: (bits − (mm_lo ⊕ 2³¹)) < (mm_span ⊕ 2³¹) + 1.
        let mm_lo = _mm256_set1_epi32((self.mm_lo ^ 0x8000_0000) as i32);
        let mm_lim = _mm256_set1_epi32(((self.mm_span ^ 0x8000_0000) as i32).wrapping_add(1));
        // K₀ + g, g the block counter (module doc).
        let mut ctr = k0;
        let one = _mm_setr_epi32(1, 0, 0, 0);
        let four = _mm_setr_epi32(4, 0, 0, 0);
        let nan_min = _mm_set1_epi32(NAN_BITS_MIN);
        // Passes over chunks of up to 64 pixels: whether any has data, the
        // nibble sums, the noisy depths, then rounding and range. Short
        // dependency chains per pass let many iterations wait in Zen 1's
        // small FP scheduler at once (one pass: ~18 % slower).
        const BLOCKS: usize = 8;
        let mut buf = [_mm256_setzero_ps(); BLOCKS];
        let mut i = 0usize;
        let mut any_data = false;
        while i + 8 <= n {
            let m = ((n - i) / 8).min(BLOCKS);
            // A chunk is dead when every a is a positive NaN (bits at least
            // NAN_BITS_MIN as signed integers): each pixel is no data (0).
            let mut least = _mm256_set1_epi32(i32::MAX);
            for k in 0..m {
                // SAFETY (all loads and stores below): i + 8k + 8 <= n, the
                // length of all three slices.
                let av = _mm256_loadu_si256(a.as_ptr().add(i + 8 * k) as *const __m256i);
                least = _mm256_min_epi32(least, av);
            }
            let least = _mm_min_epi32(
                _mm256_castsi256_si128(least),
                _mm256_extracti128_si256::<1>(least),
            );
            let dead = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmplt_epi32(least, nan_min))) == 0;
            any_data |= !dead;
            if dead {
                for k in 0..m {
                    _mm256_storeu_ps(out.as_mut_ptr().add(i + 8 * k), zero);
                }
                ctr = _mm_add_epi32(ctr, _mm_setr_epi32(m as i32, 0, 0, 0));
                i += 8 * m;
                continue;
            }
            // Each pass works on groups of four blocks one step at a time
            // (the four chains interleaved in program order, so what Zen 1
            // dispatches is mostly ready: ~4 % less CPU than block after
            // block), then on the blocks left one by one.
            let g4 = m / 4 * 4;
            for grp in buf[..g4].chunks_exact_mut(4) {
                let mut x = [ctr; 4];
                for (j, xj) in x.iter_mut().enumerate() {
                    *xj = _mm_add_epi32(ctr, _mm_setr_epi32(j as i32, 0, 0, 0));
                }
                ctr = _mm_add_epi32(ctr, four);
                for xj in x.iter_mut() {
                    *xj = _mm_aesenc_si128(*xj, k1);
                }
                for xj in x.iter_mut() {
                    *xj = _mm_aesenc_si128(*xj, k2);
                }
                let mut lo = [x[0]; 4];
                let mut hi = [x[0]; 4];
                for j in 0..4 {
                    lo[j] = _mm_and_si128(x[j], nib);
                    hi[j] = _mm_and_si128(_mm_srli_epi16::<4>(x[j]), nib);
                }
                for j in 0..4 {
                    lo[j] = _mm_maddubs_epi16(ones8, _mm_shuffle_epi8(lo_tab, lo[j]));
                    hi[j] = _mm_maddubs_epi16(ones8, _mm_shuffle_epi8(hi_tab, hi[j]));
                }
                for (slot, (l, h)) in grp.iter_mut().zip(lo.iter().zip(&hi)) {
                    *slot = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_add_epi16(*l, *h)));
                }
            }
            // (Index loops: `skip` compiled to an out-of-line `nth` here.)
            for slot in buf[g4..m].iter_mut() {
                let x = _mm_aesenc_si128(_mm_aesenc_si128(ctr, k1), k2);
                ctr = _mm_add_epi32(ctr, one);
                let lo = _mm_and_si128(x, nib);
                let hi = _mm_and_si128(_mm_srli_epi16::<4>(x), nib);
                let s16 = _mm_add_epi16(
                    _mm_maddubs_epi16(ones8, _mm_shuffle_epi8(lo_tab, lo)),
                    _mm_maddubs_epi16(ones8, _mm_shuffle_epi8(hi_tab, hi)),
                );
                *slot = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(s16));
            }
            let g4 = if STEPS { 0 } else { g4 };
            for (q, grp) in buf[..g4].chunks_exact_mut(4).enumerate() {
                let base = i + 32 * q;
                let mut z = [zero; 4];
                for (j, zj) in z.iter_mut().enumerate() {
                    let av = _mm256_loadu_ps(a.as_ptr().add(base + 8 * j));
                    let bv = _mm256_loadu_ps(b.as_ptr().add(base + 8 * j));
                    *zj = _mm256_fmadd_ps(bv, tv, av);
                }
                let mut sg = [zero; 4];
                for j in 0..4 {
                    sg[j] = _mm256_fmadd_ps(gs2, z[j], gs1);
                }
                for j in 0..4 {
                    sg[j] = _mm256_fmadd_ps(sg[j], z[j], gs0);
                }
                for j in 0..4 {
                    grp[j] = _mm256_fmadd_ps(sg[j], grp[j], z[j]);
                }
            }
            for (k, slot) in (g4..m).zip(buf[g4..m].iter_mut()) {
                let s = *slot;
                let av = _mm256_loadu_ps(a.as_ptr().add(i + 8 * k));
                let bv = _mm256_loadu_ps(b.as_ptr().add(i + 8 * k));
                let z = _mm256_fmadd_ps(bv, tv, av);
                *slot = if STEPS {
                    // σ_g exactly as Self::sigma_g, then the disparity steps
                    // as Self::pixel, operation for operation.
                    let nrm = _mm256_mul_ps(s, inv_sd);
                    let dz = _mm256_sub_ps(z, c);
                    let sig = _mm256_add_ps(sa, _mm256_mul_ps(_mm256_mul_ps(sb, dz), dz));
                    let z2 = _mm256_mul_ps(z, z);
                    let var = _mm256_sub_ps(
                        _mm256_sub_ps(_mm256_mul_ps(sig, sig), kmm),
                        _mm256_mul_ps(_mm256_mul_ps(kstep, z2), z2),
                    );
                    let sg = _mm256_sqrt_ps(_mm256_max_ps(var, zero));
                    let d = _mm256_fmadd_ps(sg, nrm, z);
                    let x = _mm256_div_ps(_mm256_sub_ps(offset, _mm256_div_ps(onef, d)), step);
                    let level = _mm256_sub_ps(_mm256_add_ps(x, magic), magic);
                    let wq = _mm256_sub_ps(offset, _mm256_mul_ps(level, step));
                    _mm256_blendv_ps(
                        inf,
                        _mm256_div_ps(onef, wq),
                        _mm256_cmp_ps::<_CMP_GT_OQ>(wq, zero),
                    )
                } else {
                    let sg = _mm256_fmadd_ps(_mm256_fmadd_ps(gs2, z, gs1), z, gs0);
                    _mm256_fmadd_ps(sg, s, z)
                };
            }
            for (k, &d) in buf.iter().take(m).enumerate() {
                let o = if MM {
                    let x = _mm256_fmadd_ps(d, k1000, mm_base);
                    let ok =
                        _mm256_cmpgt_epi32(mm_lim, _mm256_sub_epi32(_mm256_castps_si256(x), mm_lo));
                    _mm256_and_ps(
                        _mm256_castsi256_ps(ok),
                        _mm256_fmadd_ps(x, milli, neg_base_m),
                    )
                } else {
                    let ok = _mm256_and_ps(
                        _mm256_cmp_ps::<_CMP_GE_OQ>(d, zmin),
                        _mm256_cmp_ps::<_CMP_LE_OQ>(d, zmax),
                    );
                    _mm256_and_ps(ok, d)
                };
                _mm256_storeu_ps(out.as_mut_ptr().add(i + 8 * k), o);
            }
            i += 8 * m;
        }
        if i < n {
            self.noisy_row_any(keys, &a[i..n], &b[i..n], t, &mut out[i..n], i);
            any_data |= !row_is_dead(&a[i..n]);
        }
        any_data
    }
}

/// The portable noise-free row.
#[inline(always)]
fn clean_row_any(a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
    for ((o, &aa), &bb) in out.iter_mut().zip(a).zip(b) {
        let z = bb.mul_add(t, aa);
        *o = if z.is_nan() { 0.0 } else { z };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn clean_row_avx2(a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
    clean_row_any(a, b, t, out)
}

/// Coefficients (c0, c1, c2) of the quadratic that fits `f` on [lo, hi]
/// best in relative error (weighted least squares at 64 Chebyshev nodes).
fn fit_quadratic(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> [f64; 3] {
    const NODES: usize = 64;
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0);
    for i in 0..NODES {
        let z = mid + half * (std::f64::consts::PI * (i as f64 + 0.5) / NODES as f64).cos();
        let y = f(z);
        let w = 1.0 / y.max(1e-6).powi(2);
        let p = [1.0, z, z * z];
        for j in 0..3 {
            r[j] += w * p[j] * y;
            for k in 0..3 {
                m[j][k] += w * p[j] * p[k];
            }
        }
    }
    // Gaussian elimination with partial pivoting on the 3×3 normal equations.
    for col in 0..3 {
        let piv = (col..3)
            .max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))
            .unwrap_or(col);
        m.swap(col, piv);
        r.swap(col, piv);
        if m[col][col].abs() < 1e-300 {
            return [0.0; 3];
        }
        for row in col + 1..3 {
            let f = m[row][col] / m[col][col];
            let pivot_row = m[col];
            for (x, &p) in m[row].iter_mut().zip(&pivot_row).skip(col) {
                *x -= f * p;
            }
            r[row] -= f * r[col];
        }
    }
    let mut c = [0.0f64; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|k| m[row][k] * c[k]).sum();
        c[row] = (r[row] - s) / m[row][row];
    }
    if c.iter().all(|x| x.is_finite()) {
        c
    } else {
        [0.0; 3]
    }
}

/// Rounds to the nearest integer (ties to even) for |x| < 2²² (the sums
/// here stay far below), with plain additions the compiler vectorises.
#[inline(always)]
fn round_even(x: f32) -> f32 {
    (x + ROUND_MAGIC) - ROUND_MAGIC
}

/// True when the AVX2 + FMA paths may be used.
pub fn have_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// True when the AVX2 + FMA + AES-NI noise kernel may be used.
pub fn have_avx2_aes() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        have_avx2() && std::arch::is_x86_feature_detected!("aes")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normal CDF (erfc by Numerical Recipes' Chebyshev fit,
    /// relative error below 1.2e-7).
    fn phi(x: f64) -> f64 {
        let z = x.abs() / std::f64::consts::SQRT_2;
        let t = 1.0 / (1.0 + 0.5 * z);
        let p = [
            -1.265_512_23,
            1.000_023_68,
            0.374_091_96,
            0.096_784_18,
            -0.186_288_06,
            0.278_868_07,
            -1.135_203_98,
            1.488_515_87,
            -0.822_152_23,
            0.170_872_77,
        ];
        let poly = p.iter().rev().fold(0.0, |acc, &c| acc * t + c);
        let erfc = t * (-z * z + poly).exp();
        if x >= 0.0 {
            1.0 - 0.5 * erfc
        } else {
            0.5 * erfc
        }
    }

    #[test]
    fn software_aes_round_is_aesenc() {
        // FIPS-197: S(0x00) = 0x63, S(0x53) = 0xed, S(0xff) = 0x16.
        let s = sbox();
        assert_eq!((s[0x00], s[0x53], s[0xff]), (0x63, 0xed, 0x16));
        let mut seen = [false; 256];
        s.iter().for_each(|&x| seen[x as usize] = true);
        assert!(seen.iter().all(|&x| x), "the S-box is a permutation");
        #[cfg(target_arch = "x86_64")]
        {
            if !std::arch::is_x86_feature_detected!("aes") {
                eprintln!("SKIP: no AES-NI to compare the software round with");
                return;
            }
            use std::arch::x86_64::*;
            for i in 0..500u64 {
                let mut x = [0u8; 16];
                let mut k = [0u8; 16];
                x[..8].copy_from_slice(&mix64(i).to_le_bytes());
                x[8..].copy_from_slice(&mix64(i + 1000).to_le_bytes());
                k[..8].copy_from_slice(&mix64(i + 2000).to_le_bytes());
                k[8..].copy_from_slice(&mix64(i + 3000).to_le_bytes());
                let mut hw = [0u8; 16];
                // SAFETY: AES-NI is present (checked above); the pointers
                // are to 16-byte arrays.
                unsafe {
                    #[target_feature(enable = "aes")]
                    unsafe fn enc(x: &[u8; 16], k: &[u8; 16], out: &mut [u8; 16]) {
                        let r = _mm_aesenc_si128(
                            _mm_loadu_si128(x.as_ptr() as *const __m128i),
                            _mm_loadu_si128(k.as_ptr() as *const __m128i),
                        );
                        _mm_storeu_si128(out.as_mut_ptr() as *mut __m128i, r);
                    }
                    enc(&x, &k, &mut hw);
                }
                assert_eq!(aes_round(&x, &k), hw, "input {i}");
            }
        }
    }

    #[test]
    fn nibble_sum_has_the_normal_moments_and_cdf() {
        // Exact distribution of the four-term sum: all 16⁴ nibble choices.
        let off = 4 * 128;
        let mut pmf = vec![0.0f64; 2 * off + 1];
        for (l1, l2, h1, h2) in (0..16usize).flat_map(|a| {
            (0..16usize).flat_map(move |b| {
                (0..16usize).flat_map(move |c| (0..16).map(move |d| (a, b, c, d)))
            })
        }) {
            let s = NIBBLE_LO[l1] as i32
                + NIBBLE_LO[l2] as i32
                + NIBBLE_HI[h1] as i32
                + NIBBLE_HI[h2] as i32;
            pmf[(s + off as i32) as usize] += 1.0 / 65_536.0;
        }
        // The kernels' own sum of a block agrees with the definition.
        let block: [u8; 16] = std::array::from_fn(|i| (i as u8).wrapping_mul(37).wrapping_add(11));
        for j in 0..8 {
            let (p, q) = (block[2 * j] as usize, block[2 * j + 1] as usize);
            let s = NIBBLE_LO[p % 16] as i32
                + NIBBLE_LO[q % 16] as i32
                + NIBBLE_HI[p / 16] as i32
                + NIBBLE_HI[q / 16] as i32;
            assert_eq!(nibble_sum(&block, j), s);
        }
        let sd = nibble_sum_sd();
        let (mut m1, mut m2, mut m4, mut reach, mut tail3) = (0.0, 0.0, 0.0, 0.0f64, 0.0);
        let (mut cdf, mut ks) = (0.0, 0.0f64);
        for (i, &p) in pmf.iter().enumerate() {
            if p == 0.0 {
                continue;
            }
            let n = (i as f64 - off as f64) / sd;
            m1 += p * n;
            m2 += p * n * n;
            m4 += p * n.powi(4);
            reach = reach.max(n.abs());
            if n.abs() > 3.0 {
                tail3 += p;
            }
            // Both sides of the step at n.
            ks = ks.max((cdf - phi(n)).abs());
            cdf += p;
            ks = ks.max((cdf - phi(n)).abs());
        }
        assert!(m1.abs() < 1e-12, "mean {m1}");
        assert!((m2 - 1.0).abs() < 1e-12, "variance {m2}");
        assert!((m4 - 3.0).abs() < 0.002, "kurtosis {m4}");
        assert!(ks < 0.003, "largest CDF distance {ks}");
        assert!((4.0..4.5).contains(&reach), "reach {reach}");
        assert!((0.0015..0.0035).contains(&tail3), "P(|N| > 3) = {tail3}");
    }

    #[test]
    fn fitted_sigma_g_is_within_a_tenth_of_a_percent() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let s = DepthSampler::new(n, 0.8, 6.0);
        for i in 0..=520 {
            let z = 0.8 + i as f64 * 0.01;
            let sg = (n.sigma_m(z).powi(2) - 1e-6 / 12.0).sqrt();
            let fit = s.sigma_g_fit(z as f32) as f64;
            assert!((fit / sg - 1.0).abs() < 1e-3, "z {z}: {fit} vs {sg}");
        }
    }

    /// A test row: faces (b = 0) from 1 m to 4.8 m, no-data pixels (NaN)
    /// alone and in a run of whole blocks covering the chunk 128..192, and
    /// an odd length for the kernels' tails.
    fn test_row() -> (Vec<f32>, Vec<f32>) {
        let w = 637;
        let mut a: Vec<f32> = (0..w).map(|i| 1.0 + i as f32 * 0.006).collect();
        for i in (0..w).step_by(97).chain(100..200) {
            a[i] = f32::NAN;
        }
        (a, vec![0.0f32; w])
    }

    #[test]
    fn avx2_and_plain_rows_agree_and_follow_sigma() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let plain_mm = DepthNoise {
            quantize_mm: false,
            ..n
        };
        for noise in [n, plain_mm, n.with_disparity_steps()] {
            let s = DepthSampler::new(noise, 0.8, 6.0);
            let (a, b) = test_row();
            let w = a.len();
            let (mut x, mut y) = (vec![0.0; w], vec![0.0; w]);
            let (mut s2, mut cnt, mut dropped) = (0.0, 0usize, 0usize);
            for row in 0..400u64 {
                let key = stream_key(3, 1, row);
                s.noisy_row_any(&RowKeys::new(key), &a, &b, 0.5, &mut x, 0);
                s.dropout.apply(key, &mut x);
                s.noisy_row(key, &a, &b, 0.5, &mut y);
                for (i, ((&p, &q), &z0)) in x.iter().zip(&y).zip(&a).enumerate() {
                    assert_eq!(p.to_bits(), q.to_bits(), "row {row} pixel {i}: {p} vs {q}");
                    if z0.is_nan() {
                        assert_eq!(p, 0.0);
                    } else if p == 0.0 {
                        dropped += 1;
                    } else {
                        assert!((0.8..=6.0).contains(&p), "{p} out of range");
                        if noise.quantize_mm {
                            let mm = (p as f64 * 1000.0).round();
                            assert_eq!(p, (mm as f32) * 0.001, "{p} is not whole millimetres");
                        }
                        let e = (p - z0) as f64 / noise.sigma_m(z0 as f64);
                        s2 += e * e;
                        cnt += 1;
                    }
                }
            }
            let rms = (s2 / cnt as f64).sqrt();
            let expect = if noise.quantize_mm || noise.disparity_step_per_m > 0.0 {
                1.0
            } else {
                // Without the rounding the Gaussian alone (σ_g < σ) remains.
                (1.0 - 1e-6 / 12.0 / noise.sigma_m(1.0).powi(2)).sqrt()
            };
            assert!(
                (rms - 1.0).abs() < 0.03 && (rms - expect).abs() < 0.03,
                "rms {rms}"
            );
            let drop = dropped as f64 / (cnt + dropped) as f64;
            assert!((drop - 0.01).abs() < 0.001, "dropout {drop}");
        }
    }

    #[test]
    fn kernels_agree_at_any_dropout_and_near_the_range_limits() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        for quantize_mm in [true, false] {
            let mut kept_without = 0.0;
            for dropout in [0.0, 0.3, 0.7, 0.999] {
                let noise = DepthNoise {
                    dropout,
                    quantize_mm,
                    ..n
                };
                let s = DepthSampler::new(noise, 0.8, 6.0);
                // Depths at both limits: about half of the noisy values
                // fall beyond one.
                let w = 203;
                let a: Vec<f32> = (0..w).map(|i| if i % 2 == 0 { 0.8 } else { 6.0 }).collect();
                let b = vec![0.0f32; w];
                let (mut x, mut y) = (vec![0.0; w], vec![0.0; w]);
                let (mut zeros, mut total) = (0usize, 0usize);
                for row in 0..300u64 {
                    let key = stream_key(5, 2, row);
                    s.noisy_row_any(&RowKeys::new(key), &a, &b, 0.0, &mut x, 0);
                    s.dropout.apply(key, &mut x);
                    s.noisy_row(key, &a, &b, 0.0, &mut y);
                    for (&p, &q) in x.iter().zip(&y) {
                        assert_eq!(p.to_bits(), q.to_bits());
                        assert!(p == 0.0 || (0.8..=6.0).contains(&p), "{p} out of range");
                        zeros += (p == 0.0) as usize;
                        total += 1;
                    }
                }
                let kept = 1.0 - zeros as f64 / total as f64;
                if dropout == 0.0 {
                    assert!((0.45..0.7).contains(&kept), "kept {kept} at the limits");
                    kept_without = kept;
                } else {
                    let expect = kept_without * (1.0 - dropout);
                    assert!(
                        (kept - expect).abs() < 0.1 * expect + 0.002,
                        "dropout {dropout}: kept {kept}, expected {expect}"
                    );
                }
            }
        }
    }

    #[test]
    fn millimetre_rounding_is_exact() {
        // 2²³·0.001 is exact in f32, so fma(2²³ + k, 0.001, −that) is k·0.001
        // rounded once, for every millimetre the camera can report.
        assert_eq!(MM_BASE as f64 * 0.001f32 as f64, MM_BASE_M as f64);
        for k in 0..20_000u32 {
            let x = MM_BASE + k as f32;
            assert_eq!(x.mul_add(0.001, -MM_BASE_M), k as f32 * 0.001, "{k} mm");
        }
    }

    #[test]
    fn rows_without_data_are_zero_and_odd_values_agree() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let s = DepthSampler::new(n, 0.8, 6.0);
        let w = 300;
        let b = vec![0.0f32; w];
        let dead = vec![f32::NAN; w];
        assert!(row_is_dead(&dead) && !row_is_dead(&[f32::NAN, 1.0]));
        let mut out = vec![1.0f32; w];
        s.noisy_row(7, &dead, &b, 0.0, &mut out);
        assert!(out.iter().all(|&x| x == 0.0));
        // Negative NaN, infinities, zero and a depth: both kernels alike,
        // nothing out of range.
        let odd = [-f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, 2.0];
        let a: Vec<f32> = (0..w).map(|i| odd[i % odd.len()]).collect();
        let (mut x, mut y) = (vec![0.0; w], vec![0.0; w]);
        for key in 0..20 {
            s.noisy_row_any(&RowKeys::new(key), &a, &b, 0.0, &mut x, 0);
            s.dropout.apply(key, &mut x);
            s.noisy_row(key, &a, &b, 0.0, &mut y);
            for (&p, &q) in x.iter().zip(&y) {
                assert_eq!(p.to_bits(), q.to_bits());
                assert!(p == 0.0 || (0.8..=6.0).contains(&p), "{p}");
            }
        }
    }

    #[test]
    fn dropout_rate_and_count_spread_are_binomial() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let w = 640;
        let a = vec![2.0f32; w];
        let b = vec![0.0f32; w];
        for p in [0.01, 0.05, 0.5, 0.99] {
            let s = DepthSampler::new(DepthNoise { dropout: p, ..n }, 0.8, 6.0);
            let rows = 3000u64;
            let mut out = vec![0.0f32; w];
            let (mut sum, mut sum2) = (0.0, 0.0);
            let mut lag1 = 0.0;
            for row in 0..rows {
                s.noisy_row(stream_key(11, 7, row), &a, &b, 0.0, &mut out);
                let k = out.iter().filter(|&&x| x == 0.0).count() as f64;
                sum += k;
                sum2 += k * k;
                lag1 += out
                    .windows(2)
                    .map(|d| {
                        (((d[0] == 0.0) as u8 as f64) - p) * (((d[1] == 0.0) as u8 as f64) - p)
                    })
                    .sum::<f64>();
            }
            let mean = sum / rows as f64;
            let var = sum2 / rows as f64 - mean * mean;
            let rate = mean / w as f64;
            let q = 1.0 - p;
            // The rarer of dropped and kept within 10 % of its probability.
            let (got, want) = if p <= 0.5 { (rate, p) } else { (1.0 - rate, q) };
            assert!((got / want - 1.0).abs() < 0.1, "p {p}: rate {rate}");
            let bvar = w as f64 * p * q;
            assert!(
                (var / bvar - 1.0).abs() < 0.15,
                "p {p}: count variance {var} vs {bvar}"
            );
            let r = lag1 / (rows as f64 * (w - 1) as f64) / (p * q);
            assert!(r.abs() < 0.01, "p {p}: neighbours' dropout correlation {r}");
        }
        // No dropout and certain dropout.
        let s = DepthSampler::new(DepthNoise { dropout: 0.0, ..n }, 0.8, 6.0);
        let mut out = vec![0.0f32; w];
        s.noisy_row(1, &a, &b, 0.0, &mut out);
        assert!(out.iter().all(|&x| x > 0.0));
        let mut all = DepthSampler::new(n, 0.8, 6.0);
        all.dropout = Dropout::new(1.0);
        all.noisy_row(1, &a, &b, 0.0, &mut out);
        assert!(out.iter().all(|&x| x == 0.0));
    }

    /// N of 640 pixels × `rows` rows at depth 3 m (no rounding or dropout),
    /// recovered from the kernels' output.
    fn normals(seed: u64, frame: u64, rows: u64) -> (Vec<Vec<f64>>, DepthSampler) {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let n = DepthNoise {
            dropout: 0.0,
            quantize_mm: false,
            ..n
        };
        let s = DepthSampler::new(n, 0.8, 6.0);
        let w = 640;
        let a = vec![3.0f32; w];
        let b = vec![0.0f32; w];
        let sg = s.sigma_g_fit(3.0) as f64;
        let rows = (0..rows)
            .map(|r| {
                let mut o = vec![0.0; w];
                s.noisy_row(stream_key(seed, frame, r), &a, &b, 0.0, &mut o);
                o.iter().map(|&x| (x as f64 - 3.0) / sg).collect()
            })
            .collect();
        (rows, s)
    }

    #[test]
    fn kernel_normals_have_the_normal_marginal() {
        let (rows, _) = normals(21, 3, 2000);
        let mut v: Vec<f64> = rows.into_iter().flatten().collect();
        let m = v.len() as f64;
        let mean = v.iter().sum::<f64>() / m;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / m;
        let kurt = v.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / m / (var * var);
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((var - 1.0).abs() < 0.01, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.03, "kurtosis {kurt}");
        v.sort_by(f64::total_cmp);
        let mut ks = 0.0f64;
        let mut i = 0;
        while i < v.len() {
            let mut j = i;
            while j < v.len() && v[j] == v[i] {
                j += 1;
            }
            let f = phi(v[i]);
            ks = ks
                .max((i as f64 / m - f).abs())
                .max((j as f64 / m - f).abs());
            i = j;
        }
        assert!(ks <= 0.005, "KS distance {ks}");
    }

    #[test]
    fn neighbouring_pixels_rows_and_frames_are_uncorrelated() {
        let (rows, _) = normals(9, 4, 300);
        let (next, _) = normals(9, 5, 300);
        let w = rows[0].len();
        let corr = |f: &dyn Fn(usize, usize) -> Option<(f64, f64)>| {
            let (mut sxy, mut m) = (0.0, 0usize);
            for r in 0..rows.len() {
                for c in 0..w {
                    if let Some((x, y)) = f(r, c) {
                        sxy += x * y;
                        m += 1;
                    }
                }
            }
            sxy / m as f64
        };
        // Lags 1 (same bytes' neighbour), 2, 4, 8 (next block), the next
        // row and the same pixel in the next frame.
        for lag in [1usize, 2, 4, 8] {
            let c = corr(&|r, c| (c + lag < w).then(|| (rows[r][c], rows[r][c + lag])));
            assert!(c.abs() < 0.01, "lag {lag}: {c}");
        }
        let c = corr(&|r, c| (r + 1 < rows.len()).then(|| (rows[r][c], rows[r + 1][c])));
        assert!(c.abs() < 0.01, "next row: {c}");
        let c = corr(&|r, c| Some((rows[r][c], next[r][c])));
        assert!(c.abs() < 0.01, "next frame: {c}");
    }

    #[test]
    fn same_seed_gives_the_same_image() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let s = DepthSampler::new(n, 0.8, 6.0);
        let (a, b) = test_row();
        let w = a.len();
        let row = |seed, frame| {
            let mut o = vec![0.0f32; w];
            s.noisy_row(stream_key(seed, frame, 17), &a, &b, 0.5, &mut o);
            o.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(row(1, 2), row(1, 2));
        assert_ne!(row(1, 2), row(1, 3));
        assert_ne!(row(1, 2), row(2, 2));
    }
}
