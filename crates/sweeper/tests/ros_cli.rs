//! `sweeper ros …` against the real ROS 1 middleware: Debian's roscore,
//! `rosbag play` and a rospy peer (tests/support/ros_listen.py, run with
//! Debian's /usr/bin/python3, whose ROS packages are for that Python).
//!
//! Each test starts its own roscore on a free loopback port, and stops
//! every process it started when it ends (pass or fail), within bounded
//! time. Without a ROS install the tests print SKIP outside CI and fail
//! under CI (`.ci/run` installs it).

use std::io::{BufRead, BufReader};
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use sweeper_map::CellState;

const PY: &str = "/usr/bin/python3";

fn have_ros() -> bool {
    let ok = ["roscore", "rosbag", "rosparam"].iter().all(|t| {
        Command::new("sh")
            .args(["-c", &format!("command -v {t}")])
            .output()
            .is_ok_and(|o| o.status.success())
    }) && Path::new(PY).exists();
    if !ok {
        if sweeper_testkit::in_ci() {
            panic!("ROS 1 (roscore, rosbag, rosparam, rospy) is missing under CI: .ci/run installs ros-core");
        }
        eprintln!("SKIP: ROS 1 (roscore, rosbag, rospy) not installed");
    }
    ok
}

/// A child process in its own process group, stopped with its children
/// when dropped.
struct Proc {
    name: &'static str,
    child: Child,
}

impl Proc {
    fn spawn(name: &'static str, cmd: &mut Command) -> Proc {
        let child = cmd
            .process_group(0)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        Proc { name, child }
    }

    fn signal(&self, sig: &str) {
        let _ = Command::new("kill")
            .args([sig, "--", &format!("-{}", self.child.id())])
            .stderr(Stdio::null())
            .status();
    }

    /// Waits up to `limit` for the process to exit.
    fn wait_for(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
        let t0 = Instant::now();
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            if t0.elapsed() > limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// SIGINT, then SIGKILL after `grace`.
    fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
        if let Ok(Some(s)) = self.child.try_wait() {
            return Some(s);
        }
        self.signal("-INT");
        let s = self.wait_for(grace);
        if s.is_none() {
            eprintln!("{} did not stop on SIGINT; killed", self.name);
            self.signal("-KILL");
            let _ = self.child.wait();
        }
        s
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(5));
        // Children that left the group's leader behind.
        self.signal("-KILL");
    }
}

/// A roscore of its own on a free loopback port, with its logs in a
/// temporary folder.
struct Ros {
    uri: String,
    home: tempfile::TempDir,
    core: Proc,
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Ros {
    fn start() -> Ros {
        let home = tempfile::tempdir().unwrap();
        let port = free_port();
        let uri = format!("http://127.0.0.1:{port}");
        let mut cmd = Command::new("roscore");
        cmd.args(["-p", &port.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        ros_env(&mut cmd, &uri, home.path());
        let mut core = Proc::spawn("roscore", &mut cmd);
        let t0 = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "roscore did not start"
            );
            assert!(core.child.try_wait().unwrap().is_none(), "roscore exited");
            std::thread::sleep(Duration::from_millis(100));
        }
        let ros = Ros { uri, home, core };
        // The master answers once rosparam can talk to it.
        let t0 = Instant::now();
        while !ros
            .cmd("rosparam")
            .args(["set", "/sweeper_test_up", "1"])
            .output()
            .unwrap()
            .status
            .success()
        {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "roscore's master did not answer"
            );
            std::thread::sleep(Duration::from_millis(200));
        }
        ros
    }

    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        ros_env(&mut c, &self.uri, self.home.path());
        c
    }
}

impl Drop for Ros {
    fn drop(&mut self) {
        self.core.stop(Duration::from_secs(10));
    }
}

/// The environment of a node on the master at `uri` (loopback only), with
/// ROS's logs under `home`.
fn ros_env<'a>(c: &'a mut Command, uri: &str, home: &Path) -> &'a mut Command {
    c.env("ROS_MASTER_URI", uri)
        .env("ROS_IP", "127.0.0.1")
        .env_remove("ROS_HOSTNAME")
        .env_remove("ROS_NAMESPACE")
        .env("ROS_HOME", home)
        .env("ROS_LOG_DIR", home.join("log"))
        // Debian's ROS Python, not another Python first on PATH.
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME")
}

/// Spawns a process whose stderr (or stdout) lines are forwarded to a
/// channel (and echoed to the test's stderr).
fn spawn_lines(
    name: &'static str,
    cmd: &mut Command,
    stdout: bool,
) -> (Proc, mpsc::Receiver<String>) {
    if stdout {
        cmd.stdout(Stdio::piped()).stderr(Stdio::inherit());
    } else {
        cmd.stderr(Stdio::piped()).stdout(Stdio::piped());
    }
    let mut p = Proc::spawn(name, cmd);
    let (tx, rx) = mpsc::channel();
    let pipe: Box<dyn std::io::Read + Send> = if stdout {
        Box::new(p.child.stdout.take().unwrap())
    } else {
        Box::new(p.child.stderr.take().unwrap())
    };
    std::thread::spawn(move || {
        for l in BufReader::new(pipe).lines().map_while(Result::ok) {
            eprintln!("[{name}] {l}");
            let _ = tx.send(l);
        }
    });
    (p, rx)
}

fn wait_line(rx: &mpsc::Receiver<String>, what: &str, limit: Duration) -> String {
    let t0 = Instant::now();
    loop {
        let left = limit.saturating_sub(t0.elapsed());
        match rx.recv_timeout(left) {
            Ok(l) if l.contains(what) => return l,
            Ok(_) => {}
            Err(_) => panic!("no line containing {what:?} within {limit:?}"),
        }
    }
}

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

/// A support file of sweeper-log's tests (the `rosbags` bag writer).
fn log_support(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sweeper-log/tests/support")
        .join(file)
}

/// The node's summary line ("ros slam: …") from its stdout.
fn read_stdout(p: &mut Proc) -> String {
    let mut s = String::new();
    if let Some(mut o) = p.child.stdout.take() {
        use std::io::Read;
        let _ = o.read_to_string(&mut s);
    }
    s
}

#[test]
fn ros_slam_on_a_played_bag_publishes_the_offline_map() {
    let Some(clf) = sweeper_testkit::shared_data("slam/intel910_odom.clf") else {
        return;
    };
    if !have_ros() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("intel910.bag");
    // The bag is written by the third-party `rosbags` package, not by
    // sweeper, with /tf_static latched as `rosbag record` stores it.
    let st = Command::new("python3")
        .arg(log_support("rosbags_from_clf.py"))
        .arg(&clf)
        .arg(&bag)
        .arg("-")
        .status()
        .unwrap();
    assert!(st.success(), "rosbags could not write the bag");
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

    let ros = Ros::start();
    assert!(ros
        .cmd("rosparam")
        .args(["set", "/use_sim_time", "true"])
        .status()
        .unwrap()
        .success());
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
    let status = node
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(status.success(), "sweeper ros slam exited with {status}");
    let summary = read_stdout(&mut node);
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
    let (w, h) = (
        m["width"].as_u64().unwrap() as usize,
        m["height"].as_u64().unwrap() as usize,
    );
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
fn ros_slam_waits_for_the_master_and_stops_on_sigint() {
    if !have_ros() {
        return;
    }
    // No master yet on this port: the node waits and says so.
    let port = free_port();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_sweeper"));
    cmd.args(["ros", "slam"])
        .env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .env("ROS_IP", "127.0.0.1");
    let (mut node, err) = spawn_lines("sweeper ros slam", &mut cmd, false);
    wait_line(&err, "waiting for the ROS master", Duration::from_secs(30));
    let status = node
        .stop(Duration::from_secs(10))
        .expect("the waiting node did not stop on SIGINT");
    assert!(status.success(), "{status}");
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
    let status = node
        .stop(Duration::from_secs(20))
        .expect("the node did not stop on SIGINT");
    assert!(status.success(), "sweeper ros slam exited with {status}");
    // Once tf came, the scans were processed.
    let summary = read_stdout(&mut node);
    let processed: u64 = summary
        .split(" processed")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count in {summary}"));
    assert!(processed >= 5, "{summary}");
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
    while ready.len() < 2 {
        let left = Duration::from_secs(90).saturating_sub(t0.elapsed());
        let l = out
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("nodes ready within 90 s: {ready:?}"));
        for name in ["/slam_gmapping ready", "/sweeper_coverage ready"] {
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
