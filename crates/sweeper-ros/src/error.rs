//! The one error type of the ROS nodes.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum RosError {
    /// A command-line argument that is not a ROS argument the node knows.
    #[error("{0}")]
    Args(String),
    /// A parameter with a value the node cannot use.
    #[error("parameter {name}: {problem}")]
    Param { name: String, problem: String },
    /// The master, or a call to it, failed.
    #[error("ROS master {uri}: {problem}")]
    Master { uri: String, problem: String },
    /// A topic published with another type than the node expects.
    #[error("topic {topic} is published as {found}, but this node needs {expected}")]
    TopicType {
        topic: String,
        found: String,
        expected: String,
    },
    /// A publisher of a topic the node reads sends another definition of
    /// the message (same type name, other md5sum).
    #[error("topic {topic}: a publisher sends another version of the message (md5sum {}, this node's {expected}); rebuild one side from the same message definitions", found.as_deref().unwrap_or("not given: the publisher refused this node's"))]
    Md5 {
        topic: String,
        /// `None` when the publisher answered with an error, not its sum.
        found: Option<String>,
        expected: String,
    },
    /// Registering a topic or service, or publishing, failed.
    #[error("{0}")]
    Middleware(String),
    /// The algorithm refused the input.
    #[error(transparent)]
    Slam(#[from] sweeper_slam::SlamError),
    /// The coverage planner refused the map or the start.
    #[error(transparent)]
    Cover(#[from] sweeper_cover::CoverError),
}

impl RosError {
    pub(crate) fn middleware(what: &str, e: impl std::fmt::Display) -> RosError {
        RosError::Middleware(format!("{what}: {e}"))
    }
}
