//! A node's life from start to stop: signal handlers installed first,
//! the master waited for (a signal while waiting stops cleanly), then the
//! node runs until SIGINT/SIGTERM or until one of its tasks reports a
//! fatal error.

use std::future::Future;
use std::pin::Pin;
use std::time::{Duration, Instant};

use roslibrust::ros1::NodeHandle;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};

use crate::args::NodeArgs;
use crate::clock::RosClock;
use crate::error::RosError;
use crate::node;
use crate::params::{ParamClient, Params};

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

    /// Runs until SIGINT/SIGTERM (Ok) or a task's fatal error (Err).
    pub async fn until_stopped(&mut self) -> Result<(), RosError> {
        tokio::select! {
            _ = &mut self.shutdown => Ok(()),
            e = self.rx.recv() => e.map_or(Ok(()), Err),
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

/// How often the types of the topics a node reads are checked again.
pub const TYPE_CHECK_PERIOD: Duration = Duration::from_secs(2);

/// Runs `check` (typically [`node::check_topic_type`] for each topic the
/// node reads) every [`TYPE_CHECK_PERIOD`]; its first error ends the node.
pub fn spawn_type_watch<F, Fut>(tasks: &mut tokio::task::JoinSet<()>, tx: FatalTx, check: F)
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
