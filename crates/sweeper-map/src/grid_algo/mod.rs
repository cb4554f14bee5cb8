//! Grid algorithms every stage shares, each in one place: cell walks and
//! line of sight ([`walk`]), digital lines ([`bresenham`]), connected
//! components ([`components`]), disc dilation ([`dilate`]) and outer
//! contour tracing ([`contour`]).
//!
//! They work on plain rasters in grid order (`row * width + col`, column =
//! x, row = y) so that the planner, coverage, the simulator and SLAM can
//! call them on their own masks without converting. Grid searches (A*,
//! JPS, Dijkstra distance fields) live in `sweeper-plan`.

pub mod bresenham;
pub mod components;
pub mod contour;
pub mod dilate;
pub mod walk;

pub use bresenham::{bresenham, bresenham_until};
pub use components::{label_components, Components, Connectivity};
pub use contour::trace_outer;
pub use dilate::{dilate, DiscStencil};
pub use walk::{line_of_sight, walk_cells};
