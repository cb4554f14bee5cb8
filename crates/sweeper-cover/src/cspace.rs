//! The robot's configuration space and the coverable floor.
//!
//! Configuration space = free cells whose exact Euclidean distance to the
//! nearest obstacle exceeds the robot radius, after a morphological closing of
//! the obstacles, restricted to the 8-connected component of the start (or the
//! largest component). Coverable floor = that space dilated by the tool radius,
//! restricted to free cells: exactly what a tool disc can reach.

use crate::config::CoverConfig;
use crate::error::CoverError;
use crate::mask::{close, components, Mask};
use sweeper_map::distance::squared_distance_transform;
use sweeper_map::grid_algo::{dilate, DiscStencil};
use sweeper_map::{CellState, OccupancyGrid};

/// Tolerance (cells) on distance comparisons: keeps the configuration space
/// strictly farther than the robot radius despite rounding.
pub const EPS_CELLS: f64 = 1e-6;

/// How far (metres) a start in a wall may be moved to the nearest
/// configuration-space cell before it counts as unreachable (thesis step 5
/// moves it to the nearest reachable free cell; a start deeper than this in a
/// wall is a user error).
pub const MAX_START_SNAP_M: f64 = 1.0;

/// Configuration space, coverable floor and start of one planning problem, in
/// grid cells of the input map.
#[derive(Debug, Clone)]
pub struct Space {
    pub width: usize,
    pub height: usize,
    pub resolution_m: f64,
    /// Free cells of the input map (before closing).
    pub free: Mask,
    /// The reachable configuration space (one 8-connected component).
    pub cspace: Mask,
    /// Free cells within the tool radius of `cspace`.
    pub coverable: Mask,
    /// Start cell (col, row) inside `cspace`.
    pub start: (usize, usize),
    /// Robot and tool radius in cells.
    pub robot_radius_cells: f64,
    pub tool_radius_cells: f64,
}

/// Checks radii (and overlap) of a configuration.
pub fn check_config(cfg: &CoverConfig) -> Result<(), CoverError> {
    if !(cfg.robot_radius_m.is_finite() && cfg.robot_radius_m >= 0.0) {
        return Err(CoverError::BadRobotRadius(cfg.robot_radius_m));
    }
    if !(cfg.tool_radius_m.is_finite() && cfg.tool_radius_m > 0.0) {
        return Err(CoverError::BadToolRadius(cfg.tool_radius_m));
    }
    if !(cfg.overlap_m.is_finite()
        && cfg.overlap_m >= 0.0
        && cfg.overlap_m < 2.0 * cfg.tool_radius_m)
    {
        return Err(CoverError::BadOverlap(cfg.overlap_m));
    }
    Ok(())
}

/// Free-cell mask of a grid (unknown counts as obstacle).
pub fn free_mask(grid: &OccupancyGrid) -> Mask {
    Mask {
        width: grid.width(),
        height: grid.height(),
        data: grid.cells().iter().map(|&s| s == CellState::Free).collect(),
    }
}

/// Builds the space. `start` is in continuous cell coordinates ((0.5, 0.5) =
/// centre of cell (0, 0)); `None` picks the largest component.
pub fn build_space(
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    start: Option<(f64, f64)>,
) -> Result<Space, CoverError> {
    check_config(cfg)?;
    let (w, h) = (grid.width(), grid.height());
    let res = grid.resolution_m();
    let t0 = std::time::Instant::now();
    let lap = |what: &str| {
        tracing::debug!(target: "sweeper_cover::profile", "    {what}: {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    };
    let free = free_mask(grid);
    let obstacles = Mask {
        width: w,
        height: h,
        data: free.data.iter().map(|&f| !f).collect(),
    };
    let closed = close(&obstacles, cfg.closing_kernel_cells);
    lap("closing");
    let d2 = squared_distance_transform(w, h, &closed.data);
    lap("edt");
    let rc = cfg.robot_radius_m / res;
    let limit = (rc + EPS_CELLS) * (rc + EPS_CELLS);
    let all = Mask {
        width: w,
        height: h,
        data: d2
            .iter()
            .zip(&closed.data)
            .map(|(&d, &o)| !o && d as f64 > limit)
            .collect(),
    };
    let (labels, sizes) = components(&all);
    lap("components");
    if sizes.len() <= 1 {
        return Err(CoverError::NoFreeSpace(cfg.robot_radius_m));
    }
    let start_cell = match start {
        Some((gx, gy)) => {
            if !(gx.is_finite() && gy.is_finite())
                || gx < 0.0
                || gy < 0.0
                || gx >= w as f64
                || gy >= h as f64
            {
                let (x, y) = grid.grid_f_to_world(gx, gy);
                return Err(CoverError::StartOutsideMap { x, y });
            }
            let (c, r) = (gx.floor() as usize, gy.floor() as usize);
            if all.data[r * w + c] {
                (c, r)
            } else {
                let reach = (MAX_START_SNAP_M / res).ceil() as i64;
                nearest_in(&all, c, r, reach).ok_or_else(|| {
                    let (x, y) = grid.grid_f_to_world(gx, gy);
                    CoverError::StartUnreachable { x, y }
                })?
            }
        }
        None => {
            let best = (1..sizes.len()).max_by_key(|&i| sizes[i]).unwrap_or(1) as u32;
            let i = labels.iter().position(|&l| l == best).unwrap_or(0);
            (i % w, i / w)
        }
    };
    let keep = labels[start_cell.1 * w + start_cell.0];
    let cspace = Mask {
        width: w,
        height: h,
        data: labels.iter().map(|&l| l == keep).collect(),
    };
    let tc = cfg.tool_radius_m / res;
    let coverable = dilate_disc(&cspace, tc, Some(&free));
    lap("coverable");
    Ok(Space {
        width: w,
        height: h,
        resolution_m: res,
        free,
        cspace,
        coverable,
        start: start_cell,
        robot_radius_cells: rc,
        tool_radius_cells: tc,
    })
}

/// Cells whose centre lies within `radius` cells of a cell of `m`, optionally
/// restricted to `within` (`sweeper_map::grid_algo::dilate`).
pub fn dilate_disc(m: &Mask, radius: f64, within: Option<&Mask>) -> Mask {
    let disc = DiscStencil::centres(radius);
    let mut out = Mask {
        width: m.width,
        height: m.height,
        data: dilate(m.width, m.height, &m.data, &disc),
    };
    if let Some(f) = within {
        for (o, &k) in out.data.iter_mut().zip(&f.data) {
            *o &= k;
        }
    }
    out
}

/// Nearest set cell of `m` to (c, r) within `reach` cells (Euclidean).
pub fn nearest_in(m: &Mask, c: usize, r: usize, reach: i64) -> Option<(usize, usize)> {
    let mut best: Option<((usize, usize), i64)> = None;
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let d = dx * dx + dy * dy;
            if d > reach * reach || best.is_some_and(|(_, b)| b <= d) {
                continue;
            }
            let (x, y) = (c as i64 + dx, r as i64 + dy);
            if m.get(x, y) {
                best = Some(((x as usize, y as usize), d));
            }
        }
    }
    best.map(|(p, _)| p)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use sweeper_map::Pose2;

    pub(crate) fn room(w: usize, h: usize) -> OccupancyGrid {
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for c in 0..w {
            g.cells_mut()[c] = CellState::Occupied;
            g.cells_mut()[(h - 1) * w + c] = CellState::Occupied;
        }
        for r in 0..h {
            g.cells_mut()[r * w] = CellState::Occupied;
            g.cells_mut()[r * w + w - 1] = CellState::Occupied;
        }
        g
    }

    #[test]
    fn cspace_keeps_cells_beyond_the_radius() {
        let g = room(40, 30);
        let cfg = CoverConfig {
            robot_radius_m: 0.2, // 4 cells
            tool_radius_m: 0.2,
            closing_kernel_cells: 0,
            ..Default::default()
        };
        let s = build_space(&g, &cfg, None).unwrap();
        // Wall at col 0: col 4 is at distance 4 (not > 4), col 5 is in.
        assert!(!s.cspace.get(4, 15) && s.cspace.get(5, 15));
        assert!(s.cspace.get(34, 15) && !s.cspace.get(35, 15));
        // Coverable reaches the free cells next to the walls, not the walls.
        assert!(s.coverable.get(1, 15) && !s.coverable.get(0, 15));
        // Corners are not coverable: (1,1) is √(4²+4²)... beyond 4 of (5,5).
        assert!(!s.coverable.get(1, 1));
    }

    #[test]
    fn too_wide_robot_and_bad_start_are_errors() {
        let g = room(20, 20);
        let cfg = CoverConfig {
            robot_radius_m: 1.0,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &cfg, None),
            Err(CoverError::NoFreeSpace(_))
        ));
        let cfg = CoverConfig {
            robot_radius_m: 0.1,
            tool_radius_m: 0.1,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &cfg, Some((-1.0, 3.0))),
            Err(CoverError::StartOutsideMap { .. })
        ));
        // A start on the wall snaps to the nearest configuration-space cell.
        let s = build_space(&g, &cfg, Some((0.5, 10.5))).unwrap();
        assert_eq!(s.start, (3, 10));
        let bad = CoverConfig {
            tool_radius_m: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &bad, None),
            Err(CoverError::BadToolRadius(_))
        ));
    }
}
