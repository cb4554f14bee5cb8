//! The likelihood field the correlative matchers score against, and its
//! max pyramid for branch and bound (Olson 2009; Hess et al. 2016,
//! "precomputation grids"): level h holds, at each cell, the maximum of the
//! fine grid over the 2ʰ×2ʰ block starting there, an upper bound for every
//! offset in the block.

use sweeper_map::Pose2;

use super::point_cloud::NodeCloud;

/// `floor` as an integer without a libm call (as the matcher's).
#[inline(always)]
pub(crate) fn floor_i32(v: f64) -> i32 {
    let t = v as i32;
    t - ((t as f64) > v) as i32
}

/// Endpoint likelihood on a grid: each cell holds `exp(−d²/2σ²)` of the
/// distance to the nearest submap endpoint (0 beyond 3σ).
pub(crate) struct LikelihoodGrid {
    pub(crate) res: f64,
    /// Cell index of `vals[0]`.
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    vals: Vec<f32>,
}

impl Clone for LikelihoodGrid {
    fn clone(&self) -> Self {
        LikelihoodGrid {
            vals: self.vals.clone(),
            ..*self
        }
    }
}

impl LikelihoodGrid {
    pub(crate) fn build(
        points: &[(f64, f64)],
        res: f64,
        sigma: f64,
        margin_m: f64,
    ) -> Option<Self> {
        if points.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for &(x, y) in points {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let x0 = ((lo.0 - margin_m) / res).floor() as i32;
        let y0 = ((lo.1 - margin_m) / res).floor() as i32;
        let w = ((hi.0 + margin_m) / res).ceil() as i32 - x0 + 1;
        let h = ((hi.1 + margin_m) / res).ceil() as i32 - y0 + 1;
        if w <= 0 || h <= 0 || (w as i64) * (h as i64) > 50_000_000 {
            return None;
        }
        let mut vals = vec![0.0f32; (w * h) as usize];
        let k = (3.0 * sigma / res).ceil() as i32;
        let inv = 1.0 / (2.0 * sigma * sigma);
        // exp(−(dx² + dy²)/2σ²) = exp(−dx²/2σ²)·exp(−dy²/2σ²): 2(2k+1)
        // exponentials per point instead of (2k+1)².
        let side = (2 * k + 1) as usize;
        let mut ex = vec![0.0f64; side];
        let mut ey = vec![0.0f64; side];
        for &(x, y) in points {
            let (cx, cy) = ((x / res).floor() as i32, (y / res).floor() as i32);
            for d in -k..=k {
                let mx = (cx + d) as f64 * res + 0.5 * res;
                let my = (cy + d) as f64 * res + 0.5 * res;
                ex[(d + k) as usize] = (-(mx - x) * (mx - x) * inv).exp();
                ey[(d + k) as usize] = (-(my - y) * (my - y) * inv).exp();
            }
            for dy in -k..=k {
                let iy = cy + dy - y0;
                if iy < 0 || iy >= h {
                    continue;
                }
                let fy = ey[(dy + k) as usize];
                let row = &mut vals[(iy * w) as usize..((iy + 1) * w) as usize];
                for dx in -k..=k {
                    let ix = cx + dx - x0;
                    if ix < 0 || ix >= w {
                        continue;
                    }
                    let v = (fy * ex[(dx + k) as usize]) as f32;
                    let c = &mut row[ix as usize];
                    if v > *c {
                        *c = v;
                    }
                }
            }
        }
        Some(LikelihoodGrid {
            res,
            x0,
            y0,
            w,
            h,
            vals,
        })
    }

    #[inline]
    pub(crate) fn at(&self, ix: i32, iy: i32) -> f32 {
        // One unsigned comparison per axis: negative offsets wrap to large.
        let (x, y) = (
            ix.wrapping_sub(self.x0) as u32,
            iy.wrapping_sub(self.y0) as u32,
        );
        if x >= self.w as u32 || y >= self.h as u32 {
            0.0
        } else {
            self.vals[y as usize * self.w as usize + x as usize]
        }
    }

    /// Bilinear value at a world point (cell values at cell centres).
    pub(crate) fn sample(&self, x: f64, y: f64) -> f64 {
        let fx = x / self.res - 0.5;
        let fy = y / self.res - 0.5;
        let (ix, iy) = (floor_i32(fx), floor_i32(fy));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let v00 = self.at(ix, iy) as f64;
        let v10 = self.at(ix + 1, iy) as f64;
        let v01 = self.at(ix, iy + 1) as f64;
        let v11 = self.at(ix + 1, iy + 1) as f64;
        (v00 * (1.0 - tx) + v10 * tx) * (1.0 - ty) + (v01 * (1.0 - tx) + v11 * tx) * ty
    }

    /// The next pyramid level: cell (x, y) of level h holds the maximum of
    /// level 0 over the 2ʰ×2ʰ block of cells starting at (x, y), an upper
    /// bound for every offset in that block. `half` = 2ʰ⁻¹.
    fn next_level(&self, half: i32) -> LikelihoodGrid {
        // Separable: the maximum over (x, x + half) along rows, then over
        // (y, y + half) along columns; cells past the edge count as 0, and
        // every value is ≥ 0, so they drop out of the maximum.
        let (w, h, half) = (self.w as usize, self.h as usize, half as usize);
        let mut rows = self.vals.clone();
        if half < w {
            for r in rows.chunks_exact_mut(w) {
                for x in 0..w - half {
                    r[x] = r[x].max(r[x + half]);
                }
            }
        }
        // In place, top to bottom: row y reads row y + half, not yet changed.
        let mut vals = rows;
        if half < h {
            for y in 0..h - half {
                let (cur, below) = vals.split_at_mut((y + half) * w);
                for (o, b) in cur[y * w..(y + 1) * w].iter_mut().zip(&below[..w]) {
                    *o = o.max(*b);
                }
            }
        }
        LikelihoodGrid { vals, ..*self }
    }
}

/// A likelihood grid and its max pyramid (levels 0..=H, block side 2ʰ).
#[derive(Clone)]
pub(crate) struct Pyramid {
    pub(crate) levels: Vec<LikelihoodGrid>,
}

impl Pyramid {
    /// Levels enough for a search of ±`window_m`.
    pub(crate) fn new(grid: LikelihoodGrid, window_m: f64) -> Pyramid {
        let wc = (window_m / grid.res).ceil().max(1.0) as i32;
        let mut top = 0;
        while (2 << top) <= wc && top < 5 {
            top += 1;
        }
        let mut levels = vec![grid];
        for h in 1..=top {
            let next = levels[h - 1].next_level(1 << (h - 1));
            levels.push(next);
        }
        Pyramid { levels }
    }

    pub(crate) fn fine(&self) -> &LikelihoodGrid {
        &self.levels[0]
    }
}

/// The likelihood pyramid of `clouds` placed at their poses, for searches
/// of ±`window_m`, with `margin_m` of grid around the endpoints.
pub(crate) fn submap_grid<'a>(
    clouds: impl Iterator<Item = (Pose2, &'a NodeCloud)>,
    res: f64,
    sigma: f64,
    margin_m: f64,
    window_m: f64,
) -> Option<Pyramid> {
    let mut pts = Vec::new();
    for (pose, cloud) in clouds {
        for &(px, py) in &cloud.pts {
            pts.push(pose.transform_point(px, py));
        }
    }
    LikelihoodGrid::build(&pts, res, sigma, margin_m).map(|g| Pyramid::new(g, window_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_levels_bound_every_offset_in_their_block() {
        let pts = [(0.1, 0.1), (0.52, 0.33), (1.0, -0.4)];
        let g = LikelihoodGrid::build(&pts, 0.05, 0.05, 0.5).unwrap();
        let p = Pyramid::new(g.clone(), 0.4);
        assert_eq!(p.levels.len(), 4);
        for (h, lv) in p.levels.iter().enumerate() {
            let side = 1 << h;
            for y in g.y0..g.y0 + g.h {
                for x in g.x0..g.x0 + g.w {
                    let mut m = 0.0f32;
                    for d in 0..side * side {
                        m = m.max(g.at(x + d % side, y + d / side));
                    }
                    // Exactly the block maximum.
                    assert_eq!(lv.at(x, y), m, "level {h} at ({x}, {y})");
                }
            }
        }
    }
}
