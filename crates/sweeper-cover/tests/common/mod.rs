//! What the whole-map coverage tests share: a plan checked by the testkit's
//! brute-force oracles, and the claimed figures of BENCHMARKS.md's coverage
//! table that each plan must keep.

use sweeper_cover::{plan_coverage, CoverConfig, CoverageMetrics};
use sweeper_map::{CellState, OccupancyGrid};
use sweeper_testkit::oracle::collision::colliding_segments;
use sweeper_testkit::oracle::coverage::{coverage, Start};
use sweeper_testkit::oracle::Grid;

/// The map as the oracles take it: plain geometry and a free mask, cropped
/// to the free cells' bounding box plus a margin wider than the robot
/// radius (nothing outside can be covered or come within the radius of a
/// path through free cells; the brute-force oracles cost in proportion to
/// the area).
pub fn plain(grid: &OccupancyGrid, robot_radius_m: f64) -> (Grid, Vec<bool>) {
    let o = grid.origin();
    assert_eq!(o.yaw, 0.0, "the oracles take unrotated grids");
    let (w, h) = (grid.width(), grid.height());
    let res = grid.resolution_m();
    let is_free = |i: usize| grid.cells()[i] == CellState::Free;
    let (mut c0, mut r0, mut c1, mut r1) = (w, h, 0, 0);
    for i in (0..w * h).filter(|&i| is_free(i)) {
        c0 = c0.min(i % w);
        c1 = c1.max(i % w);
        r0 = r0.min(i / w);
        r1 = r1.max(i / w);
    }
    let m = (robot_radius_m / res).ceil() as usize + 2;
    let (c0, r0) = (c0.saturating_sub(m), r0.saturating_sub(m));
    let (c1, r1) = ((c1 + m).min(w - 1), (r1 + m).min(h - 1));
    let g = Grid {
        width: c1 - c0 + 1,
        height: r1 - r0 + 1,
        resolution_m: res,
        origin: (o.x + c0 as f64 * res, o.y + r0 as f64 * res),
    };
    let mut free = Vec::with_capacity(g.len());
    for r in r0..=r1 {
        free.extend((c0..=c1).map(|c| is_free(r * w + c)));
    }
    (g, free)
}

/// One row of BENCHMARKS.md's coverage table, as printed there.
pub struct Claim {
    pub map: &'static str,
    pub cells: usize,
    pub coverage: f64,
    pub repeat: f64,
    pub length_m: f64,
    pub turns: usize,
}

impl Claim {
    /// What in `m` (and the oracle's coverage `oracle`) is worse than this
    /// claim by more than the margins of issue 18: coverage ≥ claimed −
    /// 0.002, the cell count exact, length within 2 %, turns within 5 %,
    /// repeat fraction within 0.02.
    pub fn broken_by(&self, m: &CoverageMetrics, oracle: f64) -> Vec<String> {
        let mut bad = Vec::new();
        let name = self.map;
        if oracle < self.coverage - 0.002 {
            bad.push(format!(
                "{name}: oracle coverage {oracle:.4}, claimed {:.3}",
                self.coverage
            ));
        }
        if m.cells != self.cells {
            bad.push(format!("{name}: {} cells, claimed {}", m.cells, self.cells));
        }
        if (m.path_length_m - self.length_m).abs() > 0.02 * self.length_m {
            bad.push(format!(
                "{name}: {:.1} m, claimed {:.1} m (± 2 %)",
                m.path_length_m, self.length_m
            ));
        }
        if (m.turns as f64 - self.turns as f64).abs() > 0.05 * self.turns as f64 {
            bad.push(format!(
                "{name}: {} turns, claimed {} (± 5 %)",
                m.turns, self.turns
            ));
        }
        if (m.repeat_fraction - self.repeat).abs() > 0.02 {
            bad.push(format!(
                "{name}: repeat {:.3}, claimed {:.3} (± 0.02)",
                m.repeat_fraction, self.repeat
            ));
        }
        bad
    }
}

/// Plans on `grid` with `cfg` and returns the planner's metrics, the
/// oracle's coverage and what is wrong: a segment within the robot radius
/// of an obstacle cell centre (oracle), a segment the planner itself finds
/// outside its configuration space, a coverable-cell count or coverage the
/// planner reports unlike the oracle's, oracle coverage below `min_cov`.
pub fn check_plan(
    name: &str,
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    min_cov: f64,
) -> (CoverageMetrics, f64, Vec<String>) {
    let plan = plan_coverage(grid, cfg, None).unwrap();
    let m = plan.metrics.clone();
    eprintln!(
        "{name:28} cells {:3} coverage {:.4} repeat {:.3} overlap {:.3} length {:7.1} m turns {:5} {:6.1} ms",
        m.cells, m.coverage, m.repeat_fraction, m.overlap_ratio, m.path_length_m, m.turns, m.compute_ms
    );
    let pts: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    let (g, free) = plain(grid, cfg.robot_radius_m);
    let obstacle: Vec<bool> = free.iter().map(|&f| !f).collect();
    let cov = coverage(
        &g,
        &free,
        cfg.robot_radius_m,
        cfg.tool_radius_m,
        Start::Near(pts[0].0, pts[0].1),
        &pts,
    );
    let hits = colliding_segments(&g, &obstacle, &pts, cfg.robot_radius_m);
    eprintln!(
        "    oracle: coverage {:.4} of {} cells, {} segments within the robot radius of an obstacle",
        cov.fraction(),
        cov.coverable_cells(),
        hits.len()
    );
    let mut bad = Vec::new();
    if !hits.is_empty() {
        bad.push(format!("{name}: segments {hits:?} near obstacles"));
    }
    if m.segments_in_collision != 0 {
        bad.push(format!(
            "{name}: {} segments leave the configuration space",
            m.segments_in_collision
        ));
    }
    let lib_cells = m.coverable_m2 / (g.resolution_m * g.resolution_m);
    if (lib_cells - cov.coverable_cells() as f64).abs() > 0.001 * lib_cells {
        bad.push(format!(
            "{name}: library counts {lib_cells:.0} coverable cells, oracle {}",
            cov.coverable_cells()
        ));
    }
    let o = cov.fraction();
    if o < min_cov {
        bad.push(format!("{name}: oracle coverage {o:.4} < {min_cov}"));
    }
    if (m.coverage - o).abs() >= 1e-3 {
        bad.push(format!(
            "{name}: planner reports {:.4}, oracle {o:.4}",
            m.coverage
        ));
    }
    (m, o, bad)
}
