//! A node's life from start to stop: signal handlers installed first,
//! the master waited for (a signal while waiting stops cleanly), then the
//! node runs until SIGINT/SIGTERM or until one of its tasks reports a
//! fatal error.

use std::future::Future;
use std::pin::Pin;

use roslibrust::ros1::NodeHandle;
use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};

use crate::args::NodeArgs;
use crate::error::RosError;
use crate::node;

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

    /// A sender for the node's tasks.
    pub fn fatal_tx(&self) -> FatalTx {
        self.tx.clone()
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
