//! Running ROS 1 processes for the `sweeper ros` tests and benchmarks:
//! a roscore of its own on a free loopback port, child processes in their
//! own process groups (stopped with their children when dropped), their
//! output lines on a channel. Included with `#[path]` by
//! `tests/ros_cli.rs` and `benches/ros_slam_keep_up.rs`.

use std::io::{BufRead, BufReader};
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

pub const PY: &str = "/usr/bin/python3";

pub fn have_ros() -> bool {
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
pub struct Proc {
    pub name: &'static str,
    pub child: Child,
}

impl Proc {
    pub fn spawn(name: &'static str, cmd: &mut Command) -> Proc {
        let child = cmd
            .process_group(0)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        Proc { name, child }
    }

    pub fn signal(&self, sig: &str) {
        let _ = Command::new("kill")
            .args([sig, "--", &format!("-{}", self.child.id())])
            .stderr(Stdio::null())
            .status();
    }

    /// Waits up to `limit` for the process to exit.
    pub fn wait_for(&mut self, limit: Duration) -> Option<std::process::ExitStatus> {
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
    pub fn stop(&mut self, grace: Duration) -> Option<std::process::ExitStatus> {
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
pub struct Ros {
    pub uri: String,
    pub home: tempfile::TempDir,
    pub core: Proc,
}

pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Ros {
    pub fn start() -> Ros {
        Ros::start_on(free_port())
    }

    /// A roscore on `port`.
    pub fn start_on(port: u16) -> Ros {
        let home = tempfile::tempdir().unwrap();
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

    /// A roscore with `/use_sim_time` set, as for `rosbag play --clock`.
    pub fn start_sim_time() -> Ros {
        let ros = Ros::start();
        assert!(ros
            .cmd("rosparam")
            .args(["set", "/use_sim_time", "true"])
            .status()
            .unwrap()
            .success());
        ros
    }

    pub fn cmd(&self, program: &str) -> Command {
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
pub fn ros_env<'a>(c: &'a mut Command, uri: &str, home: &Path) -> &'a mut Command {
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
pub fn spawn_lines(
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

pub fn wait_line(rx: &mpsc::Receiver<String>, what: &str, limit: Duration) -> String {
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

/// A support file of sweeper-log's tests (the `rosbags` bag writer).
pub fn log_support(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sweeper-log/tests/support")
        .join(file)
}

/// The node's summary line ("ros slam: …") from its stdout.
pub fn read_stdout(p: &mut Proc) -> String {
    let mut s = String::new();
    if let Some(mut o) = p.child.stdout.take() {
        use std::io::Read;
        let _ = o.read_to_string(&mut s);
    }
    s
}

/// intel910_odom.clf as a ROS 1 bag in `dir`, written by the third-party
/// `rosbags` package (not by sweeper), with /tf_static latched as `rosbag
/// record` stores it; None (SKIP) without ../shared.
pub fn intel910_bag(dir: &Path) -> Option<PathBuf> {
    let clf = sweeper_testkit::shared_data("slam/intel910_odom.clf")?;
    let bag = dir.join("intel910.bag");
    let st = Command::new("python3")
        .arg(log_support("rosbags_from_clf.py"))
        .arg(&clf)
        .arg(&bag)
        .arg("-")
        .status()
        .unwrap();
    assert!(st.success(), "rosbags could not write the bag");
    Some(bag)
}

/// Stops a `sweeper ros slam` node with SIGINT; its summary line and the
/// count of scans it processed.
pub fn stop_slam_node(node: &mut Proc) -> (String, u64) {
    let status = node
        .stop(Duration::from_secs(30))
        .expect("the node did not stop on SIGINT");
    assert!(status.success(), "sweeper ros slam exited with {status}");
    let summary = read_stdout(node);
    let processed = summary
        .split(" processed")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count in {summary}"));
    (summary, processed)
}
