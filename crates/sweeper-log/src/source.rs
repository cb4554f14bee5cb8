//! Which kind of recording a path is, and a walk over the raw messages of the
//! ROS containers (bag, MCAP, rosbag2 folder) with topics and types, shared
//! by the log reader ([`crate::read`]) and `log info` ([`crate::info`]).

use crate::bag::read_bag;
use crate::mcap_file::read_mcap;
use crate::msg::Stamp;
use crate::recording::LogError;
use crate::wire::Flavor;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The kinds of recording sweeper reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CARMEN text log, plain or gzip-compressed.
    Carmen,
    /// ROS 1 bag (format 2.0).
    Bag,
    /// MCAP file with ROS 2 (CDR) messages.
    Mcap,
    /// rosbag2 folder: `metadata.yaml` and its `.mcap` files.
    Rosbag2,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Carmen => "CARMEN log",
            Format::Bag => "ROS 1 bag",
            Format::Mcap => "MCAP (ROS 2)",
            Format::Rosbag2 => "rosbag2 folder",
        }
    }

    /// The format of an existing file or folder, from its first bytes (or,
    /// for a folder, its `metadata.yaml`).
    pub fn detect(path: &Path) -> Result<Format, LogError> {
        if path.is_dir() {
            return if path.join("metadata.yaml").is_file() {
                Ok(Format::Rosbag2)
            } else {
                Err(LogError::invalid(
                    path,
                    "a folder that is not a rosbag2 recording (no metadata.yaml)",
                ))
            };
        }
        let mut head = [0u8; 13];
        let n = {
            use std::io::Read;
            let mut f = std::fs::File::open(path).map_err(|e| LogError::io(path, e))?;
            let mut n = 0;
            while n < head.len() {
                match f.read(&mut head[n..]) {
                    Ok(0) => break,
                    Ok(k) => n += k,
                    Err(e) => return Err(LogError::io(path, e)),
                }
            }
            n
        };
        let head = &head[..n];
        Ok(if head.starts_with(b"#ROSBAG") {
            Format::Bag
        } else if head.starts_with(b"\x89MCAP") {
            Format::Mcap
        } else {
            Format::Carmen
        })
    }

    /// The format an output path asks for, by its extension (none: a
    /// rosbag2 folder).
    pub fn from_output_path(path: &Path) -> Option<Format> {
        let name = path.file_name()?.to_str()?.to_ascii_lowercase();
        if name.ends_with(".bag") {
            Some(Format::Bag)
        } else if name.ends_with(".mcap") {
            Some(Format::Mcap)
        } else if name.ends_with(".clf") || name.ends_with(".log") || name.ends_with(".clf.gz") {
            Some(Format::Carmen)
        } else if !name.contains('.') {
            // A name without extension is a folder, as `ros2 bag record -o`.
            Some(Format::Rosbag2)
        } else {
            None
        }
    }
}

/// A topic of a ROS container.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topic {
    pub name: String,
    pub msg_type: String,
}

/// Receives a container's topics and messages.
pub trait Visitor {
    /// A new topic (ids are dense, from 0, in order of first appearance).
    fn topic(&mut self, id: usize, topic: &Topic) -> Result<(), LogError>;
    /// A message: topic id, record (log) time, byte layout, serialized body.
    fn message(
        &mut self,
        id: usize,
        time: Stamp,
        flavor: Flavor,
        data: &[u8],
    ) -> Result<(), LogError>;
}

/// The `.mcap` files of a rosbag2 folder, in recording order.
pub fn rosbag2_files(dir: &Path) -> Result<Vec<PathBuf>, LogError> {
    let meta_path = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta_path).map_err(|e| LogError::io(&meta_path, e))?;
    #[derive(serde::Deserialize)]
    struct Info {
        storage_identifier: Option<String>,
        #[serde(default)]
        relative_file_paths: Vec<String>,
    }
    #[derive(serde::Deserialize)]
    struct Meta {
        rosbag2_bagfile_information: Info,
    }
    let meta: Meta = serde_saphyr::from_str(&text)
        .map_err(|e| LogError::invalid(&meta_path, format!("not rosbag2 metadata: {e}")))?;
    let info = meta.rosbag2_bagfile_information;
    if let Some(id) = info.storage_identifier.as_deref() {
        if id != "mcap" {
            return Err(LogError::invalid(
                &meta_path,
                format!("storage `{id}` is not read (only mcap; `ros2 bag convert` converts sqlite3 recordings)"),
            ));
        }
    }
    let mut files: Vec<PathBuf> = info
        .relative_file_paths
        .iter()
        .map(|f| dir.join(f))
        .collect();
    if files.is_empty() {
        let rd = std::fs::read_dir(dir).map_err(|e| LogError::io(dir, e))?;
        files = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
            .collect();
        files.sort();
    }
    if files.is_empty() {
        return Err(LogError::invalid(
            dir,
            "the rosbag2 folder holds no .mcap file",
        ));
    }
    Ok(files)
}

/// Walks the messages of a bag, an MCAP file or a rosbag2 folder.
pub fn visit(path: &Path, format: Format, v: &mut dyn Visitor) -> Result<(), LogError> {
    match format {
        Format::Carmen => Err(LogError::invalid(path, "a CARMEN log has no ROS topics")),
        Format::Bag => {
            let (file, len) = open(path)?;
            visit_bag(path, file, len, v)
        }
        Format::Mcap => {
            let (file, len) = open(path)?;
            visit_mcap(path, file, len, &mut HashMap::new(), v)
        }
        Format::Rosbag2 => {
            let mut ids = HashMap::new();
            for f in rosbag2_files(path)? {
                let (file, len) = open(&f)?;
                visit_mcap(&f, file, len, &mut ids, v)?;
            }
            Ok(())
        }
    }
}

/// A recording opened for one front-to-back pass, and its length. The
/// readers stream, so the file is never held whole in memory.
fn open(path: &Path) -> Result<(std::io::BufReader<std::fs::File>, u64), LogError> {
    let file = std::fs::File::open(path).map_err(|e| LogError::io(path, e))?;
    let len = file.metadata().map_err(|e| LogError::io(path, e))?.len();
    Ok((std::io::BufReader::with_capacity(1 << 16, file), len))
}

struct Walk<'v> {
    v: &'v mut dyn Visitor,
    /// Container channel/connection id -> (topic id, messages are ROS).
    by_chan: HashMap<u32, (usize, bool)>,
    failure: Option<LogError>,
}

impl Walk<'_> {
    fn topic(
        &mut self,
        by_topic: &mut HashMap<String, usize>,
        chan: u32,
        name: &str,
        msg_type: &str,
        ros: bool,
    ) -> bool {
        let n = by_topic.len();
        let id = *by_topic.entry(name.to_string()).or_insert(n);
        self.by_chan.insert(chan, (id, ros));
        if id == n {
            let t = Topic {
                name: name.to_string(),
                msg_type: msg_type.to_string(),
            };
            if let Err(e) = self.v.topic(id, &t) {
                self.failure = Some(e);
                return false;
            }
        }
        true
    }

    /// Ok(true) to go on; Ok(false) when the visitor failed; Err(()) for a
    /// message on an undeclared channel.
    fn message(&mut self, chan: u32, t: Stamp, flavor: Flavor, data: &[u8]) -> Result<bool, ()> {
        let Some(&(id, ros)) = self.by_chan.get(&chan) else {
            return Err(());
        };
        if !ros {
            // Not a ROS message (JSON, protobuf, ...): its topic shows in
            // `log info`; the reader never asks for it.
            return Ok(true);
        }
        if let Err(e) = self.v.message(id, t, flavor, data) {
            self.failure = Some(e);
            return Ok(false);
        }
        Ok(true)
    }
}

/// Walks a ROS 1 bag read from `src` (`len` bytes).
pub fn visit_bag(
    path: &Path,
    src: impl Read,
    len: u64,
    v: &mut dyn Visitor,
) -> Result<(), LogError> {
    use crate::bag::BagError;
    let mut by_topic = HashMap::new();
    let walk = std::cell::RefCell::new(Walk {
        v,
        by_chan: HashMap::new(),
        failure: None,
    });
    let stopped = || BagError::Record {
        at: 0,
        message: String::new(),
    };
    let r = read_bag(
        src,
        len,
        |c| {
            if walk
                .borrow_mut()
                .topic(&mut by_topic, c.id, &c.topic, &c.msg_type, true)
            {
                Ok(())
            } else {
                Err(stopped())
            }
        },
        |conn, t, data| match walk.borrow_mut().message(conn, t, Flavor::Ros1, data) {
            Ok(true) => Ok(()),
            Ok(false) => Err(stopped()),
            Err(()) => Err(BagError::Record {
                at: 0,
                message: format!(
                    "message on connection {conn}, which no connection record declares"
                ),
            }),
        },
    );
    if let Some(e) = walk.into_inner().failure {
        return Err(e);
    }
    r.map(|_| ())
        .map_err(|e| LogError::invalid(path, format!("ROS 1 bag: {e}")))
}

/// Walks an MCAP file read from `src` (`len` bytes); `by_topic` carries topic
/// ids across the files of a rosbag2 folder.
pub fn visit_mcap(
    path: &Path,
    src: impl Read,
    len: u64,
    by_topic: &mut HashMap<String, usize>,
    v: &mut dyn Visitor,
) -> Result<(), LogError> {
    use crate::mcap_file::McapFileError;
    let walk = std::cell::RefCell::new(Walk {
        v,
        by_chan: HashMap::new(),
        failure: None,
    });
    let stopped = || McapFileError::Mcap(String::new());
    let r = read_mcap(
        src,
        len,
        |c| {
            let ros = c.message_encoding == "cdr";
            if walk
                .borrow_mut()
                .topic(by_topic, c.id as u32, &c.topic, &c.msg_type, ros)
            {
                Ok(())
            } else {
                Err(stopped())
            }
        },
        |chan, t, data| match walk.borrow_mut().message(chan as u32, t, Flavor::Cdr, data) {
            Ok(true) | Err(()) => Ok(()),
            Ok(false) => Err(stopped()),
        },
    );
    if let Some(e) = walk.into_inner().failure {
        return Err(e);
    }
    r.map_err(|e| LogError::invalid(path, format!("MCAP: {e}")))
}
