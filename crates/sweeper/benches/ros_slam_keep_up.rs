//! Does `sweeper ros slam` keep up with `rosbag play -r RATE` (issue #19's
//! performance target: the Intel subset at `-r 10`, 30 particles, one
//! core, no dropped scans)?
//!
//! `cargo bench -p sweeper --bench ros_slam_keep_up [-- RATE]` (RATE 10
//! unless given). It writes intel910_odom.clf as a bag with the third-party
//! `rosbags` package, starts a roscore of its own, runs the node pinned to
//! one core (`taskset -c 0`, when taskset is there) with the default
//! `~scan_queue` of 5 and `_particles:=30`, plays the bag with `--clock`,
//! stops the node with SIGINT after the last map, and prints the node's
//! summary: scans received, processed and dropped, and the wall time per
//! scan and per map (median, p99). It exits 1 when scans were dropped.
//! Without ROS 1 or `../shared` it prints SKIP.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[allow(dead_code)]
#[path = "../tests/support/ros_harness.rs"]
mod ros_harness;
use ros_harness::*;

fn main() {
    let rate: f64 = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .map_or(10.0, |a| a.parse().expect("RATE: a number"));
    if !have_ros() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let Some(bag) = intel910_bag(dir.path()) else {
        return;
    };
    let ros = Ros::start_sim_time();
    let pinned = Command::new("taskset")
        .args(["-c", "0", "true"])
        .status()
        .is_ok_and(|s| s.success());
    let sweeper = env!("CARGO_BIN_EXE_sweeper");
    let node_args = ["ros", "slam", "_seed:=1", "_particles:=30"];
    let mut node_cmd = if pinned {
        let mut c = ros.cmd("taskset");
        c.args(["-c", "0", sweeper]).args(node_args);
        c
    } else {
        let mut c = ros.cmd(sweeper);
        c.args(node_args);
        c
    };
    let (mut node, node_err) = spawn_lines("sweeper ros slam", &mut node_cmd, false);
    wait_line(&node_err, "ready", Duration::from_secs(60));
    let mut play = ros.cmd("rosbag");
    play.args(["play", "--clock", "-q", "-r", &rate.to_string(), "-d", "2"])
        .arg(&bag)
        .args(["--topics", "/scan", "/tf", "/tf_static"])
        .stdout(Stdio::null());
    let t0 = Instant::now();
    let mut play = Proc::spawn("rosbag play", &mut play);
    let played = play
        .wait_for(Duration::from_secs_f64(3000.0 / rate + 120.0))
        .expect("rosbag play did not finish");
    assert!(played.success(), "rosbag play failed");
    let play_s = t0.elapsed().as_secs_f64();
    // The map of every scan comes once the node has been idle for
    // `~idle_map` (1 s) and the map thread has built it.
    std::thread::sleep(Duration::from_secs(10));
    let (summary, _) = stop_slam_node(&mut node);
    let summary = summary.trim();
    println!(
        "rosbag play -r {rate}: {play_s:.0} s; node {}on one core",
        if pinned { "" } else { "NOT pinned " }
    );
    println!("{summary}");
    let dropped: u64 = summary
        .split(" dropped")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no drop count in {summary:?}"));
    if dropped == 0 {
        println!("target met: no scan dropped at -r {rate}");
    } else {
        println!("target MISSED: {dropped} scans dropped at -r {rate}");
        std::process::exit(1);
    }
}
