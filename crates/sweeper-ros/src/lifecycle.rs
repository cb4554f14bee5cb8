//! A node's life from start to stop: signal handlers installed first,
//! the master waited for (a signal while waiting stops cleanly), then the
//! node runs until SIGINT/SIGTERM or until one of its tasks reports a
//! fatal error; and the subscriptions every node has in common (`/clock`
//! under sim time, `/tf` and `/tf_static`, the type check of the topics it
//! reads).

use std::future::Future;
use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use roslibrust::ros1::NodeHandle;
use roslibrust::RosMessageType;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};
use tokio::task::JoinSet;

use crate::args::NodeArgs;
use crate::clock::RosClock;
use crate::convert;
use crate::error::RosError;
use crate::msgs::{rosgraph_msgs, tf2_msgs};
use crate::node::{self, TYPE_CHECK_PERIOD};
use crate::params::{ParamClient, Params};
use crate::tf::TfBuffer;

/// Runs a node's body (`node`, typically its `run_async`) on a fresh
/// runtime, with the environment its ROS arguments stand for and the
/// client's warnings on stderr.
pub fn run(
    args: &NodeArgs,
    node: impl Future<Output = Result<String, RosError>>,
) -> Result<String, RosError> {
    node::apply_env(args);
    node::init_logging();
    node::runtime()?.block_on(node)
}

/// Where a task sends the error that ends the node.
pub type FatalTx = UnboundedSender<RosError>;

/// Reports `e` as the error that ends the node.
pub fn fatal(tx: &FatalTx, e: RosError) {
    let _ = tx.send(e);
}

/// The signal stream and the fatal-error channel of one node run.
pub struct Lifecycle {
    shutdown: Pin<Box<dyn Future<Output = ()> + Send>>,
    tx: FatalTx,
    rx: UnboundedReceiver<RosError>,
}

impl Lifecycle {
    /// Installs the signal handlers (call inside the runtime, before
    /// anything can block).
    pub fn new() -> Lifecycle {
        let (tx, rx) = unbounded_channel();
        // The client's md5sum mismatches end the node too.
        node::on_md5_mismatch(tx.clone());
        Lifecycle {
            shutdown: Box::pin(node::shutdown_signal()),
            tx,
            rx,
        }
    }

    /// Connects to the master, waiting while it is not up; `None` when a
    /// signal came first.
    pub async fn connect(&mut self, args: &NodeArgs) -> Result<Option<NodeHandle>, RosError> {
        tokio::select! {
            nh = node::connect(args) => nh.map(Some),
            _ = &mut self.shutdown => Ok(None),
        }
    }

    /// Connects (as [`Self::connect`]) and reads the node's parameters
    /// (the server's, overlaid with the command line's), with the sim-time
    /// clock when `/use_sim_time` is set; `None` when a signal came first.
    pub async fn start(
        &mut self,
        args: &NodeArgs,
    ) -> Result<Option<(NodeHandle, Params, RosClock)>, RosError> {
        let Some(nh) = self.connect(args).await? else {
            return Ok(None);
        };
        let params = ParamClient::new(&args.master_uri, &args.name)
            .node_params(&args.name, &args.params)
            .await?;
        let clock = if params.use_sim_time {
            RosClock::simulated()
        } else {
            RosClock::wall()
        };
        Ok(Some((nh, params, clock)))
    }

    /// A sender for the node's tasks.
    pub fn fatal_tx(&self) -> FatalTx {
        self.tx.clone()
    }

    /// An error a task sent that [`Self::until_stopped`] has not returned
    /// (one sent while the node was stopping).
    pub fn pending_error(&mut self) -> Option<RosError> {
        self.rx.try_recv().ok()
    }

    /// Runs until SIGINT/SIGTERM (Ok) or a task's fatal error (Err).
    pub async fn until_stopped(&mut self) -> Result<(), RosError> {
        tokio::select! {
            _ = &mut self.shutdown => Ok(()),
            e = node::first_error(&mut self.rx) => e.map_or(Ok(()), Err),
        }
    }
}

impl Default for Lifecycle {
    fn default() -> Self {
        Lifecycle::new()
    }
}

/// Says something at most every [`node::WAIT_REPORT`].
#[derive(Debug, Default)]
pub struct Throttle(Option<Instant>);

impl Throttle {
    pub fn say(&mut self, msg: impl FnOnce() -> String) {
        if self.0.is_none_or(|t| t.elapsed() >= node::WAIT_REPORT) {
            eprintln!("{}", msg());
            self.0 = Some(Instant::now());
        }
    }
}

/// Prints each warning about the node's configuration.
pub fn warn_all(args: &NodeArgs, warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {}: {w}", args.name);
    }
}

/// Runs `check` (typically [`node::check_topic_type`] for each topic the
/// node reads) every [`TYPE_CHECK_PERIOD`]; its first error ends the node.
pub fn spawn_type_watch<F, Fut>(tasks: &mut JoinSet<()>, tx: FatalTx, check: F)
where
    F: Fn() -> Fut + Send + 'static,
    Fut: Future<Output = Result<(), RosError>> + Send,
{
    tasks.spawn(async move {
        loop {
            if let Err(e) = check().await {
                fatal(&tx, e);
                return;
            }
            tokio::time::sleep(TYPE_CHECK_PERIOD).await;
        }
    });
}

/// Subscribes `topic` (queue `queue`) and runs `each` on every message in
/// one of the node's tasks. Messages the client could not take (a buffer
/// overflow, a broken one) are skipped: the type watch and the md5sum check
/// report the mismatches that would make every message fail.
pub async fn on_each<T: RosMessageType>(
    nh: &NodeHandle,
    tasks: &mut JoinSet<()>,
    topic: &str,
    queue: usize,
    mut each: impl FnMut(T) + Send + 'static,
) -> Result<(), RosError> {
    let mut sub = nh
        .subscribe::<T>(topic, queue)
        .await
        .map_err(|e| RosError::middleware(&format!("subscribing to {topic}"), e))?;
    tasks.spawn(async move {
        while let Some(m) = sub.next().await {
            if let Ok(m) = m {
                each(m);
            }
        }
    });
    Ok(())
}

/// Follows `/clock` when `clock` is simulated (`/use_sim_time`).
pub async fn follow_clock(
    nh: &NodeHandle,
    args: &NodeArgs,
    tasks: &mut JoinSet<()>,
    clock: &RosClock,
) -> Result<(), RosError> {
    if !clock.is_simulated() {
        return Ok(());
    }
    let c = clock.clone();
    on_each(
        nh,
        tasks,
        &args.resolve("/clock"),
        10,
        move |m: rosgraph_msgs::Clock| c.set(convert::stamp_s(&m.clock)),
    )
    .await
}

/// Feeds `tf` from `/tf` and `/tf_static`, running `then` after each
/// message (to wake a thread waiting for a transform).
pub async fn feed_tf(
    nh: &NodeHandle,
    args: &NodeArgs,
    tasks: &mut JoinSet<()>,
    tf: &Arc<Mutex<TfBuffer>>,
    then: impl Fn() + Clone + Send + 'static,
) -> Result<(), RosError> {
    for (topic, is_static) in [("/tf", false), ("/tf_static", true)] {
        let (tf, then) = (tf.clone(), then.clone());
        on_each(
            nh,
            tasks,
            &args.resolve(topic),
            1000,
            move |m: tf2_msgs::TFMessage| {
                tf.lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .insert_message(&m, is_static);
                then();
            },
        )
        .await?;
    }
    Ok(())
}
