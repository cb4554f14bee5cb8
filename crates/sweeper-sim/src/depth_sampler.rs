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
//! # N without a Gaussian sampler or a table
//! N is the sum S of four independent uniform bytes (Irwin–Hall with n = 4),
//! centred, scaled to unit variance and bent by the odd cubic
//! x(α + βx²) that also gives it the normal's kurtosis 3 (Fleishman's 1978
//! power method): its largest CDF distance from the standard normal is
//! 0.0021, it reaches ±4.04σ, and P(|N| > 3) = 0.0024 (normal: 0.0027). A
//! pixel then costs a few vector integer and FMA operations and no memory
//! access but its own depth: no gather from a table.
//!
//! # Random numbers
//! The bytes come from AES rounds in counter mode: block g of a row (its
//! pixels 4g … 4g + 3, four bytes each) is two AES encryption rounds
//! (`aesenc`, the x86 AES-NI instruction, or the same round in software) of
//! K₀ ⊕ g under round keys K₁, K₂; after two rounds every output byte
//! depends non-linearly on every input byte. Each (seed, frame, image row)
//! has its own keys, derived with SplitMix64 (Steele, Lea & Flood 2014)
//! hashing, so a pixel's noise depends on nothing else (the rows-only render
//! is bit-identical to the full one). A pixel's dropout draw is 16 bits of a
//! second block sequence of the same row (tag 1 instead of 0 in the
//! counter), so the dropout probability has a resolution of 1/65 536.
//!
//! # Contract with the renderer
//! A row is given as per-pixel a, b and the row's t: the noise-free depth is
//! z = a + b·t (one fused multiply-add), and must be NaN where the pixel sees
//! nothing or z lies outside [z_min, z_max] ([`DepthSampler::in_range`]):
//! the kernel then needs no range test of z, and NaN falls out as no data.

use crate::noise::DepthNoise;
use std::sync::OnceLock;

/// SplitMix64's output function.
#[inline(always)]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The key of one (seed, frame, row) stream.
pub fn stream_key(seed: u64, frame: u64, row: u64) -> u64 {
    mix64(mix64(mix64(seed) ^ frame) ^ row.wrapping_mul(0xd1b5_4a32_d192_ed03))
}

/// The three AES round keys of one row's stream (K₀ is xored with the block
/// counter, K₁ and K₂ are the two rounds' keys).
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

    /// Random block `g` of the row's stream `tag` (0: the normal deviates,
    /// 1: the dropout draws): AES rounds of K₀ ⊕ (g, tag) (two little-endian
    /// 32-bit words in the first eight bytes) under K₁ then K₂, in software.
    pub fn block(&self, g: u32, tag: u32) -> [u8; 16] {
        let mut x = self.k[0];
        let mut ctr = [0u8; 8];
        ctr[..4].copy_from_slice(&g.to_le_bytes());
        ctr[4..].copy_from_slice(&tag.to_le_bytes());
        for (xb, cb) in x.iter_mut().zip(ctr) {
            *xb ^= cb;
        }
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

/// Mean of the sum of four uniform bytes.
const IH_MEAN: i32 = 510;
/// Standard deviation of that sum: √(4·(256² − 1)/12) = √21845.
const IH_SD: f64 = 147.800_541_270_998_05;
/// Fleishman's cubic for the standardised sum x: N = x(α + βx²) has unit
/// variance and kurtosis 3 (solved on the sum's exact distribution; test).
const FLEISHMAN_A: f64 = 0.949_033_278_095_783_6;
const FLEISHMAN_B: f64 = 0.018_642_382_500_609_476;

/// The normal deviate of a byte sum `s` (0..=1020), as the kernels compute
/// it: u = s − 510, N = u·(α' + β'u²) with α' = α/sd, β' = β/sd³.
#[inline(always)]
fn normal_of_sum(s: i32, alpha: f32, beta: f32) -> f32 {
    let u = (s - IH_MEAN) as f32;
    u * (u * u).mul_add(beta, alpha)
}

/// Rounding to the nearest integer (ties to even) by adding 1.5·2²³, valid
/// for |x| < 2²².
const ROUND_MAGIC: f32 = 12_582_912.0;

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
    /// Fleishman's α', β' for the unscaled byte sum.
    alpha: f32,
    beta: f32,
    /// A pixel drops out when its 16-bit draw is below this (0..=65 536).
    drop16: u32,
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
        DepthSampler {
            noise,
            z_min: z_min as f32,
            z_max: z_max as f32,
            sa: (noise.axial_scale * noise.axial_a_m) as f32,
            sb: (noise.axial_scale * noise.axial_b_per_m) as f32,
            c: noise.axial_c_m as f32,
            k_mm: k_mm as f32,
            k_step: (q * q / 12.0) as f32,
            step: q as f32,
            offset: noise.disparity_offset_per_m as f32,
            g: fit_quadratic(sigma_g, z_min, z_max).map(|x| x as f32),
            alpha: (FLEISHMAN_A / IH_SD) as f32,
            beta: (FLEISHMAN_B / (IH_SD * IH_SD * IH_SD)) as f32,
            drop16: (noise.dropout.clamp(0.0, 1.0) * 65_536.0).round() as u32,
        }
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
        let keys = RowKeys::new(key);
        let n = a.len().min(b.len()).min(out.len());
        let (a, b, out) = (&a[..n], &b[..n], &mut out[..n]);
        #[cfg(target_arch = "x86_64")]
        {
            if have_avx2_aes() {
                // SAFETY: the CPU has AVX2, FMA and AES-NI (checked just
                // above), the requirements of the target_feature function.
                unsafe { self.noisy_row_avx2(&keys, a, b, t, out) };
                return;
            }
        }
        self.noisy_row_any(&keys, a, b, t, out, 0);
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
            // Pixel 8h + j: bytes 4j'..4j'+4 of normal block 2h + j/4 (j' =
            // j mod 4), bytes 2j, 2j + 1 of dropout block h.
            let r = [keys.block(2 * h, 0), keys.block(2 * h + 1, 0)];
            let dr = if self.drop16 > 0 {
                keys.block(h, 1)
            } else {
                [0xff; 16]
            };
            for (j, ((o, &aa), &bb)) in oc.iter_mut().zip(ac).zip(bc).enumerate() {
                let q = &r[j / 4][4 * (j % 4)..4 * (j % 4) + 4];
                let s = q.iter().map(|&x| x as i32).sum();
                let n = normal_of_sum(s, self.alpha, self.beta);
                let z = bb.mul_add(t, aa);
                let draw = u16::from_le_bytes([dr[2 * j], dr[2 * j + 1]]) as u32;
                *o = if draw < self.drop16 {
                    0.0
                } else {
                    self.pixel::<STEPS, MM>(z, n)
                };
            }
        }
    }

    /// One pixel's output from its noise-free depth z (NaN: none) and N.
    #[inline(always)]
    fn pixel<const STEPS: bool, const MM: bool>(&self, z: f32, n: f32) -> f32 {
        let mut d = if STEPS {
            self.sigma_g(z).mul_add(n, z)
        } else {
            self.sigma_g_fit(z).mul_add(n, z)
        };
        if STEPS {
            let level = round_even((self.offset - 1.0 / d) / self.step);
            let wq = self.offset - level * self.step;
            d = if wq > 0.0 { 1.0 / wq } else { f32::INFINITY };
        }
        if MM {
            d = (d.mul_add(1000.0, ROUND_MAGIC) - ROUND_MAGIC) * 0.001;
        }
        if d >= self.z_min && d <= self.z_max {
            d
        } else {
            0.0
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,aes")]
    unsafe fn noisy_row_avx2(&self, keys: &RowKeys, a: &[f32], b: &[f32], t: f32, out: &mut [f32]) {
        match (self.step > 0.0, self.noise.quantize_mm) {
            (false, false) => self.row_avx2::<false, false>(keys, a, b, t, out),
            (false, true) => self.row_avx2::<false, true>(keys, a, b, t, out),
            (true, false) => self.row_avx2::<true, false>(keys, a, b, t, out),
            (true, true) => self.row_avx2::<true, true>(keys, a, b, t, out),
        }
    }

    /// The kernel with explicit AVX2: eight pixels (two AES blocks) per step,
    /// the same operations in the same order as [`Self::row_kernel`] (with
    /// the disparity steps, the pixels after N go through the portable
    /// [`Self::pixel`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,aes")]
    unsafe fn row_avx2<const STEPS: bool, const MM: bool>(
        &self,
        keys: &RowKeys,
        a: &[f32],
        b: &[f32],
        t: f32,
        out: &mut [f32],
    ) {
        use std::arch::x86_64::*;
        let n = out.len().min(a.len()).min(b.len());
        let [k0, k1, k2] = keys
            .k
            .map(|k| _mm_loadu_si128(k.as_ptr() as *const __m128i));
        let ones8 = _mm256_set1_epi8(1);
        let ones16 = _mm256_set1_epi16(1);
        let mean = _mm256_set1_epi32(IH_MEAN);
        let (alpha, beta) = (_mm256_set1_ps(self.alpha), _mm256_set1_ps(self.beta));
        let [g0, g1, g2] = self.g.map(|x| _mm256_set1_ps(x));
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
        let mut ctr = _mm_setr_epi32(0, 0, 0, 0);
        let one = _mm_setr_epi32(1, 0, 0, 0);
        let two = _mm_setr_epi32(2, 0, 0, 0);
        let mut dctr = _mm_setr_epi32(0, 1, 0, 0);
        let dropping = self.drop16 > 0;
        let all_drop = self.drop16 > 0xffff;
        // Unsigned 16-bit draw < drop16 as a signed compare of both ⊕ 0x8000.
        let flip = _mm_set1_epi16(i16::MIN);
        let thr = _mm_set1_epi16((self.drop16.min(0xffff) as u16 ^ 0x8000) as i16);
        // Three passes per chunk of 32 pixels: the normal deviates, the
        // noisy depths, then rounding, range and dropout. Each pass's
        // dependency chain is a third as long as all together, so more
        // iterations fit in the out-of-order window (Zen 1's FP scheduler
        // is small): ~4 % less CPU than two passes of 64, images unchanged.
        const CHUNK: usize = 32;
        let mut nbuf = [_mm256_setzero_ps(); CHUNK / 8];
        let mut i = 0usize;
        while i + 8 <= n {
            let m = ((n - i) / 8).min(CHUNK / 8);
            for slot in nbuf.iter_mut().take(m) {
                let x0 = _mm_xor_si128(k0, ctr);
                let x1 = _mm_xor_si128(k0, _mm_add_epi32(ctr, one));
                ctr = _mm_add_epi32(ctr, two);
                let r0 = _mm_aesenc_si128(_mm_aesenc_si128(x0, k1), k2);
                let r1 = _mm_aesenc_si128(_mm_aesenc_si128(x1, k1), k2);
                let r = _mm256_set_m128i(r1, r0);
                let s = _mm256_madd_epi16(_mm256_maddubs_epi16(r, ones8), ones16);
                let u = _mm256_cvtepi32_ps(_mm256_sub_epi32(s, mean));
                *slot = _mm256_mul_ps(u, _mm256_fmadd_ps(_mm256_mul_ps(u, u), beta, alpha));
            }
            for (k, slot) in nbuf.iter_mut().take(m).enumerate() {
                let nrm = *slot;
                // SAFETY (loads): i + 8k + 8 <= n, the length of all three.
                let av = _mm256_loadu_ps(a.as_ptr().add(i + 8 * k));
                let bv = _mm256_loadu_ps(b.as_ptr().add(i + 8 * k));
                let z = _mm256_fmadd_ps(bv, tv, av);
                *slot = if STEPS {
                    // σ_g exactly as Self::sigma_g, then the disparity
                    // steps as Self::pixel, operation for operation.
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
                    let sg = _mm256_fmadd_ps(_mm256_fmadd_ps(g2, z, g1), z, g0);
                    _mm256_fmadd_ps(sg, nrm, z)
                };
            }
            for &d0 in nbuf.iter().take(m) {
                let mut d = d0;
                if MM {
                    d = _mm256_mul_ps(
                        _mm256_sub_ps(_mm256_fmadd_ps(d, k1000, magic), magic),
                        milli,
                    );
                }
                let mut ok = _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GE_OQ>(d, zmin),
                    _mm256_cmp_ps::<_CMP_LE_OQ>(d, zmax),
                );
                if dropping {
                    let dr = _mm_aesenc_si128(_mm_aesenc_si128(_mm_xor_si128(k0, dctr), k1), k2);
                    dctr = _mm_add_epi32(dctr, one);
                    let mut m16 = _mm_cmplt_epi16(_mm_xor_si128(dr, flip), thr);
                    if all_drop {
                        m16 = _mm_set1_epi16(-1);
                    }
                    let m = _mm256_castsi256_ps(_mm256_cvtepi16_epi32(m16));
                    ok = _mm256_andnot_ps(m, ok);
                }
                _mm256_storeu_ps(out.as_mut_ptr().add(i), _mm256_and_ps(ok, d));
                i += 8;
            }
        }
        if i < n {
            self.noisy_row_any(keys, &a[i..n], &b[i..n], t, &mut out[i..n], i);
        }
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
    fn fleishman_sum_of_bytes_has_normal_moments() {
        // Exact distribution of the sum of four uniform bytes.
        let mut pmf = vec![1.0f64; 256];
        for _ in 0..3 {
            let mut next = vec![0.0f64; pmf.len() + 255];
            for (i, &p) in pmf.iter().enumerate() {
                for x in &mut next[i..i + 256] {
                    *x += p;
                }
            }
            pmf = next;
        }
        let total: f64 = pmf.iter().sum();
        let (alpha, beta) = (
            (FLEISHMAN_A / IH_SD) as f32,
            (FLEISHMAN_B / IH_SD.powi(3)) as f32,
        );
        let (mut m1, mut m2, mut m4, mut max) = (0.0, 0.0, 0.0, 0.0f64);
        for (s, &p) in pmf.iter().enumerate() {
            let n = normal_of_sum(s as i32, alpha, beta) as f64;
            let p = p / total;
            m1 += p * n;
            m2 += p * n * n;
            m4 += p * n.powi(4);
            max = max.max(n.abs());
        }
        assert!(m1.abs() < 1e-6, "mean {m1}");
        assert!((m2 - 1.0).abs() < 1e-5, "variance {m2}");
        assert!((m4 - 3.0).abs() < 1e-3, "fourth moment {m4}");
        assert!((max - 4.04).abs() < 0.01, "reach {max}");
        assert!((IH_SD * IH_SD - 21_845.0).abs() < 1e-9);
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

    #[test]
    fn avx2_and_plain_rows_agree_and_follow_sigma() {
        let n = crate::NoiseConfig::preset("kobuki").unwrap().depth;
        let plain_mm = DepthNoise {
            quantize_mm: false,
            ..n
        };
        for noise in [n, plain_mm, n.with_disparity_steps()] {
            let s = DepthSampler::new(noise, 0.8, 6.0);
            // Faces (b = 0) from 1 m to 4.8 m, a few no-data pixels (NaN)
            // and an odd length for the kernels' tails.
            let w = 637;
            let mut a: Vec<f32> = (0..w).map(|i| 1.0 + i as f32 * 0.006).collect();
            for i in (0..w).step_by(97) {
                a[i] = f32::NAN;
            }
            let b = vec![0.0f32; w];
            let (mut x, mut y) = (vec![0.0; w], vec![0.0; w]);
            let (mut s2, mut cnt, mut dropped) = (0.0, 0usize, 0usize);
            for row in 0..400u64 {
                let keys = RowKeys::new(stream_key(3, 1, row));
                s.noisy_row_any(&keys, &a, &b, 0.5, &mut x, 0);
                s.noisy_row(stream_key(3, 1, row), &a, &b, 0.5, &mut y);
                for (i, ((&p, &q), &z0)) in x.iter().zip(&y).zip(&a).enumerate() {
                    assert_eq!(p.to_bits(), q.to_bits(), "row {row} pixel {i}: {p} vs {q}");
                    if z0.is_nan() {
                        assert_eq!(p, 0.0);
                    } else if p == 0.0 {
                        dropped += 1;
                    } else {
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
    fn neighbouring_pixels_and_rows_are_uncorrelated() {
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
        let rows: Vec<Vec<f64>> = (0..300u64)
            .map(|r| {
                let mut o = vec![0.0; w];
                s.noisy_row(stream_key(9, 4, r), &a, &b, 0.0, &mut o);
                o.iter().map(|&x| (x as f64 - 3.0) / sg).collect()
            })
            .collect();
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
        // Lags 1 (same block), 4 (next block), 8, and the next row.
        for lag in [1usize, 2, 4, 8] {
            let c = corr(&|r, c| (c + lag < w).then(|| (rows[r][c], rows[r][c + lag])));
            assert!(c.abs() < 0.01, "lag {lag}: {c}");
        }
        let c = corr(&|r, c| (r + 1 < rows.len()).then(|| (rows[r][c], rows[r + 1][c])));
        assert!(c.abs() < 0.01, "next row: {c}");
    }
}
