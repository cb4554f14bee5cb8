//! `sweeper cover`: a full-coverage cleaning path over a map.
//!
//! Boustrophedon cell decomposition (or spiral rings), cells ordered to keep
//! transits short, transits planned inside the configuration space, and a
//! sweep-up of missed pockets; prints the coverage metrics and optionally
//! writes a picture and the path as CSV.

use super::common::parse_xy;
use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use serde::Serialize;
use std::path::{Path, PathBuf};
use sweeper_cover::{
    plan_coverage, CoverConfig, CoverageMetrics, CoveragePlan, Pattern, SegmentKind,
};
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::render::{colors, Picture};
use sweeper_map::{OccupancyGrid, Pixel};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PatternArg {
    Boustrophedon,
    Spiral,
}

#[derive(clap::Args, Debug)]
pub struct CoverArgs {
    /// Map file: map_server .yaml, floor-plan .png/.pgm, or Moving AI .map
    pub map: PathBuf,
    /// Robot radius in metres (the path keeps farther than this from obstacles)
    #[arg(long, value_name = "M")]
    pub robot_radius: f64,
    /// Cleaning tool radius in metres (default: the robot radius)
    #[arg(long, value_name = "M")]
    pub tool_radius: Option<f64>,
    /// Lane overlap in metres: lanes are 2 × tool radius − overlap apart
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub overlap: f64,
    /// Start in world metres, X,Y (map frame); default: the largest free region
    #[arg(
        long,
        value_name = "X,Y",
        allow_hyphen_values = true,
        conflicts_with = "start_px"
    )]
    pub start: Option<String>,
    /// Start as an image pixel C,R (column, row from the top)
    #[arg(long, value_name = "C,R")]
    pub start_px: Option<String>,
    /// Lane pattern inside each cell
    #[arg(long, value_enum, default_value = "boustrophedon")]
    pub pattern: PatternArg,
    /// Skip the sweep-up pass over pockets the lanes missed
    #[arg(long)]
    pub no_sweep_up: bool,
    /// Metres per cell for .png/.pgm (default 0.05) and .map maps
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
    /// Write a picture: cells coloured, lanes, transits, uncovered floor in red
    #[arg(short = 'o', long, value_name = "PNG")]
    pub output: Option<PathBuf>,
    /// Write the path CSV (`x,y,yaw` header, map-frame metres; read by
    /// `eval coverage` and `sim record --route`)
    #[arg(long, value_name = "CSV")]
    pub csv: Option<PathBuf>,
}

#[derive(Serialize)]
struct CoverJson<'a> {
    map: String,
    #[serde(flatten)]
    metrics: &'a CoverageMetrics,
    raw_cells: usize,
    in_events: usize,
    out_events: usize,
    orientation_deg: f64,
    sweep_angle_deg: f64,
    path_m: Vec<[f64; 2]>,
}

/// Parses a pixel "C,R" into a world point (centre of that pixel's cell).
pub fn pixel_to_world(grid: &OccupancyGrid, s: &str) -> Result<(f64, f64)> {
    let (c, r) = parse_xy(s).map_err(anyhow::Error::msg)?;
    if c < 0.0 || r < 0.0 || c.fract() != 0.0 || r.fract() != 0.0 {
        bail!("pixel must be two whole numbers ≥ 0, got {s:?}");
    }
    let cell = grid
        .pixel_to_cell(Pixel {
            col: c as usize,
            row: r as usize,
        })
        .with_context(|| {
            format!(
                "pixel {s} is outside the {}×{} map",
                grid.width(),
                grid.height()
            )
        })?;
    Ok(grid.cell_center(cell))
}

pub fn run(args: CoverArgs) -> Result<()> {
    let opts = LoadOptions {
        resolution_m: args.resolution,
        ..Default::default()
    };
    let grid = load_map(&args.map, &opts).with_context(|| format!("{}", args.map.display()))?;
    let start = match (&args.start, &args.start_px) {
        (Some(s), _) => Some(parse_xy(s).map_err(anyhow::Error::msg).context("--start")?),
        (None, Some(p)) => Some(pixel_to_world(&grid, p).context("--start-px")?),
        _ => None,
    };
    let cfg = CoverConfig {
        robot_radius_m: args.robot_radius,
        tool_radius_m: args.tool_radius.unwrap_or(args.robot_radius),
        overlap_m: args.overlap,
        pattern: match args.pattern {
            PatternArg::Boustrophedon => Pattern::Boustrophedon,
            PatternArg::Spiral => Pattern::Spiral,
        },
        sweep_up: !args.no_sweep_up,
        ..Default::default()
    };
    let plan =
        plan_coverage(&grid, &cfg, start).with_context(|| format!("{}", args.map.display()))?;
    if let Some(csv) = &args.csv {
        super::common::write_pose_csv(csv, &plan.poses)?;
    }
    if let Some(png) = &args.output {
        draw(&grid, &plan, png).with_context(|| format!("{}", png.display()))?;
    }
    let m = &plan.metrics;
    if args.json {
        let j = CoverJson {
            map: args.map.display().to_string(),
            metrics: m,
            raw_cells: plan.raw_cells,
            in_events: plan.in_events,
            out_events: plan.out_events,
            orientation_deg: plan.orientation_rad.to_degrees(),
            sweep_angle_deg: plan.sweep_angle_rad.to_degrees(),
            path_m: plan.poses.iter().map(|p| [p.x, p.y]).collect(),
        };
        println!("{}", serde_json::to_string(&j)?);
    } else {
        println!(
            "{}: {} cells ({} before merging), walls at {:.1}°, swept at {:.1}°",
            args.map.display(),
            m.cells,
            plan.raw_cells,
            plan.orientation_rad.to_degrees(),
            plan.sweep_angle_rad.to_degrees()
        );
        println!(
            "coverage {:.4} of {:.1} m² coverable, repeat_fraction {:.3}, overlap_ratio {:.3}",
            m.coverage, m.coverable_m2, m.repeat_fraction, m.overlap_ratio
        );
        println!(
            "path {:.1} m, {} turns, {:.0} rad of rotation, {} poses, planned in {:.1} ms",
            m.path_length_m,
            m.turns,
            m.total_rotation_rad,
            plan.poses.len(),
            m.compute_ms
        );
    }
    Ok(())
}

fn draw(grid: &OccupancyGrid, plan: &CoveragePlan, png: &Path) -> Result<()> {
    let mut pic = Picture::from_grid(grid, Picture::fit_scale(grid, 1600))?;
    for k in 0..12 {
        pic.tint_cells(
            grid,
            |i| plan.cell_of[i] != 0 && (plan.cell_of[i] as usize - 1) % 12 == k,
            colors::palette(k),
            0.6,
        );
    }
    let uncovered =
        sweeper_cover::metrics::uncovered_mask(&plan.space, &plan_grid_path(grid, plan));
    pic.tint_cells(grid, |i| uncovered[i], colors::UNCOVERED, 0.9);
    // Runs of equal kind drawn as one polyline each.
    let mut i = 1;
    while i < plan.poses.len() {
        let kind = plan.kinds[i];
        let mut pts = vec![(plan.poses[i - 1].x, plan.poses[i - 1].y)];
        while i < plan.poses.len() && plan.kinds[i] == kind {
            pts.push((plan.poses[i].x, plan.poses[i].y));
            i += 1;
        }
        let (color, width) = match kind {
            SegmentKind::Lane | SegmentKind::Link | SegmentKind::Start => (colors::PATH, 1.5),
            SegmentKind::Transit => (colors::TRANSIT, 2.0),
            SegmentKind::SweepUp => ([150, 0, 200], 1.5),
            SegmentKind::Edge => ([0, 150, 80], 1.5),
        };
        pic.polyline(&pts, color, width);
    }
    if let Some(p) = plan.poses.first() {
        pic.disc(p.x, p.y, 5.0, colors::START);
    }
    pic.scale_bar();
    pic.save_png(png)?;
    Ok(())
}

/// The plan's path in continuous cell coordinates of `grid`.
fn plan_grid_path(grid: &OccupancyGrid, plan: &CoveragePlan) -> Vec<(f64, f64)> {
    plan.poses
        .iter()
        .map(|p| grid.world_to_grid_f(p.x, p.y))
        .collect()
}
