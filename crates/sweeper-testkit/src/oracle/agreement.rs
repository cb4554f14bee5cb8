//! Map agreement: of the cells both maps call known, the share on which they
//! agree (free vs occupied), and how many such cells there are (a sparser
//! map scores over fewer cells, so the count is part of the result).
//!
//! The estimate's cells are visited; each is compared with the truth cell
//! whose square holds the estimate cell's centre.

use super::Grid;

/// A cell's state as a map states it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Known {
    Free,
    Occupied,
    Unknown,
}

/// The comparison's counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Agreement {
    /// Cells both maps call known.
    pub both_known: usize,
    /// Of those, cells on which they agree.
    pub equal: usize,
    /// The estimate says occupied where the truth is free.
    pub false_occupied: usize,
    /// The estimate says free where the truth is occupied.
    pub false_free: usize,
}

impl Agreement {
    /// equal / both_known (0 when nothing is compared).
    pub fn fraction(&self) -> f64 {
        if self.both_known == 0 {
            0.0
        } else {
            self.equal as f64 / self.both_known as f64
        }
    }
}

/// Compares `estimate` with `truth`. An estimate cell whose centre falls
/// outside the truth grid is compared with `outside` (e.g. `Known::Occupied`
/// when the world is solid beyond its grid, `Known::Unknown` to skip it).
pub fn agreement(
    estimate_grid: &Grid,
    estimate: &[Known],
    truth_grid: &Grid,
    truth: &[Known],
    outside: Known,
) -> Agreement {
    assert_eq!(estimate.len(), estimate_grid.len(), "estimate size");
    assert_eq!(truth.len(), truth_grid.len(), "truth size");
    let mut a = Agreement::default();
    for (i, &e) in estimate.iter().enumerate() {
        if e == Known::Unknown {
            continue;
        }
        let (x, y) = estimate_grid.centre(i);
        let t = truth_grid.cell_of(x, y).map_or(outside, |j| truth[j]);
        if t == Known::Unknown {
            continue;
        }
        a.both_known += 1;
        match (e, t) {
            (Known::Free, Known::Occupied) => a.false_free += 1,
            (Known::Occupied, Known::Free) => a.false_occupied += 1,
            _ => a.equal += 1,
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use Known::*;

    fn g(width: usize, height: usize, res: f64, origin: (f64, f64)) -> Grid {
        Grid {
            width,
            height,
            resolution_m: res,
            origin,
        }
    }

    #[test]
    fn only_cells_both_maps_know_are_compared() {
        let grid = g(2, 2, 1.0, (0.0, 0.0));
        let est = [Free, Occupied, Unknown, Free];
        let truth = [Free, Free, Occupied, Unknown];
        let a = agreement(&grid, &est, &grid, &truth, Unknown);
        assert_eq!(a.both_known, 2);
        assert_eq!(a.equal, 1);
        assert_eq!(a.false_occupied, 1);
        assert_eq!(a.false_free, 0);
        assert_eq!(a.fraction(), 0.5);
    }

    #[test]
    fn grids_of_different_resolution_and_origin_are_compared_by_cell_centre() {
        // Truth: 1 m cells from (0, 0), left column occupied.
        let truth_grid = g(2, 1, 1.0, (0.0, 0.0));
        let truth = [Occupied, Free];
        // Estimate: 0.5 m cells from (-0.5, 0), four across; the first
        // centre (-0.25) is outside the truth.
        let est_grid = g(4, 1, 0.5, (-0.5, 0.0));
        let est = [Free, Occupied, Free, Free];
        let solid = agreement(&est_grid, &est, &truth_grid, &truth, Occupied);
        assert_eq!(solid.both_known, 4);
        assert_eq!(solid.false_free, 2); // outside cell and the first truth cell
        assert_eq!(solid.equal, 2);
        let skip = agreement(&est_grid, &est, &truth_grid, &truth, Unknown);
        assert_eq!(skip.both_known, 3);
        assert_eq!(skip.false_free, 1);
    }

    #[test]
    fn nothing_known_scores_zero_over_zero_cells() {
        let grid = g(1, 1, 1.0, (0.0, 0.0));
        let a = agreement(&grid, &[Unknown], &grid, &[Free], Unknown);
        assert_eq!((a.both_known, a.fraction()), (0, 0.0));
    }
}
