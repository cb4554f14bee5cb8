//! Disc dilation of a raster: every cell within a disc of a set cell
//! becomes set. Two disc shapes are used: cells whose *centre* is within
//! the radius of a set cell's centre (coverage footprints), and cells whose
//! *square* comes closer than the radius to a set cell's centre (where a
//! round robot standing on a cell centre would overlap an obstacle cell).
//!
//! Only boundary cells of the input (a 4-neighbour unset or off the raster)
//! stamp the disc: for a disc, every cell the interior would stamp is also
//! stamped from the boundary cell where a monotone staircase toward it
//! leaves the set, so the result is the same as stamping from every cell.

/// Tolerance on squared radii (cells²) of [`DiscStencil::centres`]: far
/// below any distinct squared distance between cell centres (integers),
/// far above floating-point error on radii given in metres.
pub const RADIUS_TOLERANCE: f64 = 1e-6;

/// The cell offsets (dx, dy) ≠ (0, 0) a disc covers.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscStencil {
    offsets: Vec<(i64, i64)>,
}

impl DiscStencil {
    /// Offsets whose centre is within `radius_cells` of the origin's centre:
    /// dx² + dy² ≤ r² + [`RADIUS_TOLERANCE`], so a radius that is an exact
    /// number of cells in metres (0.3 m / 0.05 m = 5.999… in floating point)
    /// reaches that many cells. The same tolerance bounds the reach, so the
    /// stencil is exactly the integer points of the tolerant disc.
    pub fn centres(radius_cells: f64) -> Self {
        let r2 = radius_cells.max(0.0).powi(2) + RADIUS_TOLERANCE;
        let reach = r2.sqrt().floor() as i64;
        Self::collect(reach, |dx, dy| ((dx * dx + dy * dy) as f64) <= r2)
    }

    /// Offsets whose cell square comes strictly closer than `radius_cells`
    /// to the origin's centre.
    pub fn overlapping(radius_cells: f64) -> Self {
        let r = radius_cells.max(0.0);
        let reach = r.ceil() as i64 + 1;
        Self::collect(reach, |dx, dy| {
            let ex = (dx.abs() as f64 - 0.5).max(0.0);
            let ey = (dy.abs() as f64 - 0.5).max(0.0);
            ex * ex + ey * ey < r * r
        })
    }

    fn collect(reach: i64, inside: impl Fn(i64, i64) -> bool) -> Self {
        let mut offsets = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                if (dx, dy) != (0, 0) && inside(dx, dy) {
                    offsets.push((dx, dy));
                }
            }
        }
        DiscStencil { offsets }
    }

    /// The offsets, origin excluded.
    pub fn offsets(&self) -> &[(i64, i64)] {
        &self.offsets
    }
}

/// `cells` (a `width` × `height` raster in grid order) dilated by `disc`.
/// Panics only if `cells.len() != width * height`.
pub fn dilate(width: usize, height: usize, cells: &[bool], disc: &DiscStencil) -> Vec<bool> {
    assert_eq!(cells.len(), width * height, "raster size mismatch");
    let (w, h) = (width as i64, height as i64);
    let get = |c: i64, r: i64| c >= 0 && r >= 0 && c < w && r < h && cells[(r * w + c) as usize];
    let mut out = cells.to_vec();
    for r in 0..h {
        for c in 0..w {
            if !cells[(r * w + c) as usize]
                || (get(c - 1, r) && get(c + 1, r) && get(c, r - 1) && get(c, r + 1))
            {
                continue;
            }
            for &(dx, dy) in &disc.offsets {
                let (x, y) = (c + dx, r + dy);
                if x >= 0 && y >= 0 && x < w && y < h {
                    out[(y * w + x) as usize] = true;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn equals_stamping_from_every_cell() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let (w, h) = (rng.random_range(1..25), rng.random_range(1..25));
            let p = rng.random_range(0.02..0.6);
            let cells: Vec<bool> = (0..w * h).map(|_| rng.random_bool(p)).collect();
            let r = rng.random_range(0.0..5.0);
            for disc in [DiscStencil::centres(r), DiscStencil::overlapping(r)] {
                let mut want = cells.clone();
                for i in (0..w * h).filter(|&i| cells[i]) {
                    let (c, rr) = ((i % w) as i64, (i / w) as i64);
                    for &(dx, dy) in disc.offsets() {
                        let (x, y) = (c + dx, rr + dy);
                        if x >= 0 && y >= 0 && x < w as i64 && y < h as i64 {
                            want[y as usize * w + x as usize] = true;
                        }
                    }
                }
                assert_eq!(dilate(w, h, &cells, &disc), want);
            }
        }
    }

    #[test]
    fn disc_shapes() {
        // Radius 1: centres within 1 are the four edge neighbours.
        assert_eq!(DiscStencil::centres(1.0).offsets().len(), 4);
        // Squares closer than 1 to the centre: the eight neighbours (the
        // diagonal ones' corners are √2/2 ≈ 0.71 away).
        assert_eq!(DiscStencil::overlapping(1.0).offsets().len(), 8);
        // Radius 0.5: a neighbour's square touches the centre's square at
        // distance 0.5, not closer.
        assert!(DiscStencil::overlapping(0.5).offsets().is_empty());
        assert!(DiscStencil::centres(0.0).offsets().is_empty());
    }

    #[test]
    fn radii_in_metres_reach_their_exact_cell_count() {
        // 0.3 / 0.05 = 5.999…: the disc reaches (6, 0) and (0, −6).
        for (r_m, res, cells) in [(0.3, 0.05, 6i64), (0.15, 0.05, 3), (0.7, 0.1, 7)] {
            let r: f64 = r_m / res;
            let d = DiscStencil::centres(r);
            assert!(d.offsets().contains(&(cells, 0)), "{r_m}/{res}");
            assert!(d.offsets().contains(&(0, -cells)), "{r_m}/{res}");
            assert!(!d.offsets().contains(&(cells + 1, 0)), "{r_m}/{res}");
            // Brute force: every offset within the radius, nothing else.
            let want = (-10i64..=10)
                .flat_map(|y| (-10i64..=10).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    (x, y) != (0, 0) && ((x * x + y * y) as f64) <= cells as f64 * cells as f64
                })
                .count();
            assert_eq!(d.offsets().len(), want, "{r_m}/{res}");
        }
    }
}
