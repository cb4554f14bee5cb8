//! Connected-component labelling of a raster, run-based with union–find
//! (each row's maximal runs joined to overlapping runs of the row above):
//! linear in the number of runs, not cells.
//!
//! 4-connectivity is also the connectivity of 8-connected moves that never
//! cut a corner (a diagonal step needs both orthogonal neighbours), which is
//! how a round robot moves on a grid.

/// Which neighbours join a region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    /// Cells sharing an edge.
    Four,
    /// Also cells touching corner to corner.
    Eight,
}

/// Labels of a raster's regions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Per cell (grid order): 0 outside the regions, else the region's id
    /// (1.., in the order regions first appear in grid order).
    pub labels: Vec<u32>,
    /// Cells per region, indexed by id (index 0 unused, always 0).
    pub sizes: Vec<usize>,
}

impl Components {
    /// Number of regions.
    pub fn count(&self) -> usize {
        self.sizes.len() - 1
    }
    /// Id of the largest region (the first of equal ones), if any.
    pub fn largest(&self) -> Option<u32> {
        (1..self.sizes.len())
            .max_by_key(|&i| (self.sizes[i], std::cmp::Reverse(i)))
            .map(|i| i as u32)
    }
}

fn find(p: &mut [usize], x: usize) -> usize {
    let mut r = x;
    while p[r] != r {
        r = p[r];
    }
    let mut c = x;
    while p[c] != r {
        let n = p[c];
        p[c] = r;
        c = n;
    }
    r
}

/// Labels the regions of cells equal to `value` in a `width` × `height`
/// raster (grid order). Panics only if `cells.len() != width * height`.
pub fn label_components(
    width: usize,
    height: usize,
    cells: &[bool],
    value: bool,
    connectivity: Connectivity,
) -> Components {
    assert_eq!(cells.len(), width * height, "raster size mismatch");
    let (w, h) = (width, height);
    // Runs (row, first col, last col), and where each row's runs start.
    let mut runs: Vec<(usize, usize, usize)> = Vec::new();
    let mut row_start = vec![0usize; h + 1];
    for (r, start) in row_start.iter_mut().enumerate().take(h) {
        *start = runs.len();
        let row = &cells[r * w..(r + 1) * w];
        let mut c = 0;
        while c < w {
            if row[c] == value {
                let s = c;
                while c < w && row[c] == value {
                    c += 1;
                }
                runs.push((r, s, c - 1));
            } else {
                c += 1;
            }
        }
    }
    row_start[h] = runs.len();
    let mut parent: Vec<usize> = (0..runs.len()).collect();
    let reach = usize::from(connectivity == Connectivity::Eight);
    for r in 1..h {
        let (mut i, mut j) = (row_start[r - 1], row_start[r]);
        while i < row_start[r] && j < row_start[r + 1] {
            let (_, a0, a1) = runs[i];
            let (_, b0, b1) = runs[j];
            if a1 + reach >= b0 && b1 + reach >= a0 {
                let (x, y) = (find(&mut parent, i), find(&mut parent, j));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
            if a1 < b1 {
                i += 1;
            } else {
                j += 1;
            }
        }
    }
    let mut labels = vec![0u32; w * h];
    let mut id_of = vec![0u32; runs.len()];
    let mut sizes = vec![0usize];
    for (k, &(r, c0, c1)) in runs.iter().enumerate() {
        let root = find(&mut parent, k);
        if id_of[root] == 0 {
            sizes.push(0);
            id_of[root] = (sizes.len() - 1) as u32;
        }
        let id = id_of[root];
        sizes[id as usize] += c1 - c0 + 1;
        labels[r * w + c0..=r * w + c1].fill(id);
    }
    Components { labels, sizes }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Brute force: flood fill from every unlabelled cell.
    fn flood(w: usize, h: usize, cells: &[bool], value: bool, eight: bool) -> Vec<u32> {
        let mut lab = vec![0u32; w * h];
        let mut next = 0;
        for s in 0..w * h {
            if cells[s] != value || lab[s] != 0 {
                continue;
            }
            next += 1;
            lab[s] = next;
            let mut stack = vec![s];
            while let Some(i) = stack.pop() {
                let (c, r) = ((i % w) as i64, (i / w) as i64);
                for dr in -1..=1i64 {
                    for dc in -1..=1i64 {
                        if (dr == 0 && dc == 0) || (!eight && dr != 0 && dc != 0) {
                            continue;
                        }
                        let (cc, rr) = (c + dc, r + dr);
                        if cc < 0 || rr < 0 || cc >= w as i64 || rr >= h as i64 {
                            continue;
                        }
                        let j = rr as usize * w + cc as usize;
                        if cells[j] == value && lab[j] == 0 {
                            lab[j] = next;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        lab
    }

    #[test]
    fn equals_flood_fill_on_random_rasters() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for trial in 0..300 {
            let (w, h) = (rng.random_range(1..30), rng.random_range(1..30));
            let p = rng.random_range(0.2..0.8);
            let cells: Vec<bool> = (0..w * h).map(|_| rng.random_bool(p)).collect();
            for (value, conn) in [
                (true, Connectivity::Four),
                (true, Connectivity::Eight),
                (false, Connectivity::Eight),
            ] {
                let got = label_components(w, h, &cells, value, conn);
                let want = flood(w, h, &cells, value, conn == Connectivity::Eight);
                // Flood fill numbers regions in grid order of their first
                // cell, as the labeller does.
                assert_eq!(got.labels, want, "trial {trial}");
                for id in 1..got.sizes.len() {
                    let n = want.iter().filter(|&&l| l == id as u32).count();
                    assert_eq!(got.sizes[id], n);
                }
            }
        }
    }

    #[test]
    fn diagonal_touch_joins_only_with_eight() {
        let cells = [true, false, false, true];
        let four = label_components(2, 2, &cells, true, Connectivity::Four);
        let eight = label_components(2, 2, &cells, true, Connectivity::Eight);
        assert_eq!(four.count(), 2);
        assert_eq!(eight.count(), 1);
        assert_eq!(eight.largest(), Some(1));
        assert_eq!(
            label_components(2, 2, &cells, true, Connectivity::Four).largest(),
            Some(1)
        );
    }
}
