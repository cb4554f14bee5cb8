//! `sweeper plan`: one point-to-point path on a map.
//!
//! Start and goal are world metres (map frame) or image pixels (column, row
//! from the top). Without `--robot-radius` the map is used as is, so a Moving
//! AI `.map` reproduces the benchmark's lengths; with it, the map is inflated
//! into a costmap_2d-valued costmap and paths keep off walls.

use super::common::parse_xy;
use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use std::path::{Path, PathBuf};
use std::time::Instant;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::render::{colors, Picture};
use sweeper_map::{GridCell, OccupancyGrid, Pixel};
use sweeper_plan::post::{polyline_length_cells, world_path};
use sweeper_plan::{Algorithm, Connectivity, GridPlanner, Heuristic, PlanError, PlannerConfig};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlgoArg {
    Astar,
    Dijkstra,
    Jps,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum HeuristicArg {
    Octile,
    Euclidean,
    Manhattan,
    /// f = Euclidean(S, N) + Manhattan(N, T) (thesis eq. 3.16; not optimal)
    Thesis,
}

impl From<HeuristicArg> for Heuristic {
    fn from(h: HeuristicArg) -> Self {
        match h {
            HeuristicArg::Octile => Heuristic::Octile,
            HeuristicArg::Euclidean => Heuristic::Euclidean,
            HeuristicArg::Manhattan => Heuristic::Manhattan,
            HeuristicArg::Thesis => Heuristic::Thesis,
        }
    }
}

/// Algorithm and heuristic as the library names them.
pub fn algorithm(algo: AlgoArg, heuristic: HeuristicArg) -> Algorithm {
    match algo {
        AlgoArg::Astar => Algorithm::AStar(heuristic.into()),
        AlgoArg::Dijkstra => Algorithm::Dijkstra,
        AlgoArg::Jps => Algorithm::Jps,
    }
}

#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Map file: map_server .yaml, floor-plan .png/.pgm, or Moving AI .map
    pub map: PathBuf,
    /// Start in world metres, X,Y (map frame)
    #[arg(
        long,
        value_name = "X,Y",
        allow_hyphen_values = true,
        conflicts_with = "from_px",
        required_unless_present = "from_px"
    )]
    pub from: Option<String>,
    /// Start as an image pixel C,R (column, row from the top)
    #[arg(long, value_name = "C,R")]
    pub from_px: Option<String>,
    /// Goal in world metres, X,Y (map frame)
    #[arg(
        long,
        value_name = "X,Y",
        allow_hyphen_values = true,
        conflicts_with = "to_px",
        required_unless_present = "to_px"
    )]
    pub to: Option<String>,
    /// Goal as an image pixel C,R (column, row from the top)
    #[arg(long, value_name = "C,R")]
    pub to_px: Option<String>,
    /// Search algorithm
    #[arg(long, value_enum, default_value = "astar")]
    pub algo: AlgoArg,
    /// A* heuristic (octile is optimal for 8-connectivity; thesis is not)
    #[arg(long, value_enum, default_value = "octile")]
    pub heuristic: HeuristicArg,
    /// 4 or 8 connected moves
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u8).range(4..=8))]
    pub connectivity: u8,
    /// Allow diagonal steps past a blocked corner cell
    #[arg(long)]
    pub corner_cutting: bool,
    /// Inflate obstacles for a robot of this inscribed radius (metres) and plan
    /// on the costmap; without it the map is used as is
    #[arg(long, value_name = "M")]
    pub robot_radius: Option<f64>,
    /// Costmap inflation radius in metres (costmap_2d default 0.55)
    #[arg(long, value_name = "M", default_value_t = 0.55)]
    pub inflation_radius: f64,
    /// Weight w of costmap costs: step cost = distance × (1 + w·cost/252); 0 = shortest clear path
    #[arg(long, value_name = "W", default_value_t = 1.0)]
    pub cost_weight: f64,
    /// Plan through unknown cells
    #[arg(long)]
    pub unknown_passable: bool,
    /// Move a start or goal that is in an obstacle to the nearest free cell within R metres
    #[arg(long, value_name = "R")]
    pub snap: Option<f64>,
    /// Shorten the path by line of sight (over the same passable cells)
    #[arg(long)]
    pub shorten: bool,
    /// Metres per cell for .png/.pgm (default 0.05) and .map (default 1) maps
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
    /// Draw the map and path into this PNG
    #[arg(short = 'o', long = "output", value_name = "PNG")]
    pub output: Option<PathBuf>,
    /// Write the path CSV (`x,y,yaw` header, map-frame metres; read by
    /// `eval coverage` and `sim record --route`)
    #[arg(long, value_name = "CSV")]
    pub csv: Option<PathBuf>,
}

fn parse_px(s: &str) -> Result<(f64, f64), String> {
    let (c, r) = parse_xy(s)?;
    if c < 0.0 || r < 0.0 || c.fract() != 0.0 || r.fract() != 0.0 {
        return Err(format!("pixel must be two whole numbers ≥ 0, got {s:?}"));
    }
    Ok((c, r))
}

/// Resolves a start/goal argument to a cell, or says why not.
fn resolve(
    what: &str,
    world: Option<&str>,
    px: Option<&str>,
    grid: &OccupancyGrid,
) -> Result<(GridCell, String)> {
    if let Some(s) = px {
        let (c, r) = parse_px(s).map_err(|e| anyhow::anyhow!("--{what}-px: {e}"))?;
        let pixel = Pixel {
            col: c as usize,
            row: r as usize,
        };
        let cell = grid.pixel_to_cell(pixel).with_context(|| {
            format!(
                "{what} pixel ({c}, {r}) is outside the {}×{} map",
                grid.width(),
                grid.height()
            )
        })?;
        Ok((cell, format!("pixel ({c}, {r})")))
    } else if let Some(s) = world {
        let (x, y) = parse_xy(s).map_err(|e| anyhow::anyhow!("--{what}: {e}"))?;
        let cell = grid.world_to_cell(x, y).with_context(|| {
            let o = grid.origin();
            format!(
                "{what} ({x}, {y}) m is outside the map ({:.2}..{:.2}, {:.2}..{:.2} m)",
                o.x,
                o.x + grid.width_m(),
                o.y,
                o.y + grid.height_m()
            )
        })?;
        Ok((cell, format!("({x}, {y}) m")))
    } else {
        bail!("give --{what} X,Y or --{what}-px C,R")
    }
}

/// Returns the cell itself when passable, else the snapped cell, else an error.
fn snap(
    planner: &GridPlanner,
    grid: &OccupancyGrid,
    what: &str,
    cell: GridCell,
    label: &str,
    snap_m: Option<f64>,
) -> Result<GridCell> {
    if planner.is_passable(cell) {
        return Ok(cell);
    }
    let px = grid.cell_to_pixel(cell);
    let Some(r) = snap_m else {
        bail!(
            "{what} {label} (pixel {}, {}) is inside an obstacle or the robot's clearance; use --snap R to move it to free space",
            px.col,
            px.row
        );
    };
    planner
        .nearest_passable(cell.col as i64, cell.row as i64, r / grid.resolution_m())
        .with_context(|| {
            format!(
                "{what} {label} (pixel {}, {}) is blocked and no free cell lies within --snap {r} m",
                px.col, px.row
            )
        })
}

pub fn run(args: PlanArgs) -> Result<()> {
    for (name, v) in [
        ("--robot-radius", args.robot_radius),
        ("--snap", args.snap),
        ("--resolution", args.resolution),
        ("--inflation-radius", Some(args.inflation_radius)),
        ("--cost-weight", Some(args.cost_weight)),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{name} must be a finite number ≥ 0, got {v}");
            }
        }
    }
    if args.connectivity != 4 && args.connectivity != 8 {
        bail!("--connectivity must be 4 or 8, got {}", args.connectivity);
    }
    let opts = LoadOptions {
        resolution_m: args.resolution,
        ..LoadOptions::default()
    };
    let grid = load_map(&args.map, &opts)?;
    let config = PlannerConfig {
        connectivity: if args.connectivity == 4 {
            Connectivity::Four
        } else {
            Connectivity::Eight
        },
        allow_corner_cutting: args.corner_cutting,
        cost_weight: args.cost_weight,
        unknown_passable: args.unknown_passable,
    };
    let mut planner = match args.robot_radius {
        None => GridPlanner::from_grid(&grid, config)?,
        Some(r) => {
            let cm = Costmap::from_grid(
                &grid,
                &CostmapConfig {
                    robot_radius_m: r,
                    inflation_radius_m: args.inflation_radius.max(r),
                    ..CostmapConfig::default()
                },
            )
            .with_context(|| args.map.display().to_string())?;
            GridPlanner::from_costmap(&cm, config)?
        }
    };
    let (start0, start_label) =
        resolve("from", args.from.as_deref(), args.from_px.as_deref(), &grid)?;
    let (goal0, goal_label) = resolve("to", args.to.as_deref(), args.to_px.as_deref(), &grid)?;
    let start = snap(&planner, &grid, "start", start0, &start_label, args.snap)?;
    let goal = snap(&planner, &grid, "goal", goal0, &goal_label, args.snap)?;

    let algo = algorithm(args.algo, args.heuristic);
    let t0 = Instant::now();
    let plan = planner.plan(start, goal, algo).map_err(|e| match e {
        PlanError::NoPath => anyhow::anyhow!(
            "no path from {start_label} to {goal_label} on {}",
            args.map.display()
        ),
        e => anyhow::Error::new(e),
    })?;
    let elapsed = t0.elapsed();
    let cells = if args.shorten {
        planner.shorten(&plan.cells)
    } else {
        plan.cells.clone()
    };
    let length_cells = if args.shorten {
        polyline_length_cells(&cells)
    } else {
        plan.length_cells
    };
    let wp = world_path(&grid, &cells);
    let length_m = length_cells * grid.resolution_m();
    let path_px: Vec<[usize; 2]> = cells
        .iter()
        .map(|&c| {
            let p = grid.cell_to_pixel(c);
            [p.col, p.row]
        })
        .collect();

    if let Some(csv) = &args.csv {
        super::common::write_pose_csv(csv, &wp.poses)?;
    }
    if let Some(png) = &args.output {
        draw(&grid, &wp.poses, start, goal, png)?;
    }
    if args.json {
        let v = serde_json::json!({
            "map": args.map.display().to_string(),
            "algo": format!("{algo:?}"),
            "length_m": length_m,
            "length_cells": length_cells,
            "cost": plan.cost,
            "expanded": plan.expanded,
            "time_ms": elapsed.as_secs_f64() * 1e3,
            "start_px": path_px.first(),
            "goal_px": path_px.last(),
            "path_px": path_px,
            "path_m": wp.poses.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
            "yaw_rad": wp.poses.iter().map(|p| p.yaw).collect::<Vec<_>>(),
        });
        println!("{v}");
    } else {
        let (s, g) = (grid.cell_to_pixel(start), grid.cell_to_pixel(goal));
        println!(
            "{algo:?}: pixel ({}, {}) -> ({}, {}): {length_m:.3} m ({length_cells:.5} cells), {} waypoints, {} expanded, {:.3} ms",
            s.col,
            s.row,
            g.col,
            g.row,
            cells.len(),
            plan.expanded,
            elapsed.as_secs_f64() * 1e3
        );
    }
    Ok(())
}

fn draw(
    grid: &OccupancyGrid,
    poses: &[sweeper_map::Pose2],
    start: GridCell,
    goal: GridCell,
    png: &Path,
) -> Result<()> {
    let scale = Picture::fit_scale(grid, 1200);
    let mut pic = Picture::from_grid(grid, scale).with_context(|| png.display().to_string())?;
    let pts: Vec<(f64, f64)> = poses.iter().map(|p| (p.x, p.y)).collect();
    let w = (scale as f32 * 0.6).clamp(1.5, 4.0);
    pic.polyline(&pts, colors::PATH, w);
    let r = (w * 2.0).max(3.0);
    let (sx, sy) = grid.cell_center(start);
    let (gx, gy) = grid.cell_center(goal);
    pic.disc(sx, sy, r, colors::START);
    pic.disc(gx, gy, r, colors::GOAL);
    pic.scale_bar();
    pic.save_png(png)
        .with_context(|| png.display().to_string())?;
    Ok(())
}
