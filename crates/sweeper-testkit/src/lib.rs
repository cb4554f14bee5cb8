//! sweeper-testkit: what the workspace's tests share, and nothing a product
//! binary needs (use it only as a dev-dependency).
//!
//! - [`shared_data`]: the one place that finds `../shared/data/...`; under CI
//!   a missing file fails the test instead of skipping it.
//! - [`python_modules`]: the same rule for the third-party Python packages
//!   some tests check sweeper's output with.
//! - [`carmen::square_room_clf`]: a small CARMEN log made in code, for tests
//!   of reading, conversion and error handling that need no real recording.
//! - [`oracle`]: small, plainly written reference implementations of the
//!   metrics the libraries report (coverage, collision, map agreement,
//!   relation error). They take plain numbers and arrays and depend on no
//!   sweeper crate, so a bug in a library cannot also hide in its judge.
#![forbid(unsafe_code)]

pub mod carmen;
pub mod oracle;
mod python;
mod shared;

pub use python::python_modules;
pub use shared::{in_ci, shared_data, shared_root};
