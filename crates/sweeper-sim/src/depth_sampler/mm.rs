//! The noisy Kinect image in 16-bit millimetres (ROS 16UC1, what the
//! OpenNI driver publishes), computed in 16-bit integer arithmetic.
//!
//! # Why integers
//! With the millimetre rounding on and no disparity steps, a pixel's output
//! is round(z + σ_g(z)·N) mm. In a level camera's column every pixel of a
//! face has the same z, and every pixel of a horizontal surface in one row
//! has the same z too, so z and σ_g(z) need not be computed per pixel: the
//! renderer hands the kernel, per pixel, three 16-bit numbers prepared once
//! per run ([`MmParams`], kept by [`MmColumns`]), and the kernel works on
//! sixteen pixels per AVX2 operation (the f32 kernel: eight), with integer
//! operations of latency 1 to 4 instead of chains of fused multiply-adds.
//! The image is half the size, and it is what the camera's driver delivers;
//! sweeper-sense turns it into a scan directly
//! (`DepthToScan::convert_mm_into`).
//!
//! # The arithmetic
//! With F = 5 fractional bits: `z_mm` = ⌊1000·z⌋, `frac` = the rest of 1000·z in
//! units of 2⁻ᶠ mm plus ½ mm (for the rounding), `scale` = σ_g(z) in
//! 2⁻ᶠ mm per unit of the nibble sum times 512 (σ_g as the f32 kernel's
//! fitted quadratic). The kernel forms 64·s from the pixel's four nibble
//! terms (s the integer nibble sum, |64·s| ≤ 32 512) and outputs
//!
//! `mm = z_mm + ((frac + mulhrs(64·s, scale)) >> F)`,
//!
//! `mulhrs(a, b)` = (a·b + 2¹⁴) >> 15 (x86 `pmulhrsw`), i.e. 64·s·scale/2¹⁵
//! = s·σ_g in 2⁻ᶠ mm, rounded. That is z + σ_g·N rounded to the millimetre,
//! with z held to 2⁻⁶ mm and σ_g to a part in 2·scale (a part in 400 at the
//! camera's nearest 0.8 m, in 16 000 at 6 m). A millimetre value is
//! reported when it lies in [k_min, k_max], the millimetres whose metres
//! (`mm_to_m`) lie in the camera's range; otherwise, and for pixels without
//! data (all three numbers 0), the pixel is 0.
//!
//! # Surfaces
//! A horizontal surface's depth changes from row to row, so its columns
//! carry the surface's index instead (`plane`; their own three numbers
//! are 0), and each row gets a table of the surfaces' numbers at that row.
//! The kernel looks the first seven up with one byte shuffle per number
//! (`ctrl` holds the shuffle's byte pair 2p, 2p + 1, or 0x80 bytes, which
//! select 0, for a face); a row whose table is longer (a column sees a
//! surface of index 8 or more) takes the portable kernel, which gives the
//! same output.
//!
//! # The range test, where it is needed
//! |mulhrs(64·s, scale)| ≤ scale, so a pixel's output can leave
//! [k_min, k_max] only when its depth is within about 4.3 σ of the range's
//! ends ([`MmNoise::may_leave_range`], exact). [`MmColumns`] counts such
//! faces per chunk of 64 columns; the kernel tests only chunks that have
//! one (or rows whose table has such a surface): on a conference-room lap
//! 95 % of the chunks skip the test. The portable kernel always tests; both
//! give the same output (tested).
//!
//! # Random numbers and speed
//! Pixel 8g + j takes bytes 2j, 2j + 1 of the row's AES block g, exactly as
//! the f32 kernel, so both draw the same N for a pixel (their outputs differ
//! only where the rounding of z to 2⁻⁵ mm flips a millimetre: about 1.6 %
//! of pixels, by 1 mm; tested). On the shared Zen 1 VM (2.78 GHz) the
//! kernel alone takes about 16 cycles per 16 pixels with data: the two AES
//! rounds of the two blocks about 4.6 of them, the byte-pair sums 2.9, the
//! multiply and rounding 4.2 (each measured by leaving it out). The whole
//! noisy row, dropout included, costs about 0.52× the f32 kernel's on rows
//! full of faces (same run).

use super::{
    have_avx2_aes, nibble_sum, nibble_sum_sd, DepthSampler, RowKeys, NIBBLE_HI, NIBBLE_LO,
};
use sweeper_sense::depth::mm_to_m;

/// The `ctrl` of a pixel that sees no horizontal surface.
pub const CTRL_FACE: u16 = 0x8080;

/// The `ctrl` of a pixel seeing surface `p` (1..=7), or of a face (0) or
/// a surface the shuffle cannot reach (≥ 8: the portable kernel).
#[inline]
pub fn ctrl_of(p: u16) -> u16 {
    if (1..8).contains(&p) {
        (2 * p) | ((2 * p + 1) << 8)
    } else {
        CTRL_FACE
    }
}

/// The kernel's three numbers for one noise-free depth (module doc); all
/// zero: no data.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MmParams {
    pub z_mm: u16,
    pub frac: i16,
    pub scale: i16,
}

/// F, the fractional bits of `frac` and of the kernel's sum (module doc).
const FRAC_BITS: i32 = 5;

/// The integer millimetre noise of one [`DepthSampler`].
#[derive(Debug, Clone, PartialEq)]
pub struct MmNoise {
    /// 2^F.
    unit: f64,
    /// scale = c0 + c1·z + c2·z² (σ_g's quadratic times 1000·2^F·512/sd).
    c: [f64; 3],
    /// Reported millimetres k_min ..= k_max.
    k_min: u16,
    span: u16,
}

/// Largest `scale` (keeps frac + mulhrs(64·s, scale) within i16).
const SCALE_MAX: f64 = 32_000.0;

impl MmNoise {
    /// The integer form of `s`'s noise, when it has one: millimetre
    /// rounding, no disparity steps, some millimetre in range, depths below
    /// 60 m and σ_g at most 232 mm (the `high` preset reaches 122 mm at
    /// 6 m; noisier cameras take the f32 kernel).
    pub(super) fn new(s: &DepthSampler) -> Option<MmNoise> {
        if !s.noise.quantize_mm || s.step > 0.0 || !s.z_max.is_finite() || s.z_max > 60.0 {
            return None;
        }
        let (lo, hi) = (s.z_min as f64, s.z_max as f64);
        let g = |z: f64| (s.g[2] as f64 * z + s.g[1] as f64) * z + s.g[0] as f64;
        let sigma_max = [lo, hi, 0.5 * (lo + hi)]
            .iter()
            .map(|&z| g(z).abs())
            .fold(0.0f64, f64::max);
        let per_unit = 1000.0 * 512.0 / nibble_sum_sd();
        let unit = (1u32 << FRAC_BITS) as f64;
        if sigma_max * per_unit * unit > SCALE_MAX {
            return None;
        }
        let c = [0, 1, 2].map(|i| s.g[i] as f64 * per_unit * unit);
        // Reported millimetres: mm_to_m(k) in [z_min, z_max] (monotone in k).
        let k_lo = ((lo * 1000.0).floor() as i64 - 2).clamp(1, 65_535) as u16;
        let k_min = (k_lo..=u16::MAX).find(|&k| mm_to_m(k) >= s.z_min)?;
        let k_hi = ((hi * 1000.0).ceil() as i64 + 2).clamp(1, 65_535) as u16;
        let k_max = (k_min..=k_hi).rev().find(|&k| mm_to_m(k) <= s.z_max)?;
        Some(MmNoise {
            unit,
            c,
            k_min,
            span: k_max - k_min,
        })
    }

    /// The kernel's numbers for a noise-free depth `z` the camera reports
    /// (in [z_min, z_max]; anything else has no data).
    #[inline]
    pub fn params(&self, z: f32, z_min: f32, z_max: f32) -> MmParams {
        if !(z >= z_min && z <= z_max) {
            return MmParams::default();
        }
        let z = z as f64;
        let zm = z * 1000.0;
        let whole = zm as u32;
        let half = self.unit * 0.5;
        let frac = ((zm - whole as f64) * self.unit + 0.5) as i32 + half as i32;
        let scale = ((self.c[2] * z + self.c[1]) * z + self.c[0]).clamp(0.0, SCALE_MAX) + 0.5;
        MmParams {
            z_mm: whole as u16,
            frac: frac as i16,
            scale: scale as i16,
        }
    }

    /// True when a pixel with these numbers can output a millimetre value
    /// outside [k_min, k_max] for some nibble sum (then it needs the range
    /// test; otherwise the test changes nothing). mulhrs(64·s, scale) lies
    /// in [−scale, scale] (|64·s| ≤ 32 512 < 2¹⁵), and the output is
    /// monotone in it. No data (all 0) outputs 0 and needs no test.
    #[inline]
    pub fn may_leave_range(&self, p: MmParams) -> bool {
        if p == MmParams::default() {
            return false;
        }
        let (z, f, s) = (p.z_mm as i32, p.frac as i32, p.scale as i32);
        let lo = z + ((f - s) >> FRAC_BITS);
        let hi = z + ((f + s) >> FRAC_BITS);
        lo < self.k_min as i32 || hi > self.k_min as i32 + self.span as i32
    }

    /// One pixel's output from its numbers and its nibble sum s.
    #[inline(always)]
    fn pixel(&self, p: MmParams, s: i32) -> u16 {
        let a = (64 * s) as i16 as i32;
        let m = ((a * p.scale as i32 + 0x4000) >> 15) as i16;
        let d = p.frac.wrapping_add(m) >> FRAC_BITS;
        let o = p.z_mm.wrapping_add(d as u16);
        if o.wrapping_sub(self.k_min) <= self.span {
            o
        } else {
            0
        }
    }
}

/// One row's inputs to the millimetre kernel: per pixel the numbers of its
/// face (0 for a surface or no data), its surface index (0: none) and
/// shuffle control, and the row's surface table (entry p: surface p's
/// numbers at this row; entry 0 unused).
#[derive(Debug, Clone, Copy)]
pub struct MmRow<'a> {
    pub z_mm: &'a [u16],
    pub frac: &'a [i16],
    pub scale: &'a [i16],
    pub plane: &'a [u16],
    pub ctrl: &'a [u16],
    /// The row's surface table; empty when no pixel of the row sees one.
    pub planes: &'a [MmParams],
    /// Per chunk of 64 pixels ([`CHUNK`]): how many of its faces' outputs
    /// can leave the camera's range ([`MmNoise::may_leave_range`]); the
    /// kernel skips the range test in chunks where none can (and where no
    /// surface of the table can). A missing entry means "test".
    pub near: &'a [u32],
}

/// Pixels per chunk of [`MmRow::near`].
pub const CHUNK: usize = 64;

impl MmRow<'_> {
    fn len(&self) -> usize {
        self.z_mm
            .len()
            .min(self.frac.len())
            .min(self.scale.len())
            .min(self.plane.len())
            .min(self.ctrl.len())
    }

    /// Pixel i's numbers.
    #[inline(always)]
    fn params(&self, i: usize) -> MmParams {
        match self.plane.get(i) {
            Some(&p) if p != 0 => self.planes.get(p as usize).copied().unwrap_or_default(),
            _ => MmParams {
                z_mm: self.z_mm.get(i).copied().unwrap_or(0),
                frac: self.frac.get(i).copied().unwrap_or(0),
                scale: self.scale.get(i).copied().unwrap_or(0),
            },
        }
    }
}

impl DepthSampler {
    /// The integer millimetre kernel's noise, when this noise has one
    /// (millimetre rounding, no disparity steps).
    pub fn mm(&self) -> Option<&MmNoise> {
        self.mm.as_ref()
    }

    /// [`MmNoise::params`] in this sampler's range (zeros without an
    /// integer kernel).
    #[inline]
    pub fn mm_params(&self, z: f32) -> MmParams {
        match &self.mm {
            Some(m) => m.params(z, self.z_min, self.z_max),
            None => MmParams::default(),
        }
    }

    /// Noisy millimetres of one image row from its kernel inputs, with the
    /// row's stream `key` (the same random numbers as [`Self::noisy_row`]).
    /// Writes zeros when this noise has no integer kernel.
    pub fn noisy_row_mm(&self, key: u64, row: &MmRow, out: &mut [u16]) {
        let n = row.len().min(out.len());
        let out = &mut out[..n];
        let Some(mm) = &self.mm else {
            out.fill(0);
            return;
        };
        let keys = RowKeys::new(key);
        // A table past the shuffle's reach: the portable kernel. (A pixel
        // whose surface is missing from the table has no data in both.)
        let far_plane = row.planes.len() > 8;
        #[cfg(target_arch = "x86_64")]
        {
            if !far_plane && have_avx2_aes() {
                // SAFETY: the CPU has AVX2 and AES-NI (checked just above).
                if unsafe { row_mm_avx2(mm, &keys, row, out) } {
                    self.dropout.apply(key, out);
                }
                return;
            }
        }
        let _ = far_plane;
        row_mm_any(mm, &keys, row, out, 0);
        if out.iter().any(|&o| o != 0) {
            self.dropout.apply(key, out);
        }
    }

    /// A row of the f32 kernel turned into millimetres (for noises without
    /// an integer kernel, e.g. with the disparity steps): `scratch` holds
    /// the metres, `out` gets round(1000·z), 0 beyond 65.535 m.
    pub fn noisy_row_f32_to_mm(
        &self,
        key: u64,
        a: &[f32],
        b: &[f32],
        t: f32,
        scratch: &mut [f32],
        out: &mut [u16],
    ) {
        self.noisy_row(key, a, b, t, scratch);
        metres_to_mm(scratch, out);
    }
}

/// Millimetres of depths in metres: round(1000·z), 0 for no data and for
/// depths a 16-bit image cannot hold. Meant for whole millimetres in metres
/// (the f32 kernel's output, k·0.001 rounded once), which it returns
/// exactly: 1000·z lies within 0.004 of k below 65.536 m, so adding ½ and
/// truncating gives k (tested for every k).
pub fn metres_to_mm(z: &[f32], out: &mut [u16]) {
    #[cfg(target_arch = "x86_64")]
    {
        if super::have_avx2() {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { metres_to_mm_avx2(z, out) };
            return;
        }
    }
    metres_to_mm_body(z, out)
}

/// [`metres_to_mm_body`] in AVX2 intrinsics, 16 depths per step (the
/// compiler leaves the saturating float-to-integer cast scalar).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn metres_to_mm_avx2(z: &[f32], out: &mut [u16]) {
    use std::arch::x86_64::*;
    let n = z.len().min(out.len());
    let (k1000, half) = (_mm256_set1_ps(1000.0), _mm256_set1_ps(0.5));
    let (zero, max) = (
        _mm256_setzero_si256(),
        _mm256_set1_epi32(u16::MAX as i32 + 1),
    );
    // cvttps gives i32::MIN for NaN and out-of-range values: not in
    // 1..=65535, so 0, as the plain loop's saturating cast.
    let mm = |p: *const f32| {
        let k = _mm256_cvttps_epi32(_mm256_add_ps(
            _mm256_mul_ps(_mm256_loadu_ps(p), k1000),
            half,
        ));
        let ok = _mm256_and_si256(_mm256_cmpgt_epi32(k, zero), _mm256_cmpgt_epi32(max, k));
        _mm256_and_si256(k, ok)
    };
    let mut i = 0;
    while i + 16 <= n {
        // SAFETY: i + 16 <= n, the length of both slices.
        let (a, b) = (mm(z.as_ptr().add(i)), mm(z.as_ptr().add(i + 8)));
        // packus packs within 128-bit halves: put the quarters back in order.
        let p = _mm256_permute4x64_epi64::<0b11_01_10_00>(_mm256_packus_epi32(a, b));
        _mm256_storeu_si256(out.as_mut_ptr().add(i) as *mut __m256i, p);
        i += 16;
    }
    metres_to_mm_body(&z[i..n], &mut out[i..n]);
}

/// Plain Rust the compiler vectorises (no library rounding call).
#[inline(always)]
fn metres_to_mm_body(z: &[f32], out: &mut [u16]) {
    for (o, &z) in out.iter_mut().zip(z) {
        // `as` saturates and maps NaN to 0.
        let k = (z * 1000.0 + 0.5) as i32;
        *o = if (1..=u16::MAX as i32).contains(&k) {
            k as u16
        } else {
            0
        };
    }
}

/// The portable kernel from pixel `first` (a multiple of 8) on; `out`
/// starts at that pixel, `row` at pixel 0.
fn row_mm_any(mm: &MmNoise, keys: &RowKeys, row: &MmRow, out: &mut [u16], first: usize) {
    for (g, oc) in out.chunks_mut(8).enumerate() {
        let h = first / 8 + g;
        let r = keys.block(h as u32);
        for (j, o) in oc.iter_mut().enumerate() {
            *o = mm.pixel(row.params(8 * h + j), nibble_sum(&r, j));
        }
    }
}

/// The kernel with explicit AVX2 operations, sixteen pixels (two AES blocks)
/// per step; false when no pixel has data (then the row is zeros).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,aes")]
unsafe fn row_mm_avx2(mm: &MmNoise, keys: &RowKeys, row: &MmRow, out: &mut [u16]) -> bool {
    if row.planes.is_empty() {
        row_mm_avx2_body::<false>(mm, keys, row, out)
    } else {
        row_mm_avx2_body::<true>(mm, keys, row, out)
    }
}

/// [`row_mm_avx2`] for rows with (`PLANES`) or without surfaces: fewer
/// live registers without them, and only then are chunks of 64 pixels
/// without data skipped (rows with surfaces rarely have such chunks, and
/// computing them gives zeros too).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,aes")]
#[inline]
unsafe fn row_mm_avx2_body<const PLANES: bool>(
    mm: &MmNoise,
    keys: &RowKeys,
    row: &MmRow,
    out: &mut [u16],
) -> bool {
    use std::arch::x86_64::*;
    let n = out.len().min(row.len());
    let [k0, k1, k2] = keys
        .k
        .map(|k| _mm_loadu_si128(k.as_ptr() as *const __m128i));
    let wide = |p: *const i8| _mm256_broadcastsi128_si256(_mm_loadu_si128(p as *const __m128i));
    let lo_tab = wide(NIBBLE_LO.as_ptr());
    let hi_tab = wide(NIBBLE_HI.as_ptr());
    let nib = _mm256_set1_epi8(0x0f);
    let c64 = _mm256_set1_epi8(64);
    let kmin = _mm256_set1_epi16(mm.k_min as i16);
    let span = _mm256_set1_epi16(mm.span as i16);
    // The surface table as three 8-lane registers, in both halves (entry 0
    // and missing entries 0).
    let mut tz = [0u16; 8];
    let mut tf = [0i16; 8];
    let mut ts = [0i16; 8];
    for (p, e) in row.planes.iter().enumerate().take(8) {
        (tz[p], tf[p], ts[p]) = (e.z_mm, e.frac, e.scale);
    }
    let tz = wide(tz.as_ptr() as *const i8);
    let tf = wide(tf.as_ptr() as *const i8);
    let ts = wide(ts.as_ptr() as *const i8);
    let (pz, pf, ps, pc) = (
        row.z_mm.as_ptr(),
        row.frac.as_ptr(),
        row.scale.as_ptr(),
        row.ctrl.as_ptr(),
    );
    let po = out.as_mut_ptr();
    let (one, two) = (_mm_setr_epi32(1, 0, 0, 0), _mm_setr_epi32(2, 0, 0, 0));
    // A surface that can leave the range: every chunk is tested.
    let planes_near = row.planes.iter().any(|&p| mm.may_leave_range(p));
    // Sixteen pixels (two AES blocks, one per 128-bit half) per step, over
    // chunks of 64.
    let n16 = n / 16 * 16;
    let mut any = false;
    let mut chunk = 0usize;
    while chunk < n16 {
        let end = (chunk + CHUNK).min(n16);
        if !PLANES {
            let mut acc = _mm256_setzero_si256();
            let mut j = chunk;
            while j < end {
                // SAFETY (all loads and stores): j + 16 <= n16 <= every
                // slice's length.
                acc = _mm256_or_si256(acc, _mm256_loadu_si256(pz.add(j) as *const __m256i));
                j += 16;
            }
            if _mm256_testz_si256(acc, acc) != 0 {
                let mut j = chunk;
                while j < end {
                    _mm256_storeu_si256(po.add(j) as *mut __m256i, _mm256_setzero_si256());
                    j += 16;
                }
                chunk = end;
                continue;
            }
        }
        any = true;
        let test = planes_near || row.near.get(chunk / CHUNK).is_none_or(|&k| k > 0);
        // Blocks j/8 and j/8 + 1 of the row's stream: K₀ + g (module doc).
        let mut ctr = _mm_add_epi32(k0, _mm_cvtsi32_si128((chunk / 8) as i32));
        let mut j = chunk;
        // One step: the noisy millimetres of pixels j..j + 16, before the
        // range test.
        macro_rules! step {
            () => {{
                let x0 = ctr;
                let x1 = _mm_add_epi32(ctr, one);
                ctr = _mm_add_epi32(ctr, two);
                let x0 = _mm_aesenc_si128(_mm_aesenc_si128(x0, k1), k2);
                let x1 = _mm_aesenc_si128(_mm_aesenc_si128(x1, k1), k2);
                let x = _mm256_set_m128i(x1, x0);
                let lo = _mm256_and_si256(x, nib);
                let hi = _mm256_and_si256(_mm256_srli_epi16::<4>(x), nib);
                let s64 = _mm256_add_epi16(
                    _mm256_maddubs_epi16(c64, _mm256_shuffle_epi8(lo_tab, lo)),
                    _mm256_maddubs_epi16(c64, _mm256_shuffle_epi8(hi_tab, hi)),
                );
                let mut z = _mm256_loadu_si256(pz.add(j) as *const __m256i);
                let mut f = _mm256_loadu_si256(pf.add(j) as *const __m256i);
                let mut s = _mm256_loadu_si256(ps.add(j) as *const __m256i);
                if PLANES {
                    let c = _mm256_loadu_si256(pc.add(j) as *const __m256i);
                    z = _mm256_or_si256(z, _mm256_shuffle_epi8(tz, c));
                    f = _mm256_or_si256(f, _mm256_shuffle_epi8(tf, c));
                    s = _mm256_or_si256(s, _mm256_shuffle_epi8(ts, c));
                }
                let d = _mm256_srai_epi16::<FRAC_BITS>(_mm256_add_epi16(
                    f,
                    _mm256_mulhrs_epi16(s64, s),
                ));
                _mm256_add_epi16(z, d)
            }};
        }
        if test {
            while j < end {
                let o = step!();
                let t = _mm256_subs_epu16(_mm256_sub_epi16(o, kmin), span);
                let o = _mm256_and_si256(o, _mm256_cmpeq_epi16(t, _mm256_setzero_si256()));
                _mm256_storeu_si256(po.add(j) as *mut __m256i, o);
                j += 16;
            }
        } else {
            while j < end {
                let o = step!();
                _mm256_storeu_si256(po.add(j) as *mut __m256i, o);
                j += 16;
            }
        }
        chunk = end;
    }
    if n16 < n {
        row_mm_any(mm, keys, row, &mut out[n16..n], n16);
        any |= out[n16..n].iter().any(|&o| o != 0);
    }
    any
}

/// The kernel's inputs kept per column while a renderer fills an image row
/// by row: a run starting in a column sets the column's numbers (a face)
/// or its surface index, a run ending clears them, and each row's surface
/// table is computed from the surfaces some column sees.
#[derive(Debug, Clone, Default)]
pub struct MmColumns {
    z_mm: Vec<u16>,
    frac: Vec<i16>,
    scale: Vec<i16>,
    plane: Vec<u16>,
    ctrl: Vec<u16>,
    /// Per surface index: b = h − height, its slot in `cache`, and how
    /// many columns see it in the current row.
    plane_b: Vec<f32>,
    plane_slot: Vec<usize>,
    active: Vec<u32>,
    /// The current row's surface table.
    table: Vec<MmParams>,
    /// Per chunk of [`CHUNK`] columns, how many faces' outputs can leave
    /// the range, and per column whether its face is one.
    near: Vec<u32>,
    near_col: Vec<bool>,
    /// The noise of this frame (copied from the sampler at `reset`).
    noise: Option<(MmNoise, f32, f32)>,
    /// Surfaces' numbers per row, kept from frame to frame (the floor is
    /// the same surface in every frame): per surface b's bits, per row the
    /// inverse slope's bits they were computed for and the numbers.
    cache: Vec<(u32, Vec<(u32, MmParams)>)>,
}

/// Surfaces whose numbers [`MmColumns`] keeps between frames.
const CACHED_SURFACES: usize = 64;

impl MmColumns {
    /// A frame of `w` columns seeing nothing yet, whose horizontal surfaces
    /// 1, 2, … lie at b = h − height (in `plane_b`'s order), drawn with
    /// `sampler`'s integer noise.
    pub fn reset(
        &mut self,
        w: usize,
        plane_b: impl IntoIterator<Item = f32>,
        sampler: &DepthSampler,
    ) {
        self.z_mm.clear();
        self.z_mm.resize(w, 0);
        self.frac.clear();
        self.frac.resize(w, 0);
        self.scale.clear();
        self.scale.resize(w, 0);
        self.plane.clear();
        self.plane.resize(w, 0);
        self.ctrl.clear();
        self.ctrl.resize(w, CTRL_FACE);
        self.near.clear();
        self.near.resize(w.div_ceil(CHUNK), 0);
        self.near_col.clear();
        self.near_col.resize(w, false);
        let noise = sampler
            .mm()
            .map(|m| (m.clone(), sampler.z_min, sampler.z_max));
        if noise != self.noise {
            self.cache.clear();
            self.noise = noise;
        }
        self.plane_b.clear();
        self.plane_b.push(0.0);
        self.plane_b.extend(plane_b);
        if self.cache.len() + self.plane_b.len() > CACHED_SURFACES {
            self.cache.clear();
        }
        self.plane_slot.clear();
        for &b in &self.plane_b {
            let key = b.to_bits();
            let slot = match self.cache.iter().position(|c| c.0 == key) {
                Some(i) => i,
                None => {
                    self.cache.push((key, Vec::new()));
                    self.cache.len() - 1
                }
            };
            self.plane_slot.push(slot);
        }
        self.active.clear();
        self.active.resize(self.plane_b.len(), 0);
    }

    /// Column `u` sees nothing from now on.
    pub fn end(&mut self, u: usize) {
        let n = self.z_mm.len();
        if u >= n {
            return;
        }
        let (plane, near_col) = (&mut self.plane[..n], &mut self.near_col[..n]);
        let p = plane[u] as usize;
        if p != 0 {
            if let Some(a) = self.active.get_mut(p) {
                *a = a.saturating_sub(1);
            }
        }
        if near_col[u] {
            if let Some(k) = self.near.get_mut(u / CHUNK) {
                *k = k.saturating_sub(1);
            }
        }
        plane[u] = 0;
        near_col[u] = false;
        self.z_mm[u] = 0;
        self.frac[..n][u] = 0;
        self.scale[..n][u] = 0;
        self.ctrl[..n][u] = CTRL_FACE;
    }

    /// Column `u` starts seeing surface `plane` (1, 2, …), or for
    /// `plane` 0 a face at depth `z` m.
    pub fn start(&mut self, u: usize, plane: u16, z: f32) {
        let n = self.z_mm.len();
        if u >= n {
            return;
        }
        let Some((mm, z_min, z_max)) = &self.noise else {
            return;
        };
        if plane != 0 {
            self.plane[..n][u] = plane;
            self.ctrl[..n][u] = ctrl_of(plane);
            if let Some(a) = self.active.get_mut(plane as usize) {
                *a += 1;
            }
            return;
        }
        let d = mm.params(z, *z_min, *z_max);
        self.z_mm[u] = d.z_mm;
        self.frac[..n][u] = d.frac;
        self.scale[..n][u] = d.scale;
        if mm.may_leave_range(d) {
            self.near_col[..n][u] = true;
            if let Some(k) = self.near.get_mut(u / CHUNK) {
                *k += 1;
            }
        }
    }

    /// The table of row `v` with inverse slope `t`: up to the last surface
    /// some column sees (empty when none does).
    pub fn fill_table(&mut self, v: usize, t: f32) {
        self.table.clear();
        let Some(last) = self.active.iter().rposition(|&a| a > 0) else {
            return;
        };
        let Some((mm, z_min, z_max)) = &self.noise else {
            return;
        };
        self.table.resize(last + 1, MmParams::default());
        for p in 1..=last {
            if self.active[p] == 0 {
                continue;
            }
            let (Some(&b), Some(&slot)) = (self.plane_b.get(p), self.plane_slot.get(p)) else {
                continue;
            };
            let Some((_, rows)) = self.cache.get_mut(slot) else {
                continue;
            };
            if rows.len() <= v {
                rows.resize(v + 1, (f32::NAN.to_bits(), MmParams::default()));
            }
            let (bits, d) = &mut rows[v];
            if *bits != t.to_bits() {
                // The depth the f32 kernel computes: fma(b, t, 0) = b·t.
                *d = mm.params(b * t, *z_min, *z_max);
                *bits = t.to_bits();
            }
            self.table[p] = *d;
        }
    }

    /// The current row's kernel inputs.
    pub fn row(&self) -> MmRow<'_> {
        MmRow {
            z_mm: &self.z_mm,
            frac: &self.frac,
            scale: &self.scale,
            plane: &self.plane,
            ctrl: &self.ctrl,
            planes: &self.table,
            near: &self.near,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::stream_key;
    use super::*;
    use crate::noise::DepthNoise;

    fn kobuki() -> DepthNoise {
        crate::NoiseConfig::preset("kobuki").unwrap().depth
    }

    /// Per pixel: face numbers (z_mm, frac, scale), surface index, ctrl.
    type Inputs = (Vec<u16>, Vec<i16>, Vec<i16>, Vec<u16>, Vec<u16>);

    /// A row of faces between 0.7 and 6.1 m, no data every 13th pixel, a
    /// dead stretch, and (when `planes`) surfaces 1..=3 on some pixels.
    fn inputs(s: &DepthSampler, w: usize, planes: bool) -> Inputs {
        let (mut z, mut f, mut sc) = (vec![0u16; w], vec![0i16; w], vec![0i16; w]);
        let (mut pl, mut ctrl) = (vec![0u16; w], vec![CTRL_FACE; w]);
        for i in 0..w {
            let p = if planes && i % 5 == 1 {
                1 + (i / 5 % 3) as u16
            } else {
                0
            };
            if p != 0 {
                pl[i] = p;
                ctrl[i] = ctrl_of(p);
                continue;
            }
            if i % 13 == 0 || (100..200).contains(&i) {
                continue;
            }
            let d = s.mm_params(0.7 + (i as f32 * 0.0137) % 5.4);
            (z[i], f[i], sc[i]) = (d.z_mm, d.frac, d.scale);
        }
        (z, f, sc, pl, ctrl)
    }

    #[test]
    fn avx2_and_portable_agree_and_follow_sigma() {
        for noise in [kobuki(), crate::NoiseConfig::preset("high").unwrap().depth] {
            let s = DepthSampler::new(noise, 0.8, 6.0);
            let mm = s.mm().expect("integer kernel");
            for planes in [false, true] {
                let w = 637;
                let (z, f, sc, pl, ctrl) = inputs(&s, w, planes);
                let table: Vec<MmParams> = if planes {
                    [0.0, 1.3, 2.9, 5.7]
                        .iter()
                        .map(|&d| s.mm_params(d))
                        .collect()
                } else {
                    Vec::new()
                };
                // Per chunk, the faces whose output can leave the range:
                // the kernel tests only those chunks.
                let near: Vec<u32> = (0..w.div_ceil(CHUNK))
                    .map(|c| {
                        (c * CHUNK..((c + 1) * CHUNK).min(w))
                            .filter(|&i| {
                                mm.may_leave_range(MmParams {
                                    z_mm: z[i],
                                    frac: f[i],
                                    scale: sc[i],
                                })
                            })
                            .count() as u32
                    })
                    .collect();
                assert!(near.contains(&0) && near.iter().any(|&k| k > 0));
                let row = MmRow {
                    z_mm: &z,
                    frac: &f,
                    scale: &sc,
                    plane: &pl,
                    ctrl: &ctrl,
                    planes: &table,
                    near: &near,
                };
                let (mut x, mut y) = (vec![0u16; w], vec![0u16; w]);
                let (mut s2, mut cnt, mut dropped) = (0.0, 0usize, 0usize);
                for r in 0..300u64 {
                    let key = stream_key(3, 1, r);
                    row_mm_any(mm, &RowKeys::new(key), &row, &mut x, 0);
                    s.dropout.apply(key, &mut x);
                    s.noisy_row_mm(key, &row, &mut y);
                    assert_eq!(x, y, "row {r}");
                    for (i, &o) in y.iter().enumerate() {
                        let p = row.params(i);
                        if p.z_mm == 0 {
                            assert_eq!(o, 0);
                            continue;
                        }
                        let z0 = p.z_mm as f64 / 1000.0
                            + (p.frac as f64 - 0.5 * mm.unit) / mm.unit / 1000.0;
                        // Well inside the range nothing is cut off.
                        if !(0.9..=5.0).contains(&z0) {
                            assert!(o == 0 || (800..=6000).contains(&o), "{o} mm out of range");
                            continue;
                        }
                        if o == 0 {
                            dropped += 1;
                            continue;
                        }
                        assert!((800..=6000).contains(&o), "{o} mm out of range");
                        let e = (mm_to_m(o) as f64 - z0) / noise.sigma_m(z0);
                        s2 += e * e;
                        cnt += 1;
                    }
                }
                let rms = (s2 / cnt as f64).sqrt();
                assert!((rms - 1.0).abs() < 0.03, "rms {rms} (planes {planes})");
                let drop = dropped as f64 / (cnt + dropped) as f64;
                assert!(
                    (drop - noise.dropout).abs() < 0.25 * noise.dropout,
                    "dropout {drop}"
                );
            }
        }
    }

    #[test]
    fn params_hold_the_depth_and_sigma() {
        let s = DepthSampler::new(kobuki(), 0.8, 6.0);
        let mm = s.mm().unwrap();
        assert_eq!(mm.unit, 32.0);
        for i in 0..5200 {
            let z = 0.8 + i as f32 * 0.001;
            let p = s.mm_params(z);
            let held = p.z_mm as f64 + (p.frac as f64 - 16.0) / 32.0;
            assert!((held - z as f64 * 1000.0).abs() <= 1.0 / 64.0 + 1e-9, "{z}");
            let sigma = p.scale as f64 * nibble_sum_sd() / 512.0 / 32.0;
            let want = s.sigma_g_fit(z) as f64 * 1000.0;
            // Half a step of scale, plus f32's rounding of the fit.
            let step = nibble_sum_sd() / 512.0 / 32.0;
            assert!((sigma - want).abs() <= 0.5 * step + 1e-5 * want, "{z}");
        }
        assert_eq!(s.mm_params(0.79), MmParams::default());
        assert_eq!(s.mm_params(f32::NAN), MmParams::default());
        // Far-off rounding: exactly the millimetres of the range.
        assert_eq!((mm.k_min, mm.k_min + mm.span), (800, 6000));
    }

    #[test]
    fn metres_to_mm_recovers_every_millimetre() {
        let k: Vec<u16> = (0..=u16::MAX).collect();
        // As the f32 kernel writes them (k·0.001 rounded once) and as a
        // 16-bit image is read (k / 1000).
        for m in [
            k.iter().map(|&k| k as f32 * 0.001).collect::<Vec<f32>>(),
            k.iter().map(|&k| mm_to_m(k)).collect(),
        ] {
            let mut out = vec![7u16; k.len()];
            metres_to_mm(&m, &mut out);
            assert_eq!(out, k);
        }
        let odd = [
            f32::NAN,
            -1.0,
            0.0,
            65.6,
            f32::INFINITY,
            1e-4,
            -0.0,
            65.5355,
        ];
        let zs: Vec<f32> = (0..37).map(|i| odd[i % odd.len()]).collect();
        let mut out = vec![7u16; zs.len()];
        metres_to_mm(&zs, &mut out);
        assert!(out.iter().all(|&k| k == 0), "{out:?}");
        let mut plain = vec![7u16; k.len()];
        let m: Vec<f32> = k.iter().map(|&k| mm_to_m(k) + 0.0004).collect();
        metres_to_mm_body(&m, &mut plain);
        let mut fast = vec![7u16; k.len()];
        metres_to_mm(&m, &mut fast);
        assert_eq!(plain, fast);
    }

    #[test]
    fn noises_without_an_integer_form_fall_back() {
        let steps = DepthSampler::new(kobuki().with_disparity_steps(), 0.8, 6.0);
        assert!(steps.mm().is_none());
        let metres = DepthSampler::new(
            DepthNoise {
                quantize_mm: false,
                ..kobuki()
            },
            0.8,
            6.0,
        );
        assert!(metres.mm().is_none());
        let (a, b) = (vec![2.0f32; 64], vec![0.0f32; 64]);
        let (mut m, mut out) = (vec![0.0f32; 64], vec![0u16; 64]);
        steps.noisy_row_f32_to_mm(9, &a, &b, 0.0, &mut m, &mut out);
        for (&z, &k) in m.iter().zip(&out) {
            assert_eq!(k, (z as f64 * 1000.0).round() as u16);
        }
    }

    #[test]
    fn same_key_same_noise_as_the_f32_kernel_draws() {
        // Both kernels read a pixel's nibbles from the same AES block, so a
        // face's integer and f32 outputs differ only by the rounding of the
        // representation (at most 1 mm), pixel for pixel.
        let s = DepthSampler::new(
            DepthNoise {
                dropout: 0.0,
                ..kobuki()
            },
            0.8,
            6.0,
        );
        let w = 640;
        let zs: Vec<f32> = (0..w).map(|i| 0.9 + i as f32 * 0.0077).collect();
        let params: Vec<MmParams> = zs.iter().map(|&z| s.mm_params(z)).collect();
        let z: Vec<u16> = params.iter().map(|p| p.z_mm).collect();
        let f: Vec<i16> = params.iter().map(|p| p.frac).collect();
        let sc: Vec<i16> = params.iter().map(|p| p.scale).collect();
        let (pl, ctrl) = (vec![0u16; w], vec![CTRL_FACE; w]);
        let row = MmRow {
            z_mm: &z,
            frac: &f,
            scale: &sc,
            plane: &pl,
            ctrl: &ctrl,
            planes: &[],
            near: &[],
        };
        let (mut x, mut y) = (vec![0u16; w], vec![0.0f32; w]);
        let b = vec![0.0f32; w];
        let mut differ = 0;
        for r in 0..50u64 {
            let key = stream_key(1, 2, r);
            s.noisy_row_mm(key, &row, &mut x);
            s.noisy_row(key, &zs, &b, 0.0, &mut y);
            for (&k, &m) in x.iter().zip(&y) {
                let k2 = (m as f64 * 1000.0).round() as i32;
                assert!((k as i32 - k2).abs() <= 1, "{k} vs {k2}");
                differ += (k as i32 != k2) as usize;
            }
        }
        // z is held to 1/64 mm: a few per cent of the pixels round the
        // other way.
        assert!(differ < 50 * w * 3 / 100, "{differ} pixels differ");
    }
}
