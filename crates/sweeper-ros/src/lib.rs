//! ROS 1 nodes over sweeper's libraries, speaking the interfaces of the
//! packages they replace on a TurtleBot: `slam_gmapping` ([`slam`]),
//! `depthimage_to_laserscan` ([`depth2scan`]), move_base's global planner
//! ([`planner`]), and sweeper's coverage planner ([`coverage`]).
//!
//! The middleware is roslibrust's native ROS 1 client (XML-RPC to the
//! master, TCPROS between nodes); the message types are generated at build
//! time from copies of the standard `.msg` definitions (`msg/`). This crate
//! adds what a ROS node needs around that: the command-line conventions
//! (`from:=to`, `__name:=`, `_key:=value`, [`args`]), the parameter server
//! ([`params`]), `/use_sim_time` with `/clock` ([`clock`]), a tf buffer
//! ([`tf`]), conversion between ROS messages and sweeper's plain data types
//! ([`convert`]), and connecting, waiting and shutting down ([`node`]).

#![forbid(unsafe_code)]

pub mod args;
pub mod clock;
pub mod convert;
pub mod coverage;
pub mod depth2scan;
pub mod error;
pub mod lifecycle;
pub mod node;
pub mod params;
pub mod planner;
pub mod slam;
pub mod tf;

pub use args::NodeArgs;
pub use error::RosError;

/// The ROS 1 message and service types, generated from `msg/`.
#[allow(
    clippy::all,
    non_snake_case,
    non_camel_case_types,
    missing_docs,
    unused
)]
pub mod msgs {
    include!(concat!(env!("OUT_DIR"), "/msgs.rs"));
}
