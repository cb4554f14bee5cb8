//! sweeper-plan: point-to-point path planning on occupancy grids.
//!
//! A [`GridPlanner`] is built once per grid (from a passability mask, an
//! [`sweeper_map::OccupancyGrid`] or costmap values) and answers many
//! queries with reused buffers:
//! - [`Algorithm::Dijkstra`], [`Algorithm::AStar`] with octile (default),
//!   Euclidean, Manhattan or the thesis's heuristic, and [`Algorithm::Jps`]
//!   (jump point search) — all exactly optimal except the thesis heuristic;
//! - [`GridPlanner::distance_field`]: the cost from one (or several) sources
//!   to every cell, and [`GridPlanner::distance_field_until`], the same
//!   search stopped when the caller has what it needs (coverage transits);
//! - unreachable goals are reported from connected-component labels without
//!   searching.
//!
//! Module layout: [`grid`] (the padded grid, moves, components) and the
//! private `search` (fixed-point costs, stamped nodes) are shared by the A*
//! core in [`planner`] and jump point search (`jps`, its own type); nothing
//! reaches back up from them into the planner.
//!
//! Cost model (Moving AI benchmarks; the thesis): 8-connected, straight 1,
//! diagonal √2 cells, no corner cutting unless asked for. [`post`] turns cell
//! paths into shortened world paths with headings; [`scen`] reads Moving AI
//! scenario files.

#![forbid(unsafe_code)]

pub mod config;
pub mod error;
pub mod grid;
mod heap;
mod jps;
pub mod planner;
pub mod post;
pub mod scen;
mod search;

pub use config::{Algorithm, Connectivity, Heuristic, PlannerConfig};
pub use error::PlanError;
pub use grid::PaddedGrid;
pub use planner::{
    distance_field, path_length_cells, GridPlanner, Plan, INSCRIBED_COST, UNKNOWN_COST,
};
