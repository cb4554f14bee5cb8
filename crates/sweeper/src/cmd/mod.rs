//! One module per command. Each exposes a clap `Args`/`Subcommand` type and a
//! `run` function returning `anyhow::Result<()>`.

#[cfg(feature = "bench-peers")]
pub mod bench_peer;
pub mod bench_scen;
pub mod clock;
pub mod common;
pub mod cover;
pub mod demo;
pub mod depth2scan;
pub mod eval_coverage;
pub mod eval_relations;
pub mod log;
pub mod map;
pub mod plan;
pub mod profile;
pub mod progress;
pub mod ros;
pub mod sim;
pub mod slam;
