//! sweeper-cover: full-coverage path planning for cleaning.
//!
//! Pipeline (thesis §3.4, after Bormann et al. ICRA 2018): configuration
//! space from an exact distance transform ([`cspace`]), dominant wall
//! orientation ([`orientation`]), boustrophedon cell decomposition
//! ([`decompose`]; small obstacles such as table legs are islands, not
//! critical points, and cells merge while they stay monotone), lanes per
//! cell with the outermost ones following the cell's border ([`lanes`]),
//! cell order with entry corners ([`order`]), planned transits
//! ([`transit`]), an edge pass along every wall ([`edge`]), a sweep-up of missed pockets ([`sweepup`]), all joined into
//! one collision-free path by [`plan`] (on the free cells' bounding box,
//! independent stages on two threads). [`metrics`] scores any path (ours or
//! another planner's).

pub mod config;
pub mod contour;
pub mod cspace;
pub mod decompose;
pub mod edge;
pub mod error;
pub mod frame;
pub mod lanes;
pub mod mask;
pub mod metrics;
pub mod order;
pub mod orientation;
pub mod plan;
pub mod spiral;
pub mod sweepup;
pub mod transit;

pub use config::{CoverConfig, Pattern};
pub use error::CoverError;
pub use metrics::{evaluate, CoverageMetrics};
pub use plan::{plan_coverage, CellInfo, CoveragePlan, SegmentKind};
