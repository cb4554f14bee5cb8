//! `sweeper log`: inspect and convert robot recordings (CARMEN, ROS 1 bag,
//! MCAP, rosbag2 folder).

use std::path::PathBuf;

use sweeper_log::{ReadConfig, Topics};

/// Topic names of a ROS recording (TurtleBot defaults), shared by every
/// command that reads a log.
#[derive(clap::Args, Clone, Debug)]
pub struct TopicArgs {
    /// Laser scan topic (sensor_msgs/LaserScan)
    #[arg(long, default_value = "/scan")]
    pub scan_topic: String,
    /// Odometry topic (nav_msgs/Odometry); without it, odom → base_link on /tf
    #[arg(long, default_value = "/odom")]
    pub odom_topic: String,
    /// Depth image topic (sensor_msgs/Image, 16UC1 mm or 32FC1 m), used when
    /// the scan topic is absent
    #[arg(long, default_value = "/camera/depth/image_raw")]
    pub depth_topic: String,
    /// Camera info topic for the depth images (sensor_msgs/CameraInfo)
    #[arg(long, default_value = "/camera/depth/camera_info")]
    pub camera_info_topic: String,
}

impl TopicArgs {
    pub fn config(&self) -> ReadConfig {
        ReadConfig {
            topics: Topics {
                scan: self.scan_topic.clone(),
                odom: self.odom_topic.clone(),
                depth_image: self.depth_topic.clone(),
                camera_info: self.camera_info_topic.clone(),
                ..Topics::default()
            },
            ..ReadConfig::default()
        }
    }
}

#[derive(clap::Subcommand)]
pub enum LogCommand {
    /// Topics, types, message counts and time span of a recording
    Info {
        /// A .clf/.clf.gz, .bag, .mcap or rosbag2 folder
        file: PathBuf,
    },
    /// Convert scans and odometry between CARMEN (.clf), ROS 1 bag (.bag),
    /// MCAP (.mcap) and rosbag2 folders; the output kind follows its
    /// extension (none: a rosbag2 folder, as `ros2 bag record -o NAME`)
    Convert {
        input: PathBuf,
        output: PathBuf,
        #[command(flatten)]
        topics: TopicArgs,
    },
}

pub fn run(c: LogCommand) -> anyhow::Result<()> {
    match c {
        LogCommand::Info { file } => {
            let info = sweeper_log::info::log_info(&file)?;
            println!("path:      {}", file.display());
            print!("{info}");
            Ok(())
        }
        LogCommand::Convert {
            input,
            output,
            topics,
        } => {
            let summary = sweeper_log::info::convert(&input, &output, &topics.config())?;
            println!("{summary}; wrote {}", output.display());
            Ok(())
        }
    }
}
