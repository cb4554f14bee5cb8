//! `sweeper ros …` against the real ROS 1 middleware: Debian's roscore,
//! `rosbag play` and a rospy peer (tests/support/ros_listen.py, run with
//! Debian's /usr/bin/python3, whose ROS packages are for that Python).
//!
//! Each test starts its own roscore on a free loopback port, and stops
//! every process it started when it ends (pass or fail), within bounded
//! time. Without a ROS install the tests print SKIP outside CI and fail
//! under CI (`.ci/run` installs it).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "support/ros_harness.rs"]
mod ros_harness;
use ros_harness::*;

use sweeper_map::CellState;

fn sweeper(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(args)
        .output()
        .unwrap()
}

fn support(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/support")
        .join(file)
}

#[test]
fn ros_slam_on_a_played_bag_publishes_the_offline_map() {
    if !have_ros() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let Some(bag) = intel910_bag(dir.path()) else {
        return;
    };
    // The offline map on the same bag and seed.
    let prefix = dir.path().join("offline");
    let o = sweeper(&[
        "slam",
        bag.to_str().unwrap(),
        "--seed",
        "1",
        "-o",
        prefix.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let offline = sweeper_map::io::read_map_server(&dir.path().join("offline.yaml")).unwrap();
    let (rec, _) = sweeper_log::read_log(&bag, &Default::default()).unwrap();
    let last_stamp = rec.scans().last().unwrap().time_s;

    let ros = Ros::start_sim_time();
    // A queue longer than the log: this test is about equality; the
    // keeping-up check is the performance one.
    let mut node_cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    node_cmd.args(["ros", "slam", "_seed:=1", "_scan_queue:=2000"]);
    let (mut node, node_err) = spawn_lines("sweeper ros slam", &mut node_cmd, false);
    wait_line(&node_err, "ready", Duration::from_secs(60));
    let out_json = dir.path().join("map.json");
    let mut listen_cmd = ros.cmd(PY);
    listen_cmd.args([
        support("ros_listen.py").to_str().unwrap(),
        "map",
        out_json.to_str().unwrap(),
        &format!("{last_stamp:.6}"),
        "400",
    ]);
    let (mut listener, listen_out) = spawn_lines("ros_listen.py", &mut listen_cmd, true);
    wait_line(&listen_out, "ready", Duration::from_secs(60));
    let mut play = ros.cmd("rosbag");
    play.args([
        "play", "--clock", "-q", "-r", "40",
        // The node subscribed before the player starts; the static tf
        // is latched in the bag, so no --wait-for-subscribers.
        "-d", "2",
    ])
    .arg(&bag)
    .args(["--topics", "/scan", "/tf", "/tf_static"])
    .stdout(Stdio::null());
    let mut play = Proc::spawn("rosbag play", &mut play);
    let played = play
        .wait_for(Duration::from_secs(300))
        .expect("rosbag play did not finish");
    assert!(played.success(), "rosbag play failed");
    let heard = listener
        .wait_for(Duration::from_secs(120))
        .expect("no final map");
    assert!(heard.success(), "the listener saw no map of the last scan");
    let (summary, _) = stop_slam_node(&mut node);
    assert!(
        summary.contains("910 scans received, 910 processed, 0 dropped"),
        "{summary}"
    );

    let text = std::fs::read_to_string(&out_json).unwrap();
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(m["frame_id"], "map");
    assert!(
        m["map_to_odom_seen"].as_u64().unwrap() > 0,
        "no map -> odom on /tf"
    );
    assert_eq!(
        m["dynamic_map_equal"], true,
        "dynamic_map does not serve the map published last"
    );
    let (w, h) = (
        m["width"].as_u64().unwrap() as usize,
        m["height"].as_u64().unwrap() as usize,
    );
    // map_metadata is latched: a subscriber that comes late still gets it.
    assert_eq!(m["late_metadata"], serde_json::json!([w, h]));
    assert_eq!((w, h), (offline.width(), offline.height()), "map size");
    let data: Vec<i64> = m["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    let equal = data
        .iter()
        .zip(offline.cells())
        .filter(|(&v, &c)| {
            let live = match v {
                -1 => CellState::Unknown,
                0 => CellState::Free,
                100 => CellState::Occupied,
                _ => return false,
            };
            live == c
        })
        .count();
    let share = equal as f64 / data.len() as f64;
    eprintln!(
        "ros slam vs sweeper slam: {equal}/{} cells equal ({:.4})",
        data.len(),
        share
    );
    assert!(
        share >= 0.99,
        "only {share:.4} of cells equal the offline map"
    );
}

#[test]
fn ros_slam_waits_for_the_master_connects_when_it_is_up_and_stops_on_sigint() {
    if !have_ros() {
        return;
    }
    // No master yet on this port: two nodes wait and say so.
    let port = free_port();
    let home = tempfile::tempdir().unwrap();
    let waiting = |name: &'static str| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sweeper"));
        ros_env(&mut cmd, &format!("http://127.0.0.1:{port}"), home.path());
        cmd.args(["ros", "slam", &format!("__name:={name}")]);
        let (node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
        wait_line(&err, "waiting for the ROS master", Duration::from_secs(30));
        (node, err)
    };
    let (mut early, _) = waiting("early");
    let (mut patient, patient_err) = waiting("patient");
    // A SIGINT while waiting stops the node cleanly.
    let status = early
        .stop(Duration::from_secs(10))
        .expect("the waiting node did not stop on SIGINT");
    assert!(status.success(), "{status}");
    // The master comes up: the other node connects and starts.
    let _ros = Ros::start_on(port);
    wait_line(
        &patient_err,
        "connected to the ROS master",
        Duration::from_secs(30),
    );
    wait_line(&patient_err, "/patient ready", Duration::from_secs(30));
    let status = patient
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(status.success(), "{status}");
}

/// The publishers of `topic` as `rostopic info` lists them (`* /node
/// (http://host:port/)` lines).
fn publishers(ros: &Ros, topic: &str) -> String {
    let o = ros.cmd("rostopic").args(["info", topic]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    text.split("Subscribers:")
        .next()
        .unwrap_or_default()
        .to_string()
}

#[test]
fn ros_slam_refuses_a_scan_topic_of_another_type() {
    if !have_ros() {
        return;
    }
    let ros = Ros::start();
    let mut pub_cmd = ros.cmd("rostopic");
    pub_cmd
        .args(["pub", "-r", "2", "/scan", "nav_msgs/Odometry", "{}"])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    let _publisher = Proc::spawn("rostopic pub", &mut pub_cmd);
    let mut cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    cmd.args(["ros", "slam"]);
    let (mut node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
    let line = wait_line(&err, "error:", Duration::from_secs(60));
    assert!(
        line.contains("/scan")
            && line.contains("nav_msgs/Odometry")
            && line.contains("sensor_msgs/LaserScan"),
        "{line}"
    );
    let status = node
        .wait_for(Duration::from_secs(10))
        .expect("the node did not exit");
    assert_eq!(status.code(), Some(2));
}

#[test]
fn ros_arguments_that_are_not_ros_arguments_are_refused() {
    let o = sweeper(&["ros", "slam", "--particles", "30"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with("error:") && err.contains("--particles"),
        "{err}"
    );
}

/// The poses of a path in a JSON array of [x, y, (yaw)] rows.
fn xy_rows(v: &serde_json::Value) -> Vec<(f64, f64)> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

/// A free point of turtlebot3_world's map, between the pillars.
const COVER_START: (f64, f64) = (1.0, 0.3);

#[test]
fn ros_coverage_serves_the_path_sweeper_cover_plans() {
    let Some(map) = sweeper_testkit::shared_data("maps/ros/turtlebot3_world/map.yaml") else {
        return;
    };
    if !have_ros() {
        return;
    }
    let (x, y, radius) = (COVER_START.0, COVER_START.1, "0.2");
    let start = format!("--start={x},{y}");
    let o = sweeper(&[
        "cover",
        map.to_str().unwrap(),
        "--robot-radius",
        radius,
        &start,
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let offline: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let offline = xy_rows(&offline["path_m"]);
    assert!(offline.len() > 100, "{} poses", offline.len());

    let ros = Ros::start();
    let mut node_cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    node_cmd.args(["ros", "coverage", &format!("_robot_radius:={radius}")]);
    let (mut node, node_err) = spawn_lines("sweeper ros coverage", &mut node_cmd, false);
    wait_line(&node_err, "ready", Duration::from_secs(60));
    let dir = tempfile::tempdir().unwrap();
    let out_json = dir.path().join("coverage.json");
    let mut peer = ros.cmd(PY);
    peer.args([
        support("ros_coverage.py").to_str().unwrap(),
        map.to_str().unwrap(),
        out_json.to_str().unwrap(),
        &x.to_string(),
        &y.to_string(),
        "120",
    ]);
    let (mut peer, _peer_out) = spawn_lines("ros_coverage.py", &mut peer, true);
    let done = peer
        .wait_for(Duration::from_secs(180))
        .expect("the rospy peer did not finish");
    assert!(done.success(), "the rospy peer got no coverage path");
    let status = node
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(
        status.success(),
        "sweeper ros coverage exited with {status}"
    );
    let summary = read_stdout(&mut node);
    // The map was planned on arrival, and each successful request
    // published its path (the peer asks again while the map is on its way).
    assert!(summary.contains("1 maps received"), "{summary}");

    let got: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    assert_eq!(
        got["topic_matches"], true,
        "coverage_plan is not the path served"
    );
    let served = xy_rows(&got["service"]);
    assert_eq!(served.len(), offline.len(), "poses served vs sweeper cover");
    let worst = served
        .iter()
        .zip(&offline)
        .map(|(a, b)| (a.0 - b.0).hypot(a.1 - b.1))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9,
        "the served path is {worst} m off sweeper cover's"
    );
}

#[test]
fn ros_slam_warns_and_waits_while_tf_is_missing() {
    if !have_ros() {
        return;
    }
    let ros = Ros::start();
    let mut cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    cmd.args(["ros", "slam"]);
    let (mut node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
    wait_line(&err, "ready", Duration::from_secs(60));
    // ROS_IP is the address the node gives the master.
    let pubs = publishers(&ros, "/map");
    assert!(pubs.contains("/slam_gmapping (http://127.0.0.1:"), "{pubs}");
    // Scans alone for 4 s, then with their tf.
    let mut peer = ros.cmd(PY);
    peer.args([
        support("ros_listen.py").to_str().unwrap(),
        "scans_then_tf",
        "4",
        "8",
    ]);
    let (mut peer, _out) = spawn_lines("ros_listen.py scans_then_tf", &mut peer, true);
    let line = wait_line(&err, "waiting for tf", Duration::from_secs(60));
    assert!(
        line.contains("odom") && line.contains("base_link"),
        "{line}"
    );
    let done = peer
        .wait_for(Duration::from_secs(60))
        .expect("the scan publisher did not finish");
    assert!(done.success());
    std::thread::sleep(Duration::from_secs(1));
    // Once tf came, the scans were processed.
    let (summary, processed) = stop_slam_node(&mut node);
    assert!(processed >= 5, "{summary}");
}

#[test]
fn ros_slam_takes_odometry_from_the_odom_topic_under_its_ros_name() {
    if !have_ros() {
        return;
    }
    let ros = Ros::start();
    let mut cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    // ROS_HOSTNAME instead of ROS_IP; `__name:=`; odometry from `odom`.
    cmd.env_remove("ROS_IP")
        .env("ROS_HOSTNAME", "localhost")
        .args(["ros", "slam", "__name:=mapper", "_odom_source:=topic"]);
    let (mut node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
    let ready = wait_line(&err, "ready", Duration::from_secs(60));
    assert!(
        ready.contains("/mapper ready") && ready.contains("odometry from /odom"),
        "{ready}"
    );
    let pubs = publishers(&ros, "/map");
    assert!(pubs.contains("/mapper (http://localhost:"), "{pubs}");
    let mut peer = ros.cmd(PY);
    peer.args([
        support("ros_listen.py").to_str().unwrap(),
        "scans_then_tf",
        "0",
        "6",
        "odom",
    ]);
    let (mut peer, _out) = spawn_lines("ros_listen.py scans_then_tf odom", &mut peer, true);
    let done = peer
        .wait_for(Duration::from_secs(60))
        .expect("the scan publisher did not finish");
    assert!(done.success());
    std::thread::sleep(Duration::from_secs(1));
    let (summary, processed) = stop_slam_node(&mut node);
    assert!(processed >= 10, "{summary}");
}

#[test]
fn ros_slam_refuses_a_publisher_with_another_md5sum() {
    if !have_ros() {
        return;
    }
    let ros = Ros::start();
    let mut pub_cmd = ros.cmd(PY);
    pub_cmd.args([
        support("ros_listen.py").to_str().unwrap(),
        "badmd5",
        "/scan",
    ]);
    let (_publisher, pub_out) = spawn_lines("ros_listen.py badmd5", &mut pub_cmd, true);
    wait_line(&pub_out, "ready", Duration::from_secs(60));
    let mut cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    cmd.args(["ros", "slam"]);
    let (mut node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
    let line = wait_line(&err, "error:", Duration::from_secs(60));
    assert!(line.contains("/scan") && line.contains("md5sum"), "{line}");
    let status = node
        .wait_for(Duration::from_secs(10))
        .expect("the node did not exit");
    assert_eq!(status.code(), Some(2));
}

fn have_roslaunch() -> bool {
    let ok = Command::new("sh")
        .args(["-c", "command -v roslaunch"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if sweeper_testkit::in_ci() {
            panic!("roslaunch is missing under CI: .ci/run installs ros-core");
        }
        eprintln!("SKIP: roslaunch not installed");
    }
    ok
}

/// roslaunch with sweeper-ros on ROS_PACKAGE_PATH (a ROS package by its
/// package.xml), without the TurtleBot's drivers (`bringup:=false`).
fn roslaunch(home: &Path, args: &[&str]) -> Command {
    let pkg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sweeper-ros");
    let mut c = Command::new("roslaunch");
    c.args(args)
        .args([
            "sweeper_ros",
            "turtlebot_gmapping_sweeper.launch",
            "bringup:=false",
        ])
        .arg(format!("sweeper:={}", env!("CARGO_BIN_EXE_sweeper")))
        .env("ROS_PACKAGE_PATH", pkg)
        .env("ROS_HOME", home)
        .env("ROS_LOG_DIR", home.join("log"))
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME");
    c
}

fn roslaunch_out(home: &Path, args: &[&str]) -> String {
    let o = roslaunch(home, args).output().unwrap();
    assert!(
        o.status.success(),
        "roslaunch {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn the_turtlebot_launch_file_puts_sweeper_where_the_gmapping_demo_has_its_nodes() {
    if !have_roslaunch() {
        return;
    }
    let home = tempfile::tempdir().unwrap();
    let nodes = roslaunch_out(home.path(), &["--nodes"]);
    let nodes: Vec<&str> = nodes.lines().collect();
    assert_eq!(
        nodes,
        [
            "/camera/depthimage_to_laserscan",
            "/slam_gmapping",
            "/sweeper_coverage"
        ]
    );
    // The demo's topics: the Kinect's depth image in, /scan between the
    // two, the slam node's default map and tf names.
    let d2s = roslaunch_out(home.path(), &["--args", "/camera/depthimage_to_laserscan"]);
    for want in [
        "sweeper_node depth2scan",
        "image:=/camera/depth/image_raw",
        "camera_info:=/camera/depth/camera_info",
        "scan:=/scan",
        "ROS_NAMESPACE=\"/camera\"",
    ] {
        assert!(d2s.contains(want), "{want} missing: {d2s}");
    }
    let slam = roslaunch_out(home.path(), &["--args", "/slam_gmapping"]);
    assert!(
        slam.contains("sweeper_node slam") && slam.contains("scan:=/scan"),
        "{slam}"
    );
    // gmapping.launch.xml's and 3dsensor.launch's parameter values.
    let params = roslaunch_out(home.path(), &["--dump-params"]);
    for want in [
        "/slam_gmapping/base_frame: base_footprint",
        "/slam_gmapping/odom_frame: odom",
        "/slam_gmapping/particles: 80",
        "/slam_gmapping/maxUrange: 6.0",
        "/slam_gmapping/linearUpdate: 0.5",
        "/camera/depthimage_to_laserscan/scan_height: 10",
        "/camera/depthimage_to_laserscan/range_min: 0.45",
        "/camera/depthimage_to_laserscan/output_frame_id: camera_depth_frame",
        "/sweeper_coverage/robot_radius: 0.2",
    ] {
        assert!(params.contains(want), "{want} missing: {params}");
    }
}

#[test]
fn the_turtlebot_launch_file_starts_the_nodes_on_a_roscore() {
    if !have_ros() || !have_roslaunch() {
        return;
    }
    let ros = Ros::start();
    let mut cmd = roslaunch(ros.home.path(), &[]);
    cmd.env("ROS_MASTER_URI", &ros.uri)
        .env("ROS_IP", "127.0.0.1");
    let mut sh = Command::new("sh");
    sh.arg("-c")
        .arg("exec \"$@\" 2>&1")
        .arg("sh")
        .arg(cmd.get_program())
        .args(cmd.get_args())
        .envs(cmd.get_envs().filter_map(|(k, v)| v.map(|v| (k, v))));
    let (mut launch, out) = spawn_lines("roslaunch", &mut sh, true);
    let mut ready = Vec::new();
    let t0 = Instant::now();
    while ready.len() < 3 {
        let left = Duration::from_secs(90).saturating_sub(t0.elapsed());
        let l = out
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("nodes ready within 90 s: {ready:?}"));
        for name in [
            "/camera/depthimage_to_laserscan ready",
            "/slam_gmapping ready",
            "/sweeper_coverage ready",
        ] {
            if l.contains(name) && !ready.contains(&name) {
                ready.push(name);
            }
        }
    }
    let status = launch
        .stop(Duration::from_secs(30))
        .expect("roslaunch did not stop on SIGINT");
    assert!(status.success(), "roslaunch exited with {status}");
}

/// The TUM Freiburg 2 intrinsics (../shared/README.md).
const TUM_K: [&str; 4] = ["520.908620", "521.007327", "325.141442", "249.701764"];

/// `sweeper depth2scan --json` of `depth` (scale `units_per_m`) with the
/// TUM intrinsics and `extra` options.
fn cli_scan(depth: &Path, units_per_m: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "depth2scan",
        depth.to_str().unwrap(),
        "--depth-scale",
        units_per_m,
        "--json",
    ];
    for (k, v) in ["--fx", "--fy", "--cx", "--cy"].iter().zip(TUM_K) {
        args.extend([*k, v]);
    }
    args.extend(extra);
    let o = sweeper(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn ros_depth2scan_gives_the_scan_of_sweeper_depth2scan() {
    let (Some(f1), Some(f2)) = (
        sweeper_testkit::shared_data("depth/tum_fr2_1_depth.png"),
        sweeper_testkit::shared_data("depth/tum_fr2_2_depth.png"),
    ) else {
        return;
    };
    if !have_ros() {
        return;
    }
    use sweeper_sense::depth::file::decode_png16;
    let dir = tempfile::tempdir().unwrap();
    // Frame 1 as a Kinect driver publishes it: 16UC1 millimetres (TUM
    // counts 1/5000 m, so mm = raw / 5 rounded); the CLI reads the same
    // millimetres from a 16-bit PGM.
    let (w, h, raw1) = decode_png16(&std::fs::read(&f1).unwrap()).unwrap();
    let mm: Vec<u16> = raw1.iter().map(|&r| (r + 2) / 5).collect();
    let mm_raw = dir.path().join("f1_mm.raw");
    std::fs::write(
        &mm_raw,
        mm.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>(),
    )
    .unwrap();
    let mm_pgm = dir.path().join("f1_mm.pgm");
    let mut pgm = format!("P5\n{w} {h}\n65535\n").into_bytes();
    pgm.extend(mm.iter().flat_map(|v| v.to_be_bytes()));
    std::fs::write(&mm_pgm, pgm).unwrap();
    // Frame 2 as 32FC1 metres: raw / 5000 in float, as the CLI scales it.
    let (w2, h2, raw2) = decode_png16(&std::fs::read(&f2).unwrap()).unwrap();
    assert_eq!((w2, h2), (w, h));
    let m_raw = dir.path().join("f2_m.raw");
    std::fs::write(
        &m_raw,
        raw2.iter()
            .flat_map(|&v| (f32::from(v) / 5000.0).to_le_bytes())
            .collect::<Vec<u8>>(),
    )
    .unwrap();
    let scan_height = "10";
    let expected = [
        cli_scan(&mm_pgm, "1000", &["--scan-height", scan_height]),
        cli_scan(&f2, "5000", &["--scan-height", scan_height]),
    ];

    let ros = Ros::start();
    // The camera's topics as the TurtleBot's Kinect launch names them: the
    // camera info is found beside the remapped image topic.
    let mut node_cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    node_cmd.args([
        "ros",
        "depth2scan",
        "image:=/camera/depth/image_raw",
        &format!("_scan_height:={scan_height}"),
        "_output_frame_id:=kinect_depth",
    ]);
    let (mut node, node_err) = spawn_lines("sweeper ros depth2scan", &mut node_cmd, false);
    let ready = wait_line(&node_err, "ready", Duration::from_secs(60));
    assert!(ready.contains("/camera/depth/camera_info"), "{ready}");
    let out_json = dir.path().join("scans.json");
    let mut cam = ros.cmd(PY);
    cam.arg(support("ros_depth.py"))
        .args(["/camera/depth/image_raw", "/camera/depth/camera_info"])
        .args([w.to_string(), h.to_string()])
        .args(TUM_K)
        .arg(&out_json)
        .arg("60")
        .arg(format!("16UC1:{}", mm_raw.display()))
        .arg(format!("32FC1:{}", m_raw.display()));
    let (mut cam, _cam_out) = spawn_lines("ros_depth.py", &mut cam, true);
    let heard = cam
        .wait_for(Duration::from_secs(90))
        .expect("the camera peer did not finish");
    assert!(heard.success(), "no scan came back for each frame");
    let status = node
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(
        status.success(),
        "sweeper ros depth2scan exited with {status}"
    );
    let summary = read_stdout(&mut node);
    assert!(summary.contains("0 images not converted"), "{summary}");

    let got: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    let got = got["scans"].as_array().unwrap();
    assert_eq!(got.len(), 2);
    for (k, (live, cli)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(live["frame_id"], "kinect_depth");
        assert!((live["scan_time"].as_f64().unwrap() - 1.0 / 30.0).abs() < 1e-7);
        for key in [
            "angle_min",
            "angle_max",
            "angle_increment",
            "range_min",
            "range_max",
        ] {
            let (a, b) = (live[key].as_f64().unwrap(), cli[key].as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "frame {k} {key}: {a} live, {b} sweeper depth2scan"
            );
        }
        let (lr, cr) = (
            live["ranges"].as_array().unwrap(),
            cli["ranges"].as_array().unwrap(),
        );
        assert_eq!(lr.len(), cr.len(), "frame {k}: beam count");
        assert_eq!(lr.len(), w as usize);
        let mut returns = 0;
        for (i, (a, b)) in lr.iter().zip(cr).enumerate() {
            match (a.as_f64(), b.as_f64()) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    returns += 1;
                    assert!(
                        (a - b).abs() <= 1e-6 * b,
                        "frame {k} beam {i}: {a} live, {b} sweeper depth2scan"
                    );
                }
                _ => panic!("frame {k} beam {i}: {a} live, {b} sweeper depth2scan"),
            }
        }
        assert!(
            returns > 100,
            "frame {k}: only {returns} beams with a return"
        );
        eprintln!(
            "frame {k}: {returns} of {} beams with a return, equal",
            lr.len()
        );
    }
}

/// `sweeper plan MAP --from --to --robot-radius 0.177 --json`'s path (x, y).
fn cli_plan(map: &Path, from: (f64, f64), to: (f64, f64)) -> (Vec<[f64; 2]>, f64) {
    let o = sweeper(&[
        "plan",
        map.to_str().unwrap(),
        "--from",
        &format!("{},{}", from.0, from.1),
        "--to",
        &format!("{},{}", to.0, to.1),
        "--robot-radius",
        "0.177",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let path = v["path_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    (path, v["length_m"].as_f64().unwrap())
}

/// Asserts a live plan (x, y, yaw per pose) is the CLI's path, pose by
/// pose (the map's resolution travels as float32, hence 1e-4 m).
fn assert_same_path(what: &str, live: &serde_json::Value, cli: &[[f64; 2]], cli_len_m: f64) {
    let live: Vec<[f64; 2]> = live
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
        .collect();
    assert_eq!(live.len(), cli.len(), "{what}: pose count");
    for (i, (a, b)) in live.iter().zip(cli).enumerate() {
        assert!(
            (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4,
            "{what} pose {i}: {a:?} live, {b:?} sweeper plan"
        );
    }
    let len: f64 = live
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    assert!(
        (len - cli_len_m).abs() < 1e-3,
        "{what}: {len} m live, {cli_len_m} m sweeper plan"
    );
}

#[test]
fn ros_planner_make_plan_returns_the_path_of_sweeper_plan() {
    let Some(yaml) = sweeper_testkit::shared_data("maps/ros/nav2_depot/depot.yaml") else {
        return;
    };
    if !have_ros() {
        return;
    }
    let grid = sweeper_map::io::read_map_server(&yaml).unwrap();
    let (a, b, c) = ((3.0, 3.0), (27.0, 12.0), (25.0, 10.0));
    let (ab, ab_len) = cli_plan(&yaml, a, b);
    let (cb, cb_len) = cli_plan(&yaml, c, b);
    assert!(ab.len() > 100 && cb.len() > 10);
    // A goal in a wall: the centre of an occupied cell.
    let wall = grid
        .iter()
        .find(|(_, s)| *s == CellState::Occupied)
        .map(|(cell, _)| grid.cell_center(cell))
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let spec = serde_json::json!({
        "map": {
            "width": grid.width(),
            "height": grid.height(),
            "resolution": grid.resolution_m(),
            "origin": [grid.origin().x, grid.origin().y],
            "data": grid.cells().iter().map(|s| match s {
                CellState::Free => 0,
                CellState::Occupied => 100,
                CellState::Unknown => -1,
            }).collect::<Vec<i32>>(),
        },
        "requests": [[a.0, a.1, b.0, b.1], [c.0, c.1, b.0, b.1], [a.0, a.1, wall.0, wall.1]],
        "robot": [a.0, a.1],
        "goal": [b.0, b.1, 0.5],
    });
    let spec_path = dir.path().join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();

    let ros = Ros::start();
    let mut node_cmd = ros.cmd(env!("CARGO_BIN_EXE_sweeper"));
    node_cmd.args(["ros", "planner", "_robot_radius:=0.177"]);
    let (mut node, node_err) = spawn_lines("sweeper ros planner", &mut node_cmd, false);
    let ready = wait_line(&node_err, "ready", Duration::from_secs(60));
    assert!(ready.contains("/move_base/make_plan"), "{ready}");
    let out_json = dir.path().join("plans.json");
    let mut client = ros.cmd(PY);
    client
        .arg(support("ros_plan.py"))
        .arg(&spec_path)
        .arg(&out_json)
        .arg("90")
        .stdin(Stdio::piped());
    let (mut client, client_out) = spawn_lines("ros_plan.py", &mut client, true);
    wait_line(&client_out, "ready", Duration::from_secs(60));
    let got_map = wait_line(&node_err, "received", Duration::from_secs(60));
    assert!(got_map.contains("604x307"), "{got_map}");
    {
        use std::io::Write;
        let mut stdin = client.child.stdin.take().unwrap();
        writeln!(stdin, "go").unwrap();
    }
    // The goal in the wall is refused with an error line, not a crash.
    let refused = wait_line(&node_err, "error:", Duration::from_secs(60));
    assert!(
        refused.contains("goal") && refused.contains("obstacle"),
        "{refused}"
    );
    let done = client
        .wait_for(Duration::from_secs(120))
        .expect("the planner client did not finish");
    assert!(done.success(), "the planner client timed out");
    let status = node
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(status.success(), "sweeper ros planner exited with {status}");

    let got: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    let plans = got["plans"].as_array().unwrap();
    assert_eq!(plans.len(), 3);
    assert_same_path("make_plan a -> b", &plans[0], &ab, ab_len);
    assert_same_path("make_plan c -> b", &plans[1], &cb, cb_len);
    assert!(
        plans[2].as_array().unwrap().is_empty(),
        "a goal in a wall gives an empty plan"
    );
    // A goal on move_base_simple/goal, from the robot's pose on tf.
    assert_same_path("goal topic", &got["topic_plan"], &ab, ab_len);
    let last = got["topic_plan"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert!(
        (last[2].as_f64().unwrap() - 0.5).abs() < 1e-6,
        "the goal's heading"
    );
    eprintln!(
        "ros planner: {} and {} poses, {ab_len:.3} m and {cb_len:.3} m, as sweeper plan",
        ab.len(),
        cb.len()
    );
}
