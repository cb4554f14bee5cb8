//! What a recording holds (topics, types, counts, time span, as `rosbag info`
//! prints it), and conversion between the kinds sweeper reads and writes.

use crate::carmen::{write_carmen, LaserLine, ReadOptions, WriteOptions};
use crate::msg::Stamp;
use crate::read::{read_log, ReadConfig, ReadSummary};
use crate::recording::LogError;
use crate::source::{visit, Format, Topic, Visitor};
use crate::wire::Flavor;
use crate::write::RosWriter;
use std::path::Path;

/// One topic's line of `log info`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    pub topic: String,
    pub msg_type: String,
    pub count: usize,
}

/// A recording's contents.
#[derive(Debug, Clone, PartialEq)]
pub struct LogInfo {
    pub format: Format,
    pub topics: Vec<TopicInfo>,
    pub messages: usize,
    /// First and last record time, seconds.
    pub start_s: Option<f64>,
    pub end_s: Option<f64>,
}

impl std::fmt::Display for LogInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "format:    {}", self.format.name())?;
        if let (Some(a), Some(b)) = (self.start_s, self.end_s) {
            writeln!(f, "duration:  {:.3} s", b - a)?;
            writeln!(f, "start:     {a:.6}")?;
            writeln!(f, "end:       {b:.6}")?;
        }
        writeln!(f, "messages:  {}", self.messages)?;
        let w = self.topics.iter().map(|t| t.topic.len()).max().unwrap_or(0);
        for (i, t) in self.topics.iter().enumerate() {
            writeln!(
                f,
                "{:<10} {:<w$}  {:>8} msgs  : {}",
                if i == 0 { "topics:" } else { "" },
                t.topic,
                t.count,
                t.msg_type
            )?;
        }
        Ok(())
    }
}

struct Counter {
    info: LogInfo,
}

impl Visitor for Counter {
    fn topic(&mut self, _id: usize, t: &Topic) -> Result<(), LogError> {
        self.info.topics.push(TopicInfo {
            topic: t.name.clone(),
            msg_type: t.msg_type.clone(),
            count: 0,
        });
        Ok(())
    }

    fn message(&mut self, id: usize, time: Stamp, _: Flavor, _: &[u8]) -> Result<(), LogError> {
        if let Some(t) = self.info.topics.get_mut(id) {
            t.count += 1;
        }
        self.info.messages += 1;
        let s = time.secs();
        self.info.start_s = Some(self.info.start_s.map_or(s, |a| a.min(s)));
        self.info.end_s = Some(self.info.end_s.map_or(s, |b| b.max(s)));
        Ok(())
    }
}

/// Lists a recording's topics (a CARMEN log shows its laser and odometry
/// lines as two pseudo-topics).
pub fn log_info(path: &Path) -> Result<LogInfo, LogError> {
    let format = Format::detect(path)?;
    if format == Format::Carmen {
        let rec = crate::carmen::read_carmen_with(path, &ReadOptions::default())?;
        let scans = rec.scan_count();
        return Ok(LogInfo {
            format,
            topics: vec![
                TopicInfo {
                    topic: "laser".into(),
                    msg_type: "FLASER/ROBOTLASER1".into(),
                    count: scans,
                },
                TopicInfo {
                    topic: "odometry".into(),
                    msg_type: "ODOM".into(),
                    count: rec.frames.len() - scans,
                },
            ],
            messages: rec.frames.len(),
            start_s: rec.frames.first().map(|f| f.time_s),
            end_s: rec.frames.last().map(|f| f.time_s),
        });
    }
    let mut c = Counter {
        info: LogInfo {
            format,
            topics: Vec::new(),
            messages: 0,
            start_s: None,
            end_s: None,
        },
    };
    visit(path, format, &mut c)?;
    Ok(c.info)
}

/// The laser line that states a scan's geometry exactly: FLASER when the
/// CARMEN reader's FLASER convention gives the same beams, ROBOTLASER1 otherwise.
fn laser_line(rec: &crate::Recording, opts: &ReadOptions) -> LaserLine {
    let flaser_ok = rec.scans().all(|f| {
        let s = f.scan.as_ref().expect("scans() yields frames with scans");
        let probe = ReadOptions {
            range_max_m: s.range_max,
            ..opts.clone()
        };
        let n = s.ranges.len();
        let min = probe
            .flaser_angle_min_rad
            .unwrap_or(-probe.flaser_fov_rad / 2.0);
        let inc = if n == 180 {
            probe.flaser_fov_rad / 180.0
        } else if n > 1 {
            probe.flaser_fov_rad / (n - 1) as f64
        } else {
            0.0
        };
        s.angle_min == min && s.angle_increment == inc && s.range_max == opts.range_max_m
    });
    if flaser_ok {
        LaserLine::Flaser
    } else {
        LaserLine::RobotLaser1
    }
}

/// Converts between CARMEN, ROS 1 bag and MCAP (scans and odometry); the
/// output kind comes from its extension.
pub fn convert(input: &Path, output: &Path, cfg: &ReadConfig) -> Result<ReadSummary, LogError> {
    let (rec, summary) = read_log(input, cfg)?;
    match Format::from_output_path(output) {
        Some(Format::Carmen) => {
            let opts = WriteOptions {
                laser_line: laser_line(&rec, &cfg.carmen),
            };
            write_carmen(output, &rec, &opts)?;
        }
        Some(Format::Bag) | Some(Format::Mcap) | Some(Format::Rosbag2) => {
            let mut w = RosWriter::create(output)?;
            w.recording(&rec)?;
            w.finish()?;
        }
        _ => {
            return Err(LogError::invalid(
                output,
                "output kind unknown: name it .clf, .bag or .mcap, or give a folder name (no extension) for rosbag2",
            ))
        }
    }
    Ok(summary)
}
