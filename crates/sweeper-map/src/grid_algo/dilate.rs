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

/// The cell offsets (dx, dy) ≠ (0, 0) a disc covers.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscStencil {
    offsets: Vec<(i64, i64)>,
}

impl DiscStencil {
    /// Offsets whose centre is within `radius_cells` of the origin's centre
    /// (dx² + dy² ≤ r², with a 1e-6 tolerance so exact radii count).
    pub fn centres(radius_cells: f64) -> Self {
        let ri = radius_cells.max(0.0).floor() as i64;
        let r2 = radius_cells * radius_cells + 1e-6;
        Self::collect(ri, |dx, dy| ((dx * dx + dy * dy) as f64) <= r2)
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
}
