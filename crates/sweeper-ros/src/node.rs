//! Starting and stopping a node: the environment the ROS arguments stand
//! for, connecting to the master (waiting while it is not up yet),
//! checking that a topic is published with the type the node needs, and
//! SIGINT/SIGTERM.

use std::time::{Duration, Instant};

use roslibrust::ros1::NodeHandle;
use roslibrust::{GraphProvider, RosMessageType};

use crate::args::NodeArgs;
use crate::error::RosError;

/// How often the master is tried again while it is not reachable.
pub const MASTER_RETRY: Duration = Duration::from_secs(1);
/// How often a waiting node says so again.
pub const WAIT_REPORT: Duration = Duration::from_secs(10);

/// Sets `ROS_IP` / `ROS_HOSTNAME` from `__ip:=` / `__hostname:=` (the
/// client reads the environment). Call before any thread is started.
pub fn apply_env(args: &NodeArgs) {
    if let Some(ip) = &args.ip {
        std::env::set_var("ROS_IP", ip);
    }
    if let Some(h) = &args.hostname {
        std::env::set_var("ROS_HOSTNAME", h);
    }
}

/// Forwards the ROS client's warnings and errors (a publisher refusing the
/// connection, …) to stderr as `warning:` lines, except an md5sum mismatch,
/// which goes to the node as an error (see [`on_md5_mismatch`]).
struct StderrLog;

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let text = r.args().to_string();
        if let Some(e) = md5_mismatch(&text) {
            let tx = MD5_ERRORS.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(tx) = tx.as_ref() {
                if tx.send(e).is_ok() {
                    return;
                }
            }
        }
        // The first line: the client appends a backtrace to some errors.
        eprintln!("warning: ros: {}", text.lines().next().unwrap_or_default());
    }
    fn flush(&self) {}
}

/// Where the md5sum mismatches the client reports go.
static MD5_ERRORS: std::sync::Mutex<Option<tokio::sync::mpsc::UnboundedSender<RosError>>> =
    std::sync::Mutex::new(None);

/// Sends the md5sum mismatches the client meets on the topics the node
/// subscribes to as [`RosError::Md5`] on `tx`, to end the node with an
/// error. rospy and roscpp only log a mismatch and keep waiting; but the
/// same type name with another md5sum is two versions of the message
/// definition, which no waiting mends, so the node says so and stops.
pub fn on_md5_mismatch(tx: tokio::sync::mpsc::UnboundedSender<RosError>) {
    *MD5_ERRORS.lock().unwrap_or_else(|p| p.into_inner()) = Some(tx);
}

/// The mismatch in the client's message "Tried to subscribe to TOPIC, but
/// md5sums do not match. Expected Some(\"A\"), received Some(\"B\")" (or
/// `None` when the publisher answered with an error instead of its sum;
/// the client's error type is not exported, only its message).
pub fn md5_mismatch(msg: &str) -> Option<RosError> {
    let rest = msg.strip_prefix("Tried to subscribe to ")?;
    let (topic, rest) = rest.split_once(", but md5sums do not match. Expected ")?;
    let (expected, found) = rest.split_once(", received ")?;
    let sum = |s: &str| {
        s.trim()
            .strip_prefix("Some(")
            .and_then(|s| s.strip_suffix(')'))
            .map(|v| v.trim_matches('"').to_string())
    };
    Some(RosError::Md5 {
        topic: topic.to_string(),
        found: sum(found),
        expected: sum(expected).unwrap_or_default(),
    })
}

/// The first error a node's tasks report (`None` when they all ended).
/// A publisher of another type also refuses the node's md5sum, and the
/// client may say so before the master's type check does: a mismatch with
/// no sum from the publisher waits up to two type checks for the clearer
/// "published as another type" error.
pub async fn first_error(
    rx: &mut tokio::sync::mpsc::UnboundedReceiver<RosError>,
) -> Option<RosError> {
    let e = rx.recv().await?;
    if !matches!(e, RosError::Md5 { found: None, .. }) {
        return Some(e);
    }
    let wait = tokio::time::sleep(2 * TYPE_CHECK_PERIOD);
    tokio::pin!(wait);
    loop {
        tokio::select! {
            _ = &mut wait => return Some(e),
            next = rx.recv() => match next {
                Some(t @ RosError::TopicType { .. }) => return Some(t),
                Some(_) => {}
                None => return Some(e),
            },
        }
    }
}

static LOGGER: StderrLog = StderrLog;

/// Installs the stderr forwarding of the client's warnings (once).
pub fn init_logging() {
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Warn);
    }
}

/// Connects to the master named by `args`, retrying every
/// [`MASTER_RETRY`] while it is not reachable (saying so on stderr every
/// [`WAIT_REPORT`]).
pub async fn connect(args: &NodeArgs) -> Result<NodeHandle, RosError> {
    let start = Instant::now();
    let mut last_report: Option<Instant> = None;
    loop {
        match NodeHandle::new(&args.master_uri, &args.name).await {
            Ok(nh) => {
                if last_report.is_some() {
                    eprintln!(
                        "note: connected to the ROS master at {} after {:.0} s",
                        args.master_uri,
                        start.elapsed().as_secs_f64()
                    );
                }
                return Ok(nh);
            }
            Err(e) => {
                if last_report.is_none_or(|t| t.elapsed() >= WAIT_REPORT) {
                    eprintln!(
                        "note: waiting for the ROS master at {} ({e}); retrying every {} s",
                        args.master_uri,
                        MASTER_RETRY.as_secs()
                    );
                    last_report = Some(Instant::now());
                }
                tokio::time::sleep(MASTER_RETRY).await;
            }
        }
    }
}

/// Fails when `topic` is known to the master with another type than `T`.
pub async fn check_topic_type<T: RosMessageType>(
    nh: &NodeHandle,
    topic: &str,
) -> Result<(), RosError> {
    let topics = nh
        .list_topics()
        .await
        .map_err(|e| RosError::middleware("listing topics", e))?;
    let expected = T::DESCRIPTION.ros_type_name;
    match topics.iter().find(|t| t.name == topic) {
        Some(t) if t.type_name != expected && t.type_name != "*" => Err(RosError::TopicType {
            topic: topic.to_string(),
            found: t.type_name.clone(),
            expected: expected.to_string(),
        }),
        _ => Ok(()),
    }
}

/// How often a node checks the types of the topics it reads
/// ([`crate::lifecycle::spawn_type_watch`]).
pub const TYPE_CHECK_PERIOD: Duration = Duration::from_secs(2);

/// The messages a subscriber's buffer overflowed by, when `e` says so
/// (the client's error type is not exported, only its message).
pub fn lagged_count(e: &impl std::fmt::Display) -> Option<u64> {
    let s = e.to_string();
    let rest = s.strip_prefix("you are too slow, ")?;
    rest.split_whitespace().next()?.parse().ok()
}

/// A future that resolves when the process receives SIGINT or SIGTERM.
///
/// The handlers are installed when this is called, not when the future is
/// first polled, so a signal that arrives while the node is still waiting
/// for the master (before any poll) is not lost to the default action.
/// Call it inside the runtime.
pub fn shutdown_signal() -> impl std::future::Future<Output = ()> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let handlers = (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        );
        async move {
            match handlers {
                (Ok(mut i), Ok(mut t)) => {
                    tokio::select! {
                        _ = i.recv() => {}
                        _ = t.recv() => {}
                    }
                }
                _ => {
                    let _ = tokio::signal::ctrl_c().await;
                }
            }
        }
    }
    #[cfg(not(unix))]
    {
        async {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

/// A multi-threaded runtime for the client (two workers: the node's I/O is
/// light, the algorithms run on their own threads).
pub fn runtime() -> Result<tokio::runtime::Runtime, RosError> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| RosError::middleware("starting the runtime", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clients_md5_mismatch_message_becomes_an_error_naming_the_topic() {
        let e = md5_mismatch(
            r#"Tried to subscribe to /scan, but md5sums do not match. Expected Some("90c7ef2dc6895d81024acba2ac42f369"), received None"#,
        )
        .unwrap()
        .to_string();
        assert!(
            e.starts_with("topic /scan:") && e.contains("90c7ef2dc6895d81024acba2ac42f369"),
            "{e}"
        );
        let e = md5_mismatch(
            r#"Tried to subscribe to /map, but md5sums do not match. Expected Some("a"), received Some("b")"#,
        )
        .unwrap();
        assert!(
            matches!(&e, RosError::Md5 { topic, found: Some(found), expected } if topic == "/map" && found == "b" && expected == "a"),
            "{e}"
        );
        assert!(md5_mismatch("Unable to send subscribe request").is_none());
    }

    #[test]
    fn the_clients_overflow_message_gives_its_count() {
        assert_eq!(
            lagged_count(&"you are too slow, 12 messages were skipped"),
            Some(12)
        );
        assert_eq!(lagged_count(&"serde_rosmsg Error: eof"), None);
    }
}
