//! sweeper-map: the bottom layer of sweeper.
//!
//! Plain data types shared by every stage of the pipeline — [`Pose2`],
//! [`OccupancyGrid`] and [`Path`] (with the one path CSV format) — plus everything that turns grids into files, distance
//! fields, costmaps and pictures.
//!
//! Frames and units follow ROS (REP 103/105): x forward, y left, yaw
//! counter-clockwise, metres, radians.

#![forbid(unsafe_code)]

pub mod atomic;
pub mod costmap;
pub mod distance;
pub mod grid;
pub mod grid_algo;
pub mod io;
pub mod movingai;
pub mod path;
pub mod pose;
pub mod render;

pub use grid::{CellCounts, CellState, GridCell, GridError, OccupancyGrid, Pixel, MOVES_8};
pub use path::{Path, PathError};
pub use pose::{normalize_angle, Pose2};
