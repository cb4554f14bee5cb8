//! What can stop a mission.

use sweeper_cover::CoverError;
use sweeper_map::costmap::CostmapError;
use sweeper_map::render::RenderError;
use sweeper_plan::PlanError;
use sweeper_sim::noise::NoiseError;
use sweeper_sim::record::RecordError;
use sweeper_sim::route::RouteError;
use sweeper_slam::SlamError;

/// Why a mission (or one of its stages) failed.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error("{0}")]
    Config(String),
    #[error(transparent)]
    Noise(#[from] NoiseError),
    #[error("the mapping lap: {0}")]
    Route(#[from] RouteError),
    #[error("the mapping lap: {0}")]
    Record(#[from] RecordError),
    #[error(transparent)]
    Slam(#[from] SlamError),
    #[error("the particle filter produced no map (no scans?)")]
    NoMap,
    #[error("coverage planning on the SLAM map: {0}")]
    Cover(#[from] CoverError),
    #[error(transparent)]
    Costmap(#[from] CostmapError),
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error("{what} ({x:.2}, {y:.2}) has no free cell within 0.5 m")]
    NoFreeCell { what: &'static str, x: f64, y: f64 },
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error("the simulator: {0}")]
    Sim(#[from] sweeper_sim::SimError),
    #[error("the robot's navigator: {0}")]
    Nav(#[from] sweeper_nav::NavError),
    #[error("the world: {0}")]
    Map(#[from] sweeper_map::io::MapError),
    #[error("{what}: {err}")]
    World {
        what: String,
        err: sweeper_sim::WorldError,
    },
    #[error("{what}: no room for the robot (nowhere is {radius_m} m clear of obstacles)")]
    NoRoom { what: String, radius_m: f64 },
    #[error("the goal ({x:.2}, {y:.2}) is inside a wall or outside the world")]
    GoalBlocked { x: f64, y: f64 },
}
