//! Exact Euclidean distance transform in linear time.
//!
//! Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions",
//! Theory of Computing 8 (2012): the squared distance to the nearest obstacle
//! is separable, so one pass along each column (here: the distance along the
//! column to the nearest obstacle, two sweeps) followed by the lower envelope
//! of parabolas along each row gives the exact result in O(cells).
//!
//! Distances are in cells between cell centres. Squared distances are whole
//! numbers and stay exact (integers, or f64 below 2^53) until the final
//! square root.

use crate::grid::{CellState, OccupancyGrid};

/// Squared distance value meaning "no obstacle at all" (or, in a bounded
/// transform, "farther than the bound").
pub const NO_OBSTACLE: u64 = u64::MAX;

/// Exact Euclidean distance, in cells, from each cell centre to the nearest
/// obstacle cell centre (grid order); `f32::INFINITY` when the grid has no
/// obstacle. Obstacle cells are 0.
pub fn distance_transform(
    grid: &OccupancyGrid,
    is_obstacle: impl Fn(CellState) -> bool,
) -> Vec<f32> {
    let cells = grid.cells();
    let w = grid.width();
    let mut out = vec![0f32; cells.len()];
    transform(
        w,
        grid.height(),
        |i| is_obstacle(cells[i]),
        u32::MAX,
        |r, d2: &[u64]| {
            for (o, &k) in out[r * w..(r + 1) * w].iter_mut().zip(d2) {
                *o = if k == NO_OBSTACLE {
                    f32::INFINITY
                } else {
                    (k as f64).sqrt() as f32
                };
            }
        },
    );
    out
}

/// Squared Euclidean distance (cells²) to the nearest `true` cell of a
/// `width × height` mask in row-major order; [`NO_OBSTACLE`] where none.
///
/// # Panics
/// If `mask.len() != width * height`.
pub fn squared_distance_transform(width: usize, height: usize, mask: &[bool]) -> Vec<u64> {
    squared_distance_transform_within(width, height, mask, u32::MAX)
}

/// [`squared_distance_transform`] exact up to `bound_cells`: every cell
/// whose nearest obstacle is at most `bound_cells` away gets its exact
/// squared distance; farther cells get [`NO_OBSTACLE`] or a value above
/// `bound_cells²`. For "is this cell farther than r from every obstacle"
/// with a small r (a robot radius), where a windowed row pass is several
/// times faster than the full transform.
///
/// # Panics
/// If `mask.len() != width * height`.
pub fn squared_distance_transform_within(
    width: usize,
    height: usize,
    mask: &[bool],
    bound_cells: u32,
) -> Vec<u64> {
    assert_eq!(
        mask.len(),
        width * height,
        "mask size must be width × height"
    );
    let mut out = vec![0u64; mask.len()];
    transform(
        width,
        height,
        |i| mask[i],
        bound_cells,
        |r, d2: &[u64]| out[r * width..(r + 1) * width].copy_from_slice(d2),
    );
    out
}

/// The transform core. `obstacle(i)` tells obstacle cells; column distances
/// beyond `bound_cells` count as "far" (exact results are kept for every
/// squared distance ≤ `bound_cells²`; farther cells may read [`NO_OBSTACLE`]).
/// `row_done(row, d2)` receives each row's squared distances in turn.
pub(crate) fn transform(
    width: usize,
    height: usize,
    obstacle: impl Fn(usize) -> bool,
    bound_cells: u32,
    row_done: impl FnMut(usize, &[u64]),
) {
    if width == 0 || height == 0 {
        return;
    }
    if bound_cells < u32::from(WINDOW_MAX) {
        // A small bound (an inflation radius): windowed row pass.
        let far = (bound_cells + 1) as u8;
        return transform_with::<u8>(width, height, obstacle, far, true, row_done);
    }
    // No column distance exceeds height − 1, so `far` ≤ height keeps the
    // column buffer as narrow as the bound allows (less memory traffic).
    let far = u64::from(bound_cells).saturating_add(1).min(height as u64);
    if far <= u64::from(u8::MAX) {
        transform_with::<u8>(width, height, obstacle, far as u8, false, row_done)
    } else if far <= u64::from(u16::MAX) {
        transform_with::<u16>(width, height, obstacle, far as u16, false, row_done)
    } else {
        let far = u32::try_from(far).unwrap_or(u32::MAX);
        transform_with::<u32>(width, height, obstacle, far, false, row_done)
    }
}

/// An unsigned column-distance type.
trait ColDist: Copy + Ord + Into<u64> {
    const ZERO: Self;
    fn succ(self) -> Self;
}
macro_rules! col_dist {
    ($($t:ty),*) => {$(
        impl ColDist for $t {
            const ZERO: Self = 0;
            #[inline]
            fn succ(self) -> Self {
                self.saturating_add(1)
            }
        }
    )*};
}
col_dist!(u8, u16, u32);

fn transform_with<T: ColDist>(
    width: usize,
    height: usize,
    obstacle: impl Fn(usize) -> bool,
    far: T,
    windowed: bool,
    mut row_done: impl FnMut(usize, &[u64]),
) {
    // Pass 1: along columns, distance (in cells) to the nearest obstacle in
    // the same column, capped at `far`; row by row so memory is read in order.
    let mut col = vec![far; width * height];
    for (c, d) in col[..width].iter_mut().enumerate() {
        if obstacle(c) {
            *d = T::ZERO;
        }
    }
    for r in 1..height {
        let (prev, cur) = col.split_at_mut(r * width);
        let prev = &prev[(r - 1) * width..];
        let base = r * width;
        for (c, (d, &p)) in cur[..width].iter_mut().zip(prev).enumerate() {
            *d = if obstacle(base + c) {
                T::ZERO
            } else {
                p.succ().min(far)
            };
        }
    }
    for r in (0..height - 1).rev() {
        let (cur, next) = col.split_at_mut((r + 1) * width);
        for (d, &n) in cur[r * width..].iter_mut().zip(&next[..width]) {
            *d = (*d).min(n.succ().min(far));
        }
    }

    let mut d2 = vec![0u64; width];
    if windowed {
        // Pass 2, small bound: d²(x) = min over |dx| < far of g(x + dx)² + dx²,
        // a handful of branch-free passes per row (same result as below
        // within the bound, several times faster for inflation radii).
        let far_cells: u64 = far.into();
        let mut win = Window::new(width, far_cells as usize);
        for (r, row) in col.chunks_exact(width).enumerate() {
            win.run(row, far, &mut d2);
            row_done(r, &d2);
        }
        return;
    }
    // Pass 2: along rows, lower envelope of parabolas f(q) + (x − q)².
    let mut env = Envelope::new(width);
    for (r, row) in col.chunks_exact(width).enumerate() {
        env.run(row, far, &mut d2);
        row_done(r, &d2);
    }
}

/// Largest `far` (bound + 1) for which the windowed row pass is used; keeps
/// every sum in i16 (32² + 32² + sentinel < 2^15).
const WINDOW_MAX: u8 = 32;
/// Squared column distance standing for "beyond the bound".
const WINDOW_FAR: i16 = 0x3FFF;

/// Scratch space for the windowed row pass.
struct Window {
    radius: usize,
    /// Squared column distances with `radius` sentinels on either side.
    padded: Vec<i16>,
    best: Vec<i16>,
}

impl Window {
    fn new(n: usize, far: usize) -> Self {
        let radius = far.saturating_sub(1);
        Window {
            radius,
            padded: vec![WINDOW_FAR; n + 2 * radius],
            best: vec![0; n],
        }
    }

    fn run<T: ColDist>(&mut self, g: &[T], far: T, out: &mut [u64]) {
        let (n, r) = (g.len(), self.radius);
        let far: u64 = far.into();
        for (p, &gq) in self.padded[r..r + n].iter_mut().zip(g) {
            let gq: u64 = gq.into();
            *p = if gq >= far {
                WINDOW_FAR
            } else {
                (gq * gq) as i16
            };
        }
        self.best.copy_from_slice(&self.padded[r..r + n]);
        for dx in 1..=r {
            let c = (dx * dx) as i16;
            let left = &self.padded[r - dx..r - dx + n];
            let right = &self.padded[r + dx..r + dx + n];
            for ((b, &a), &z) in self.best.iter_mut().zip(left).zip(right) {
                *b = (*b).min(a.min(z) + c);
            }
        }
        for (o, &b) in out.iter_mut().zip(&self.best) {
            *o = if b >= WINDOW_FAR {
                NO_OBSTACLE
            } else {
                b as u64
            };
        }
    }
}

/// Scratch space for the 1D transform of one row.
struct Envelope {
    /// Apex positions of the parabolas in the envelope.
    v: Vec<u32>,
    /// f(apex) + apex², per envelope parabola.
    a: Vec<f64>,
    /// f(apex), per envelope parabola.
    fv: Vec<u64>,
    /// z[k]: where parabola k starts to be lowest (z[k + 1] where it ends).
    z: Vec<f64>,
}

impl Envelope {
    fn new(n: usize) -> Self {
        Envelope {
            v: vec![0; n],
            a: vec![0.0; n],
            fv: vec![0; n],
            z: vec![0.0; n + 1],
        }
    }

    /// 1D squared distance transform of `g²` (g = column distance, `far` = ∞).
    #[inline]
    fn run<T: ColDist>(&mut self, g: &[T], far: T, out: &mut [u64]) {
        let mut k: usize = 0;
        let mut len = 0usize; // parabolas in the envelope
        for (q, &gq) in g.iter().enumerate() {
            if gq >= far {
                continue;
            }
            let gq: u64 = gq.into();
            let fq = gq * gq;
            let qf = q as f64;
            let aq = fq as f64 + qf * qf;
            if len == 0 {
                self.v[0] = q as u32;
                self.a[0] = aq;
                self.fv[0] = fq;
                self.z[0] = f64::NEG_INFINITY;
                self.z[1] = f64::INFINITY;
                k = 0;
                len = 1;
                continue;
            }
            // Pop parabolas the new one hides: the intersection
            // s = (aq − a[k]) / (2 (q − v[k])) lies at or left of z[k]
            // (never for k = 0, where z[0] = −∞).
            loop {
                let span = 2.0 * (qf - f64::from(self.v[k]));
                let num = aq - self.a[k];
                if k > 0 && num <= self.z[k] * span {
                    k -= 1;
                    continue;
                }
                let s = num / span;
                k += 1;
                self.v[k] = q as u32;
                self.a[k] = aq;
                self.fv[k] = fq;
                self.z[k] = s;
                self.z[k + 1] = f64::INFINITY;
                break;
            }
            len = k + 1;
        }
        if len == 0 {
            out.fill(NO_OBSTACLE);
            return;
        }
        // Parabola k is lowest on the integers x with z[k] < x ≤ z[k + 1]:
        // fill each such run in one tight loop.
        let n = out.len();
        let mut start = 0usize;
        for k in 0..len {
            let end = if k + 1 == len {
                n
            } else {
                let zk = self.z[k + 1];
                if zk < 0.0 {
                    0
                } else {
                    ((zk as usize).saturating_add(1)).min(n)
                }
            };
            if end <= start {
                continue;
            }
            let (v, fv) = (self.v[k] as usize, self.fv[k]);
            for (x, o) in out[start..end].iter_mut().enumerate() {
                let dx = (start + x).abs_diff(v) as u64;
                *o = fv + dx * dx;
            }
            start = end;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bounded_transform_is_exact_within_its_bound() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..40 {
            let (w, h) = (rng.random_range(1..70), rng.random_range(1..70));
            let p = rng.random_range(0.0..0.05);
            let mask: Vec<bool> = (0..w * h).map(|_| rng.random_bool(p)).collect();
            let full = squared_distance_transform(w, h, &mask);
            for bound in [0u32, 1, 6, 13, 31, 40] {
                let b = squared_distance_transform_within(w, h, &mask, bound);
                let b2 = u64::from(bound) * u64::from(bound);
                for (i, (&f, &g)) in full.iter().zip(&b).enumerate() {
                    if f <= b2 {
                        assert_eq!(f, g, "cell {i}, bound {bound}");
                    } else {
                        assert!(g > b2, "cell {i}, bound {bound}: {g} for {f}");
                    }
                }
            }
        }
    }
    use crate::pose::Pose2;

    /// Brute force: nearest obstacle by trying them all.
    fn brute(width: usize, height: usize, mask: &[bool]) -> Vec<u64> {
        let obstacles: Vec<(i64, i64)> = (0..width * height)
            .filter(|&i| mask[i])
            .map(|i| ((i % width) as i64, (i / width) as i64))
            .collect();
        (0..width * height)
            .map(|i| {
                let (x, y) = ((i % width) as i64, (i / width) as i64);
                obstacles
                    .iter()
                    .map(|&(ox, oy)| ((ox - x).pow(2) + (oy - y).pow(2)) as u64)
                    .min()
                    .unwrap_or(NO_OBSTACLE)
            })
            .collect()
    }

    /// Small deterministic generator (xorshift) so the test needs no crate.
    fn masks() -> Vec<(usize, usize, Vec<bool>)> {
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut out = Vec::new();
        for &(w, h, density) in &[
            (1, 1, 50),
            (1, 9, 20),
            (9, 1, 20),
            (17, 13, 3),
            (31, 29, 10),
            (40, 7, 40),
            (23, 37, 1),
            (64, 64, 0),
            (80, 3, 90),
        ] {
            let mask = (0..w * h).map(|_| next() % 100 < density).collect();
            out.push((w, h, mask));
        }
        out
    }

    #[test]
    fn matches_brute_force() {
        for (w, h, mask) in masks() {
            assert_eq!(
                squared_distance_transform(w, h, &mask),
                brute(w, h, &mask),
                "{w}×{h}"
            );
        }
    }

    #[test]
    fn bounded_transform_is_exact_inside_the_bound() {
        for (w, h, mask) in masks() {
            let exact = brute(w, h, &mask);
            for bound in [0u32, 1, 3, 7, 31, 32, 40] {
                let mut out = vec![0u64; w * h];
                transform(
                    w,
                    h,
                    |i| mask[i],
                    bound,
                    |r, d2: &[u64]| out[r * w..(r + 1) * w].copy_from_slice(d2),
                );
                let b2 = u64::from(bound * bound);
                for (i, (&got, &want)) in out.iter().zip(&exact).enumerate() {
                    if want <= b2 {
                        assert_eq!(got, want, "{w}×{h} bound {bound} cell {i}");
                    } else {
                        assert!(got > b2, "{w}×{h} bound {bound} cell {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn grid_distances_in_cells() {
        let mut g = OccupancyGrid::new(5, 4, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        g.set(crate::GridCell { col: 1, row: 1 }, CellState::Occupied);
        let d = distance_transform(&g, |s| s == CellState::Occupied);
        assert_eq!(d[g.index(crate::GridCell { col: 1, row: 1 })], 0.0);
        assert_eq!(d[g.index(crate::GridCell { col: 4, row: 1 })], 3.0);
        let diag = d[g.index(crate::GridCell { col: 4, row: 3 })];
        assert!((diag - 13f32.sqrt()).abs() < 1e-6);
        let none = distance_transform(&g, |_| false);
        assert!(none.iter().all(|x| x.is_infinite()));
    }
}
