//! `sweeper ros …`: sweeper's ROS 1 nodes (sweeper-ros). Each takes the
//! arguments `rosrun`/`roslaunch` pass a node (`from:=to`, `__name:=`,
//! `_param:=value`) and reads ROS_MASTER_URI, ROS_IP/ROS_HOSTNAME and
//! ROS_NAMESPACE from the environment.

use anyhow::Context;
use sweeper_ros::NodeArgs;

/// The ROS arguments of a node (everything after the subcommand).
#[derive(clap::Args)]
pub struct RosNodeArgs {
    /// ROS arguments: remappings `from:=to`, `__name:=NAME`, `__ns:=NS`,
    /// `__master:=URI`, private parameters `_key:=value`
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub args: Vec<String>,
}

impl RosNodeArgs {
    fn parse(&self, default_name: &str) -> anyhow::Result<NodeArgs> {
        NodeArgs::parse(default_name, &self.args, |k| std::env::var(k).ok())
            .context("ROS arguments")
    }
}

#[derive(clap::Subcommand)]
pub enum RosCommand {
    /// slam_gmapping: scan + odometry (tf) in; map, map_metadata, map -> odom
    /// on tf and the dynamic_map service out
    Slam(RosNodeArgs),
    /// depthimage_to_laserscan: image (16UC1 mm or 32FC1 m) + camera_info in,
    /// scan out
    Depth2scan(RosNodeArgs),
    /// move_base's global planner: map + robot pose (tf) + goals on
    /// move_base_simple/goal in; plan out; serves ~make_plan
    Planner(RosNodeArgs),
    /// Coverage: the map from `map` in; the make_coverage_plan service
    /// (nav_msgs/GetPlan, goal ignored) and the latched coverage_plan
    /// (nav_msgs/Path) out, planned as `sweeper cover` plans
    Coverage(RosNodeArgs),
}

pub fn run(c: RosCommand) -> anyhow::Result<()> {
    match c {
        RosCommand::Slam(a) => {
            let args = a.parse(sweeper_ros::slam::NODE_NAME)?;
            let summary = sweeper_ros::slam::run(&args).with_context(|| args.name.clone())?;
            println!("ros slam: {summary}");
            Ok(())
        }
        RosCommand::Depth2scan(a) => {
            let args = a.parse(sweeper_ros::depth2scan::NODE_NAME)?;
            let summary = sweeper_ros::depth2scan::run(&args).with_context(|| args.name.clone())?;
            println!("ros depth2scan: {summary}");
            Ok(())
        }
        RosCommand::Planner(a) => {
            let args = a.parse(sweeper_ros::planner::NODE_NAME)?;
            let summary = sweeper_ros::planner::run(&args).with_context(|| args.name.clone())?;
            println!("ros planner: {summary}");
            Ok(())
        }
        RosCommand::Coverage(a) => {
            let args = a.parse(sweeper_ros::coverage::NODE_NAME)?;
            let summary = sweeper_ros::coverage::run(&args).with_context(|| args.name.clone())?;
            println!("ros coverage: {summary}");
            Ok(())
        }
    }
}
