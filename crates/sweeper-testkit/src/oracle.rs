//! Independent reference implementations of the metrics sweeper reports.
//!
//! Each is written for clarity, not speed, from the metric's definition
//! alone, and shares no code with the library it checks: inputs are plain
//! numbers and arrays ([`Grid`]: cells in row-major order, row 0 at the
//! origin's y, unrotated origin; poses as tuples in metres and radians).

pub mod agreement;
pub mod collision;
pub mod coverage;
pub mod relations;

/// The geometry of a grid: `width × height` cells of `resolution_m`, the
/// lower-left corner of cell (0, 0) at `origin` (x, y) metres. Cell (c, r)
/// is index `r * width + c`; its centre is
/// `origin + ((c + 0.5) · res, (r + 0.5) · res)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub width: usize,
    pub height: usize,
    pub resolution_m: f64,
    pub origin: (f64, f64),
}

impl Grid {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// True for a grid without cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre (metres) of cell `index`.
    pub fn centre(&self, index: usize) -> (f64, f64) {
        let (c, r) = (index % self.width, index / self.width);
        (
            self.origin.0 + (c as f64 + 0.5) * self.resolution_m,
            self.origin.1 + (r as f64 + 0.5) * self.resolution_m,
        )
    }

    /// Index of the cell whose square holds point (x, y), if inside.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<usize> {
        let c = ((x - self.origin.0) / self.resolution_m).floor();
        let r = ((y - self.origin.1) / self.resolution_m).floor();
        if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
            return None;
        }
        Some(r as usize * self.width + c as usize)
    }
}

/// Distance (metres) from point `p` to the segment `a`–`b`.
pub fn point_segment_distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (qx, qy) = (a.0 + t * dx, a.1 + t * dy);
    (p.0 - qx).hypot(p.1 - qy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_centres_and_lookup_are_inverse() {
        let g = Grid {
            width: 4,
            height: 3,
            resolution_m: 0.5,
            origin: (-1.0, 2.0),
        };
        assert_eq!(g.centre(0), (-0.75, 2.25));
        assert_eq!(g.centre(5), (-0.25, 2.75));
        for i in 0..g.len() {
            let (x, y) = g.centre(i);
            assert_eq!(g.cell_of(x, y), Some(i));
        }
        assert_eq!(g.cell_of(-1.01, 2.1), None);
        assert_eq!(g.cell_of(1.0, 2.1), None);
    }

    #[test]
    fn point_segment_distance_is_perpendicular_or_to_an_end() {
        assert!((point_segment_distance((1.0, 1.0), (0.0, 0.0), (2.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance((3.0, 0.0), (0.0, 0.0), (2.0, 0.0)) - 1.0).abs() < 1e-12);
        assert!((point_segment_distance((0.0, 2.0), (0.0, 0.0), (0.0, 0.0)) - 2.0).abs() < 1e-12);
    }
}
