//! Boolean cell masks and the raster operations coverage planning needs on
//! them: morphological closing, components and islands (labelling is
//! `sweeper_map::grid_algo::components`, distances `sweeper_map::distance`).

use sweeper_map::grid_algo::{label_components, Connectivity};

/// A width × height boolean raster in grid order (`row * width + col`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    pub width: usize,
    pub height: usize,
    pub data: Vec<bool>,
}

impl Mask {
    pub fn new(width: usize, height: usize, value: bool) -> Self {
        Mask {
            width,
            height,
            data: vec![value; width * height],
        }
    }
    /// The value at (col, row); `false` outside.
    #[inline]
    pub fn get(&self, col: i64, row: i64) -> bool {
        col >= 0
            && row >= 0
            && (col as usize) < self.width
            && (row as usize) < self.height
            && self.data[row as usize * self.width + col as usize]
    }
    #[inline]
    pub fn idx(&self, col: usize, row: usize) -> usize {
        row * self.width + col
    }
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }
}

/// Dilation by the k×k square `{0..k}²` (`dilate`) or erosion by its
/// reflection, row by row (outside the raster: nothing to dilate, and
/// "kept" for erosion).
fn square_filter(m: &Mask, k: usize, dilate: bool) -> Mask {
    if k <= 1 {
        return m.clone();
    }
    let (w, h) = (m.width, m.height);
    // Horizontal pass.
    let mut hz = vec![false; w * h];
    for r in 0..h {
        let src = &m.data[r * w..(r + 1) * w];
        let dst = &mut hz[r * w..(r + 1) * w];
        for c in 0..w {
            let mut acc = !dilate;
            for j in 0..k {
                let v = if dilate {
                    c >= j && src[c - j]
                } else {
                    c + j >= w || src[c + j]
                };
                if dilate {
                    acc |= v;
                } else {
                    acc &= v;
                }
            }
            dst[c] = acc;
        }
    }
    // Vertical pass over whole rows.
    let mut out = vec![!dilate; w * h];
    for r in 0..h {
        for j in 0..k {
            let rr = if dilate {
                r.checked_sub(j)
            } else {
                Some(r + j).filter(|&x| x < h)
            };
            let Some(rr) = rr else { continue };
            let (src, dst) = (&hz[rr * w..(rr + 1) * w], r * w);
            let row = &mut out[dst..dst + w];
            if dilate {
                row.iter_mut().zip(src).for_each(|(o, &s)| *o |= s);
            } else {
                row.iter_mut().zip(src).for_each(|(o, &s)| *o &= s);
            }
        }
    }
    Mask {
        width: w,
        height: h,
        data: out,
    }
}

/// Morphological closing of `m` with a k×k square kernel (k ≤ 1: unchanged).
pub fn close(m: &Mask, k: usize) -> Mask {
    square_filter(&square_filter(m, k, true), k, false)
}

/// 4-connected component labels of `m` (0 = not in the mask, 1.. = component),
/// plus each component's size (index 0 unused). 4-connectivity matches
/// 8-connected moves that never cut a corner, which is how the robot moves.
/// (The labeller: `sweeper_map::grid_algo::components`.)
pub fn components(m: &Mask) -> (Vec<u32>, Vec<usize>) {
    let c = label_components(m.width, m.height, &m.data, true, Connectivity::Four);
    (c.labels, c.sizes)
}

/// Islands: holes of `m` (connected unset regions, not even diagonally
/// touching another unset region or the raster's edge) whose bounding box
/// is at most `max_side` cells each way. Returns `m` with them filled and
/// the indices of the filled cells. Coverage planning treats small
/// obstacles (table and chair legs) as islands the lanes go around instead
/// of critical points that split cells.
pub fn fill_islands(m: &Mask, max_side: usize) -> (Mask, Vec<usize>) {
    let (w, h) = (m.width, m.height);
    let holes = label_components(w, h, &m.data, false, Connectivity::Eight);
    // Bounding box per hole (c0, r0, c1, r1).
    let mut bbox = vec![(usize::MAX, usize::MAX, 0usize, 0usize); holes.sizes.len()];
    for (i, &l) in holes.labels.iter().enumerate() {
        if l != 0 {
            let (c, r) = (i % w, i / w);
            let b = &mut bbox[l as usize];
            b.0 = b.0.min(c);
            b.1 = b.1.min(r);
            b.2 = b.2.max(c);
            b.3 = b.3.max(r);
        }
    }
    let island: Vec<bool> = bbox
        .iter()
        .map(|&(c0, r0, c1, r1)| {
            c0 != usize::MAX
                && c0 > 0
                && r0 > 0
                && c1 + 1 < w
                && r1 + 1 < h
                && c1 - c0 < max_side
                && r1 - r0 < max_side
        })
        .collect();
    let mut filled = m.clone();
    let mut cells = Vec::new();
    for (i, &l) in holes.labels.iter().enumerate() {
        if l != 0 && island[l as usize] {
            filled.data[i] = true;
            cells.push(i);
        }
    }
    (filled, cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closing_fills_small_gaps_only() {
        // Obstacles at columns 0..3 and 4..7: a one-cell gap at column 3 closes,
        // a three-cell gap does not.
        let mut m = Mask::new(14, 3, false);
        for r in 0..3 {
            for c in (0..3).chain(4..7).chain(10..14) {
                m.data[r * 14 + c] = true;
            }
        }
        let c = close(&m, 2);
        assert!(c.get(3, 1));
        assert!(!c.get(8, 1));
        assert!(c.get(0, 0) && c.get(13, 2));
        // Closing is extensive: nothing set before is lost.
        assert!(m.data.iter().zip(&c.data).all(|(a, b)| !a || *b));
    }

    #[test]
    fn small_holes_are_islands() {
        // 20×12 free raster: a 2×2 hole (island), a 7×3 hole (too long), a
        // hole on the edge (not enclosed).
        let mut m = Mask::new(20, 12, true);
        for (c, r) in [(3, 3), (4, 3), (3, 4), (4, 4)] {
            m.data[r * 20 + c] = false;
        }
        for c in 8..15 {
            for r in 5..8 {
                m.data[r * 20 + c] = false;
            }
        }
        m.data[11 * 20 + 2] = false;
        let (f, cells) = fill_islands(&m, 4);
        assert_eq!(cells.len(), 4);
        assert!(f.get(3, 3) && f.get(4, 4));
        assert!(!f.get(10, 6) && !f.get(2, 11));
        // A hole touching a large one diagonally belongs to it: no island.
        m.data[4 * 20 + 7] = false;
        let (f, cells) = fill_islands(&m, 4);
        assert_eq!(cells.len(), 4);
        assert!(!f.get(7, 4));
    }
}
