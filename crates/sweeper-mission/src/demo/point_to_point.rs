//! The thesis's point-to-point experiment (its figure 4.7): A* on the saved
//! map, binarized as the thesis does (pixel > 250 free, everything else —
//! occupied and unknown — blocked) and inflated by the robot's radius, from
//! image pixel (100, 50) to (200, 150); then the robot drives that path
//! with its own software (AMCL on the saved map, the controller, costmaps).
//!
//! The saved map is map_server's trinary PGM (254 free, 205 unknown, 0
//! occupied), so "> 250" keeps exactly the cells the map calls free. A
//! pixel that is blocked on this map (or outside it, or in a pocket apart
//! from the main free space) is replaced by the nearest free cell of the
//! inflated map's largest free region.

use crate::MissionError;
use std::time::Instant;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};
use sweeper_nav::{NavStatus, Navigator, NavigatorConfig};
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};
use sweeper_sim::{Command, SimConfig, Simulator, World};

/// The experiment's endpoints, image pixels (column, row from the top),
/// as the thesis gives them.
pub const THESIS_FROM_PX: (i64, i64) = (100, 50);
pub const THESIS_TO_PX: (i64, i64) = (200, 150);

/// Gray level above which a saved pixel is free (the thesis's threshold).
pub const FREE_ABOVE: u8 = 250;

/// The A* leg: its plan and how the robot drove it.
#[derive(Debug, Clone)]
pub struct AstarLeg {
    /// Endpoints as asked (pixels) and as planned (cells snapped to free).
    pub from_px: (i64, i64),
    pub to_px: (i64, i64),
    pub from: GridCell,
    pub to: GridCell,
    /// The A* path, cell centres in the map frame.
    pub path: Vec<(f64, f64)>,
    pub length_m: f64,
    /// Wall time of the search alone, ms.
    pub astar_ms: f64,
    /// True and estimated poses while driving (time, pose).
    pub truth: Vec<(f64, Pose2)>,
    pub estimate: Vec<(f64, Pose2)>,
    /// How the drive ended: "reached", or what stopped it.
    pub status: String,
    /// Distance between the true end pose and the path's end, m.
    pub end_error_m: f64,
}

impl AstarLeg {
    /// A leg that could not be planned, and why.
    pub fn not_planned(reason: String) -> AstarLeg {
        AstarLeg {
            from_px: THESIS_FROM_PX,
            to_px: THESIS_TO_PX,
            from: GridCell { col: 0, row: 0 },
            to: GridCell { col: 0, row: 0 },
            path: Vec::new(),
            length_m: 0.0,
            astar_ms: 0.0,
            truth: Vec::new(),
            estimate: Vec::new(),
            status: format!("not planned: {reason}"),
            end_error_m: 0.0,
        }
    }
}

/// The saved map as the thesis reads it back: free where the saved pixel
/// is > 250, else occupied.
pub fn binarized(map: &OccupancyGrid) -> OccupancyGrid {
    let mut g = map.clone();
    for c in g.cells_mut() {
        if *c != CellState::Free {
            *c = CellState::Occupied;
        }
    }
    g
}

/// Grid cell of an image pixel of `map` (row 0 at the image top); may lie
/// outside the grid.
pub fn pixel_to_cell(map: &OccupancyGrid, px: (i64, i64)) -> (i64, i64) {
    (px.0, map.height() as i64 - 1 - px.1)
}

/// Plans the leg on `map` (the saved map) with the robot radius
/// `radius_m`; `to` overrides the goal with a world point.
pub fn plan_leg(
    map: &OccupancyGrid,
    radius_m: f64,
    to: Option<(f64, f64)>,
) -> Result<AstarLeg, MissionError> {
    let costmap = Costmap::from_grid(
        &binarized(map),
        &CostmapConfig {
            robot_radius_m: radius_m,
            ..CostmapConfig::default()
        },
    )?;
    let mut planner = GridPlanner::from_costmap(&costmap, PlannerConfig::default())?;
    // Both ends go to the largest free region of the inflated map (where
    // the robot is; a pixel may fall into a pocket of its own).
    let (w, h) = (map.width(), map.height());
    let cells = || {
        (0..w * h).map(|i| GridCell {
            col: i % w,
            row: i / w,
        })
    };
    let mut sizes: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    for c in cells() {
        if let Some(l) = planner.component(c) {
            *sizes.entry(l).or_insert(0) += 1;
        }
    }
    let main = sizes
        .iter()
        .max_by_key(|&(l, n)| (*n, std::cmp::Reverse(*l)))
        .map(|(&l, _)| l);
    let snap = |cell: (i64, i64), what: &'static str| {
        let d2 = |c: &GridCell| {
            let (dx, dy) = (c.col as i64 - cell.0, c.row as i64 - cell.1);
            dx * dx + dy * dy
        };
        cells()
            .filter(|c| main.is_some() && planner.component(*c) == main)
            .min_by_key(|c| (d2(c), c.row, c.col))
            .ok_or(MissionError::NoFreeCell {
                what,
                x: cell.0 as f64,
                y: cell.1 as f64,
            })
    };
    let from = snap(pixel_to_cell(map, THESIS_FROM_PX), "A* start pixel")?;
    let to_cell = match to {
        Some((x, y)) => {
            let (gx, gy) = map.world_to_grid_f(x, y);
            (gx.floor() as i64, gy.floor() as i64)
        }
        None => pixel_to_cell(map, THESIS_TO_PX),
    };
    let goal = snap(to_cell, "A* goal")?;
    let to_px = (to_cell.0, map.height() as i64 - 1 - to_cell.1);
    let t = Instant::now();
    let plan = planner.plan(from, goal, Algorithm::default())?;
    let astar_ms = t.elapsed().as_secs_f64() * 1e3;
    Ok(AstarLeg {
        from_px: THESIS_FROM_PX,
        to_px,
        from,
        to: goal,
        path: plan.cells.iter().map(|&c| map.cell_center(c)).collect(),
        length_m: plan.length_cells * map.resolution_m(),
        astar_ms,
        truth: Vec::new(),
        estimate: Vec::new(),
        status: "not driven".into(),
        end_error_m: 0.0,
    })
}

/// How the leg is driven.
#[derive(Debug, Clone, Copy)]
pub struct DriveConfig {
    /// Speed, m/s. Default 0.5 (the cleaning run's transit speed).
    pub speed_mps: f64,
    /// Control period, s. Default 0.05 (20 Hz, Nav2's controller rate).
    pub control_period_s: f64,
    /// Time allowed beyond three times the distance at speed, s. Default 60.
    pub slack_s: f64,
}

impl Default for DriveConfig {
    fn default() -> Self {
        DriveConfig {
            speed_mps: 0.5,
            control_period_s: 0.05,
            slack_s: 60.0,
        }
    }
}

/// Drives the leg in `world` from the true pose `start_true` (believed at
/// `start_estimate`): to the path's start with the navigator's planner,
/// then along the A* path. Fills the leg's trajectories and status.
#[allow(clippy::too_many_arguments)]
pub fn drive_leg(
    leg: &mut AstarLeg,
    world: &World,
    map: &OccupancyGrid,
    sim_cfg: SimConfig,
    nav_cfg: NavigatorConfig,
    start_true: Pose2,
    start_estimate: Pose2,
    cfg: &DriveConfig,
) -> Result<(), MissionError> {
    let mut sim = Simulator::new(world.clone(), sim_cfg, start_true)?;
    let nav_cfg = NavigatorConfig {
        sensor_offset: sim.sensor_offset(),
        ..nav_cfg
    };
    let mut odom = sim.odom_pose();
    let mut nav = Navigator::new(map, nav_cfg, start_estimate, odom)?;
    let (mut scan, mut bumped) = (None, false);
    leg.truth = vec![(sim.time_s(), start_true)];
    leg.estimate = vec![(sim.time_s(), start_estimate)];
    let heading = |a: (f64, f64), b: (f64, f64)| (b.1 - a.1).atan2(b.0 - a.0);
    let poses: Vec<Pose2> = leg
        .path
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let q = leg.path.get(i + 1).copied();
            let yaw = match q {
                Some(q) => heading(p, q),
                None if i > 0 => heading(leg.path[i - 1], p),
                None => 0.0,
            };
            Pose2::new(p.0, p.1, yaw)
        })
        .collect();
    let (Some(&first), Some(&last)) = (poses.first(), poses.last()) else {
        return Ok(());
    };
    let mut status = NavStatus::Reached;
    for stage in 0..2 {
        let started = if stage == 0 {
            nav.navigate_to(first, cfg.speed_mps)
        } else {
            nav.follow_path(&poses, cfg.speed_mps)
        };
        if let Err(e) = started {
            leg.status = format!("not started: {e}");
            return Ok(());
        }
        let e = nav.pose();
        let goal = if stage == 0 { first } else { last };
        let dist = if stage == 0 {
            (e.x - goal.x).hypot(e.y - goal.y)
        } else {
            leg.length_m
        };
        let t_end = sim.time_s() + 3.0 * dist / cfg.speed_mps + cfg.slack_s;
        status = loop {
            let s = nav.status();
            if s.is_final() {
                break s;
            }
            if sim.time_s() >= t_end {
                nav.cancel();
                break nav.status();
            }
            let cmd = nav.step(sim.time_s(), &odom, scan.as_ref(), bumped);
            let obs = sim.step(
                Command::Velocity {
                    v_mps: cmd.v_mps,
                    w_radps: cmd.w_radps,
                },
                cfg.control_period_s,
            )?;
            odom = obs.odom_pose;
            scan = obs.scan;
            bumped = obs.bumped;
            leg.truth.push((obs.time_s, obs.true_pose));
            leg.estimate.push((obs.time_s, nav.pose()));
        };
        if status != NavStatus::Reached {
            break;
        }
    }
    leg.status = match status {
        NavStatus::Reached => "reached".into(),
        s => format!("{s:?}"),
    };
    if let Some(&(_, p)) = leg.truth.last() {
        leg.end_error_m = (p.x - last.x).hypot(p.y - last.y);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::io::{read_plain_image, save_map_server};

    fn room() -> OccupancyGrid {
        let (w, h) = (240, 200);
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::default(), CellState::Unknown).unwrap();
        for r in 10..190 {
            for c in 10..230 {
                let wall = r == 10 || c == 10 || r == 189 || c == 229;
                let pillar = (90..110).contains(&r) && (140..160).contains(&c);
                let s = if wall || pillar {
                    CellState::Occupied
                } else {
                    CellState::Free
                };
                g.set(GridCell { col: c, row: r }, s);
            }
        }
        g
    }

    #[test]
    fn binarizing_equals_reading_the_saved_pgm_above_250() {
        let dir = tempfile::tempdir().unwrap();
        let m = room();
        let yaml = dir.path().join("map.yaml");
        save_map_server(&yaml, &m).unwrap();
        let back = read_plain_image(&yaml.with_extension("pgm"), 0.05, FREE_ABOVE).unwrap();
        assert_eq!(back.cells(), binarized(&m).cells());
    }

    #[test]
    fn the_leg_runs_between_the_thesis_pixels_around_obstacles() {
        let m = room();
        let leg = plan_leg(&m, 0.2, None).unwrap();
        // Pixel (100, 50) is cell (100, 149); (200, 150) is cell (200, 49).
        assert_eq!((leg.from.col, leg.from.row), (100, 149));
        assert_eq!((leg.to.col, leg.to.row), (200, 49));
        let straight = 100.0 * 2f64.sqrt() * 0.05;
        assert!(leg.length_m >= straight - 1e-9, "{}", leg.length_m);
        assert!(leg.length_m < straight + 2.0, "{}", leg.length_m);
        // Every path cell keeps the radius from the pillar's cell centres.
        for &(x, y) in &leg.path {
            let dx = (x - x.clamp(7.025, 7.975)).abs();
            let dy = (y - y.clamp(4.525, 5.475)).abs();
            assert!(dx.hypot(dy) > 0.2 - 1e-9, "({x}, {y})");
        }
    }

    #[test]
    fn a_blocked_pixel_moves_to_the_nearest_free_cell() {
        let m = room();
        // A goal inside the pillar.
        let leg = plan_leg(&m, 0.2, Some((7.5, 5.0))).unwrap();
        let (x, y) = m.cell_center(leg.to);
        let d = (x - 7.5).hypot(y - 5.0);
        assert!(d > 0.5 && d < 1.0, "{d}");
    }
}
