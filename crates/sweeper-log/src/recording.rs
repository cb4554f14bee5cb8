//! The recording type every reader produces.

use std::path::PathBuf;
use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

/// One time-stamped observation of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time stamp in seconds (as recorded: absolute or relative to log start).
    pub time_s: f64,
    /// Odometry pose of the robot base (odometry frame).
    pub odom: Pose2,
    /// Laser scan taken at this time, if the frame carries one.
    pub scan: Option<LaserScan>,
    /// Pose of the laser in the robot base frame.
    pub laser_offset: Pose2,
    /// Ground-truth (or corrected) pose of the robot base, where known.
    pub true_pose: Option<Pose2>,
    /// 1-based line (or message) number in the source, for messages.
    pub source_line: usize,
}

/// A problem in one line that the reader recovered from.
#[derive(Debug, Clone, PartialEq)]
pub struct LogWarning {
    pub line: usize,
    pub message: String,
}

impl std::fmt::Display for LogWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// A whole recording: parameters, frames in time order, and what the reader
/// had to skip or repair.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// `PARAM name value` pairs, in file order.
    pub params: Vec<(String, String)>,
    /// Frames in non-decreasing time order.
    pub frames: Vec<Frame>,
    /// Recoverable problems, with line numbers.
    pub warnings: Vec<LogWarning>,
    /// Lines of message types this reader does not use (skipped, counted).
    pub skipped_lines: usize,
}

impl Recording {
    /// The value of a `PARAM`, if present.
    pub fn param(&self, name: &str) -> Option<&str> {
        self.params
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    /// Frames that carry a scan.
    pub fn scans(&self) -> impl Iterator<Item = &Frame> + '_ {
        self.frames.iter().filter(|f| f.scan.is_some())
    }

    /// Number of frames that carry a scan.
    pub fn scan_count(&self) -> usize {
        self.scans().count()
    }
}

/// Why a recording could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: line {line}: {message}")]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: the log holds no usable frames")]
    Empty { path: PathBuf },
    /// A recording that is damaged, of an unknown kind, or lacks what was asked
    /// for (the message says which, and lists what the file holds).
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

impl LogError {
    pub(crate) fn invalid(path: &std::path::Path, message: impl std::fmt::Display) -> LogError {
        LogError::Invalid {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> LogError {
        LogError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
