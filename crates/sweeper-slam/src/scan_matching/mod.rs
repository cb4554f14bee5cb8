//! The scan matchers, one per file (as Cartographer's
//! `mapping/2d/scan_matching`):
//!
//! - [`point_cloud`]: a scan's endpoints, thinned, as the correlative
//!   matchers take it;
//! - [`likelihood_grid`]: the endpoint likelihood field and its max pyramid;
//! - [`branch_and_bound`]: exhaustive correlative search over a window,
//!   exact by branch and bound, with sub-cell refinement (scan odometry, the
//!   back end's local and loop-closure matches);
//! - [`crate::matcher`]: the particle filter's matcher against its own map
//!   (GMapping's greedy climb, then Gauss–Newton refinement).

pub mod branch_and_bound;
pub mod likelihood_grid;
pub mod point_cloud;
