//! `sweeper eval coverage`: the coverage metrics of any path on a map, so
//! paths from other planners can be scored exactly like sweeper's own.

use anyhow::{Context, Result};
use std::path::PathBuf;
use std::time::Instant;
use sweeper_cover::cspace::build_space;
use sweeper_cover::{evaluate, CoverConfig, CoverError};
use sweeper_map::io::{load_map, LoadOptions};

#[derive(clap::Args, Debug)]
pub struct EvalCoverageArgs {
    /// Map file: map_server .yaml, floor-plan .png/.pgm, or Moving AI .map
    pub map: PathBuf,
    /// Path CSV (`x,y,yaw` header, map-frame metres; see the README), as
    /// `plan --csv` and `cover --csv` write it
    pub path: PathBuf,
    /// Robot radius in metres (defines the configuration space)
    #[arg(long, value_name = "M")]
    pub robot_radius: f64,
    /// Cleaning tool radius in metres (default: the robot radius)
    #[arg(long, value_name = "M")]
    pub tool_radius: Option<f64>,
    /// Metres per cell for .png/.pgm (default 0.05) and .map maps
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// Print one JSON object instead of text
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: EvalCoverageArgs) -> Result<()> {
    let opts = LoadOptions {
        resolution_m: args.resolution,
        ..Default::default()
    };
    let grid = load_map(&args.map, &opts).with_context(|| format!("{}", args.map.display()))?;
    let pts = sweeper_map::Path::load_csv(&args.path)?.points();
    let t0 = Instant::now();
    let cfg = CoverConfig {
        robot_radius_m: args.robot_radius,
        tool_radius_m: args.tool_radius.unwrap_or(args.robot_radius),
        ..Default::default()
    };
    let gpts: Vec<(f64, f64)> = pts
        .iter()
        .map(|&(x, y)| grid.world_to_grid_f(x, y))
        .collect();
    // The reachable floor is the region of the path's first point (or the
    // largest region if that point is off the map or deep in a wall).
    let space = match build_space(&grid, &cfg, Some(gpts[0])) {
        Err(CoverError::StartOutsideMap { .. } | CoverError::StartUnreachable { .. }) => {
            build_space(&grid, &cfg, None)
        }
        other => other,
    }
    .with_context(|| format!("{}", args.map.display()))?;
    let m = evaluate(&space, &gpts, 0, 0.0);
    let m = sweeper_cover::CoverageMetrics {
        compute_ms: t0.elapsed().as_secs_f64() * 1e3,
        ..m
    };
    if args.json {
        println!("{}", serde_json::to_string(&m)?);
    } else {
        println!(
            "{}: coverage {:.4} of {:.1} m² coverable, repeat_fraction {:.3}, overlap_ratio {:.3}",
            args.path.display(),
            m.coverage,
            m.coverable_m2,
            m.repeat_fraction,
            m.overlap_ratio
        );
        println!(
            "path {:.1} m, {} turns, {:.0} rad of rotation, {} segments leave the configuration space",
            m.path_length_m, m.turns, m.total_rotation_rad, m.segments_in_collision
        );
    }
    Ok(())
}
