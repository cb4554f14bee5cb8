//! Coverage by brute-force disc stamping over cell centres (the definition of
//! issue 15, item 6):
//!
//! - collision-free robot centre: a free cell whose centre is farther than
//!   the robot radius from every obstacle cell centre (obstacle = any cell
//!   that is not free, unknown included);
//! - reachable: the 8-connected flood fill of collision-free centres from the
//!   start;
//! - coverable: free cells whose centre lies within the tool radius of some
//!   reachable centre;
//! - covered: coverable cells whose centre lies within the tool radius of the
//!   path (a polyline in metres; exact point–segment distance).
//!
//! "Within" includes the boundary, with a tolerance of [`TOLERANCE_M`] so a
//! distance that is exactly the radius on paper counts as within despite
//! rounding (0.3 / 0.05 is 5.999… in floating point).

use super::{point_segment_distance, Grid};

/// Distances within this many metres of a radius count as at the radius.
pub const TOLERANCE_M: f64 = 1e-9;

/// Where the flood fill starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// The collision-free centre nearest to this point (metres).
    Near(f64, f64),
    /// The largest 8-connected region of collision-free centres.
    Largest,
}

/// Every set the definition names, cell by cell (row-major, like the input).
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    pub collision_free: Vec<bool>,
    pub reachable: Vec<bool>,
    pub coverable: Vec<bool>,
    pub covered: Vec<bool>,
}

impl Coverage {
    pub fn coverable_cells(&self) -> usize {
        self.coverable.iter().filter(|&&c| c).count()
    }

    pub fn covered_cells(&self) -> usize {
        self.covered.iter().filter(|&&c| c).count()
    }

    /// covered / coverable (0 when nothing is coverable).
    pub fn fraction(&self) -> f64 {
        let n = self.coverable_cells();
        if n == 0 {
            0.0
        } else {
            self.covered_cells() as f64 / n as f64
        }
    }
}

/// The coverable floor of `free` (and nothing covered yet).
pub fn coverable(
    grid: &Grid,
    free: &[bool],
    robot_radius_m: f64,
    tool_radius_m: f64,
    start: Start,
) -> Coverage {
    assert_eq!(free.len(), grid.len(), "free mask size");
    let collision_free: Vec<bool> = (0..grid.len())
        .map(|i| {
            free[i]
                && !any_within(grid, i, robot_radius_m, |j| {
                    !free[j] && distance(grid, i, j) <= robot_radius_m + TOLERANCE_M
                })
        })
        .collect();

    let seed = match start {
        Start::Near(x, y) => (0..grid.len())
            .filter(|&i| collision_free[i])
            .min_by(|&a, &b| {
                let da = (grid.centre(a).0 - x).hypot(grid.centre(a).1 - y);
                let db = (grid.centre(b).0 - x).hypot(grid.centre(b).1 - y);
                da.total_cmp(&db)
            }),
        Start::Largest => {
            let mut best: Option<(usize, usize)> = None;
            let mut seen = vec![false; grid.len()];
            for i in 0..grid.len() {
                if collision_free[i] && !seen[i] {
                    let region = flood(grid, &collision_free, i);
                    let n = region.iter().filter(|&&r| r).count();
                    for (s, &r) in seen.iter_mut().zip(&region) {
                        *s |= r;
                    }
                    if best.is_none_or(|(_, m)| n > m) {
                        best = Some((i, n));
                    }
                }
            }
            best.map(|(i, _)| i)
        }
    };
    let reachable = match seed {
        Some(s) => flood(grid, &collision_free, s),
        None => vec![false; grid.len()],
    };

    let coverable: Vec<bool> = (0..grid.len())
        .map(|i| {
            free[i]
                && any_within(grid, i, tool_radius_m, |j| {
                    reachable[j] && distance(grid, i, j) <= tool_radius_m + TOLERANCE_M
                })
        })
        .collect();

    Coverage {
        collision_free,
        reachable,
        covered: vec![false; grid.len()],
        coverable,
    }
}

/// The coverable floor and what a tool disc of `tool_radius_m` moved along
/// `path` (metres) covers of it.
pub fn coverage(
    grid: &Grid,
    free: &[bool],
    robot_radius_m: f64,
    tool_radius_m: f64,
    start: Start,
    path: &[(f64, f64)],
) -> Coverage {
    let mut out = coverable(grid, free, robot_radius_m, tool_radius_m, start);
    let segs: Vec<((f64, f64), (f64, f64))> = match path.len() {
        0 => vec![],
        1 => vec![(path[0], path[0])],
        _ => path.windows(2).map(|w| (w[0], w[1])).collect(),
    };
    let res = grid.resolution_m;
    for (a, b) in segs {
        // Stamp the segment's capsule: test every cell centre in its box.
        let lo_x = a.0.min(b.0) - tool_radius_m;
        let hi_x = a.0.max(b.0) + tool_radius_m;
        let lo_y = a.1.min(b.1) - tool_radius_m;
        let hi_y = a.1.max(b.1) + tool_radius_m;
        let c0 = (((lo_x - grid.origin.0) / res).floor() as i64 - 1).max(0);
        let c1 = (((hi_x - grid.origin.0) / res).ceil() as i64 + 1).min(grid.width as i64 - 1);
        let r0 = (((lo_y - grid.origin.1) / res).floor() as i64 - 1).max(0);
        let r1 = (((hi_y - grid.origin.1) / res).ceil() as i64 + 1).min(grid.height as i64 - 1);
        for r in r0..=r1 {
            for c in c0..=c1 {
                let i = r as usize * grid.width + c as usize;
                if out.coverable[i]
                    && point_segment_distance(grid.centre(i), a, b) <= tool_radius_m + TOLERANCE_M
                {
                    out.covered[i] = true;
                }
            }
        }
    }
    out
}

/// Distance (metres) between the centres of cells `i` and `j`.
fn distance(grid: &Grid, i: usize, j: usize) -> f64 {
    let (a, b) = (grid.centre(i), grid.centre(j));
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// True when `pred` holds for some cell of the square window around cell `i`
/// that contains every cell whose centre can lie within `radius_m` of `i`'s
/// (one cell of margin). The window only limits the search; `pred` decides.
fn any_within(grid: &Grid, i: usize, radius_m: f64, pred: impl Fn(usize) -> bool) -> bool {
    let k = (radius_m / grid.resolution_m).ceil() as i64 + 1;
    let (c, r) = ((i % grid.width) as i64, (i / grid.width) as i64);
    let (w, h) = (grid.width as i64, grid.height as i64);
    for rr in (r - k).max(0)..=(r + k).min(h - 1) {
        for cc in (c - k).max(0)..=(c + k).min(w - 1) {
            if pred(rr as usize * grid.width + cc as usize) {
                return true;
            }
        }
    }
    false
}

/// 8-connected flood fill of `mask` from cell `seed`.
fn flood(grid: &Grid, mask: &[bool], seed: usize) -> Vec<bool> {
    let mut out = vec![false; grid.len()];
    if !mask[seed] {
        return out;
    }
    let (w, h) = (grid.width as i64, grid.height as i64);
    let mut stack = vec![seed];
    out[seed] = true;
    while let Some(i) = stack.pop() {
        let (c, r) = ((i % grid.width) as i64, (i / grid.width) as i64);
        for dr in -1..=1 {
            for dc in -1..=1 {
                let (cc, rr) = (c + dc, r + dr);
                if (dc, dr) == (0, 0) || cc < 0 || rr < 0 || cc >= w || rr >= h {
                    continue;
                }
                let j = rr as usize * grid.width + cc as usize;
                if mask[j] && !out[j] {
                    out[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses rows written top to bottom (`#` obstacle, `.` free) into a
    /// row-major mask with row 0 at the bottom, cells of 1 m at (0, 0).
    fn grid(rows: &[&str]) -> (Grid, Vec<bool>) {
        let (w, h) = (rows[0].len(), rows.len());
        let mut free = vec![false; w * h];
        for (k, row) in rows.iter().enumerate() {
            let r = h - 1 - k;
            for (c, ch) in row.chars().enumerate() {
                free[r * w + c] = ch == '.';
            }
        }
        let g = Grid {
            width: w,
            height: h,
            resolution_m: 1.0,
            origin: (0.0, 0.0),
        };
        (g, free)
    }

    fn count(m: &[bool]) -> usize {
        m.iter().filter(|&&b| b).count()
    }

    #[test]
    fn a_robot_of_radius_one_fits_only_where_no_obstacle_centre_is_within_one_cell() {
        // A 5 × 5 room inside a wall: centres 1 cell from the wall are not
        // farther than the radius, so only the 3 × 3 middle is collision-free.
        let (g, free) = grid(&[
            "#######", "#.....#", "#.....#", "#.....#", "#.....#", "#.....#", "#######",
        ]);
        let cov = coverable(&g, &free, 1.0, 1.0, Start::Largest);
        assert_eq!(count(&cov.collision_free), 9);
        assert_eq!(count(&cov.reachable), 9);
        // Tool radius 1 from the 3 × 3 middle reaches the 5 × 5 floor except
        // its four corners (√2 away from the nearest centre).
        assert_eq!(cov.coverable_cells(), 25 - 4);
    }

    #[test]
    fn the_diagonal_neighbour_of_an_obstacle_is_farther_than_one_cell() {
        let (g, free) = grid(&["...", ".#.", "..."]);
        let cov = coverable(&g, &free, 1.0, 1.0, Start::Largest);
        // Corners are √2 > 1 from the obstacle centre; edge midpoints are at 1.
        assert_eq!(count(&cov.collision_free), 4);
        // Corners are not 8-neighbours of one another: four regions of one.
        assert_eq!(count(&cov.reachable), 1);
    }

    #[test]
    fn reachability_is_from_the_start_only() {
        // Two rooms joined by nothing: the fill from the left never reaches
        // the right, and the right room's floor is not coverable.
        let (g, free) = grid(&["...#...", "...#...", "...#..."]);
        // Column 2 is exactly 1 m from the wall's centres: not farther than
        // the robot radius, but within the tool radius of column 1.
        let left = coverable(&g, &free, 1.0, 1.0, Start::Near(0.5, 0.5));
        assert_eq!(count(&left.reachable), 6);
        assert_eq!(left.coverable_cells(), 9);
        assert!(left.coverable.iter().skip(4).step_by(7).all(|&c| !c));
        let right = coverable(&g, &free, 1.0, 1.0, Start::Near(6.5, 2.5));
        assert_eq!(count(&right.reachable), 6);
        assert!(right.reachable[2 * 7 + 5]);
        assert!(!right.reachable[0]);
    }

    #[test]
    fn covered_counts_centres_within_the_tool_radius_of_the_path() {
        let (g, free) = grid(&[".....", ".....", "....."]);
        // Robot radius 0: every free centre is collision-free and coverable.
        let path = [(0.5, 0.5), (4.5, 0.5)];
        let cov = coverage(&g, &free, 0.0, 1.0, Start::Largest, &path);
        assert_eq!(cov.coverable_cells(), 15);
        // Rows 0 and 1 (distance 0 and 1) are covered, row 2 is not.
        assert_eq!(cov.covered_cells(), 10);
        assert!((cov.fraction() - 10.0 / 15.0).abs() < 1e-12);
        let none = coverage(&g, &free, 0.0, 1.0, Start::Largest, &[]);
        assert_eq!(none.covered_cells(), 0);
        let dot = coverage(&g, &free, 0.0, 0.5, Start::Largest, &[(2.5, 1.5)]);
        assert_eq!(dot.covered_cells(), 1);
    }

    #[test]
    fn nothing_is_coverable_when_the_robot_fits_nowhere() {
        let (g, free) = grid(&["#.#", "#.#", "#.#"]);
        let cov = coverage(&g, &free, 1.0, 1.0, Start::Largest, &[(1.5, 1.5)]);
        assert_eq!(cov.coverable_cells(), 0);
        assert_eq!(cov.fraction(), 0.0);
    }
}
