//! `sweeper`: a thin command-line shell over the sweeper libraries.
//!
//! Every command lives in its own module under `cmd/`; this file only parses
//! and dispatches. Errors print as one line on stderr and exit with code 2.

// One unsafe call remains (restoring SIGPIPE's default, below), so unsafe
// code is denied everywhere else rather than forbidden.
#![deny(unsafe_code, unsafe_op_in_unsafe_fn)]

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod cmd;

#[derive(Parser)]
#[command(name = "sweeper", version, about = "Navigation stack for cleaning robots", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect, convert, inflate and draw occupancy-grid maps
    #[command(subcommand)]
    Map(cmd::map::MapCommand),
    /// Plan a point-to-point path on a map
    Plan(cmd::plan::PlanArgs),
    /// Plan a full-coverage cleaning path on a map
    Cover(cmd::cover::CoverArgs),
    /// Convert a depth image into a laser scan
    #[command(name = "depth2scan")]
    Depth2Scan(cmd::depth2scan::Depth2ScanArgs),
    /// Simulate the robot: worlds, recordings
    #[command(subcommand)]
    Sim(cmd::sim::SimCommand),
    /// Build a map from a recorded log with the particle filter
    Slam(cmd::slam::SlamArgs),
    /// Inspect and convert recordings: CARMEN, ROS 1 bag, MCAP, rosbag2
    #[command(subcommand)]
    Log(cmd::log::LogCommand),
    /// Score results: SLAM poses against relations, paths for coverage
    #[command(subcommand)]
    Eval(EvalCommand),
    /// ROS 1 nodes: slam_gmapping's interface on a live roscore
    #[command(subcommand)]
    Ros(cmd::ros::RosCommand),
    /// The whole job on the built-in conference room: simulate, map, plan coverage, return
    Demo(cmd::demo::DemoArgs),
    /// Benchmarks against the named peers
    #[command(subcommand)]
    Bench(BenchCommand),
}

#[derive(Subcommand)]
enum EvalCommand {
    /// Kümmerle et al. 2009 relation error of a trajectory
    Relations(cmd::eval_relations::EvalRelationsArgs),
    /// Coverage metrics of any path on a map
    Coverage(cmd::eval_coverage::EvalCoverageArgs),
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Run every scenario of a Moving AI .scen file and check optimal lengths
    Scen(cmd::bench_scen::BenchScenArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Map(c) => cmd::map::run(c),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Cover(a) => cmd::cover::run(a),
        Command::Depth2Scan(a) => cmd::depth2scan::run(a),
        Command::Sim(c) => cmd::sim::run(c),
        Command::Slam(a) => cmd::slam::run(a),
        Command::Log(c) => cmd::log::run(c),
        Command::Eval(EvalCommand::Relations(a)) => cmd::eval_relations::run(a),
        Command::Eval(EvalCommand::Coverage(a)) => cmd::eval_coverage::run(a),
        Command::Ros(c) => cmd::ros::run(c),
        Command::Demo(a) => cmd::demo::run(a),
        Command::Bench(BenchCommand::Scen(a)) => cmd::bench_scen::run(a),
    }
}

/// A closed output pipe (`sweeper demo | head`) ends the process quietly, as
/// it does other Unix tools, instead of making `println!` panic: Rust
/// ignores SIGPIPE by default, so writes fail with EPIPE.
#[cfg(unix)]
#[allow(unsafe_code)]
fn die_on_closed_pipe() {
    // SAFETY: restores the default disposition of one signal before any
    // thread is started; no handler code runs.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    #[cfg(unix)]
    die_on_closed_pipe();
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the context chain joined with ": ".
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
