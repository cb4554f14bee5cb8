//! MCAP files (the `mcap` crate) holding ROS 2 messages: CDR message encoding
//! and `ros2msg` schemas, the way rosbag2's MCAP storage plugin writes them and
//! Foxglove reads them with no configuration.
//!
//! Reading validates chunk CRCs; the file must end with the MCAP magic (a
//! truncated recording is an error). Only uncompressed chunks are read and
//! written (the crate is built without its zstd/lz4 features to keep CI's
//! cold build short); a compressed file is reported as such.

use crate::msg::{MsgKind, Stamp};
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};

/// Why an MCAP file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum McapFileError {
    #[error("{0}")]
    Mcap(String),
    #[error("chunk compressed with `{0}`, which this build of sweeper does not read (re-record uncompressed, or `mcap convert --compression none`)")]
    Compressed(String),
}

fn mcap_err(e: mcap::McapError) -> McapFileError {
    match e {
        mcap::McapError::UnsupportedCompression(c) => McapFileError::Compressed(c),
        mcap::McapError::BadChunkCrc { saved, calculated } => McapFileError::Mcap(format!(
            "chunk CRC mismatch (stored {saved:08x}, computed {calculated:08x}): the file is corrupt"
        )),
        e => McapFileError::Mcap(e.to_string()),
    }
}

/// A channel as the reader sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct McapChannel {
    pub id: u16,
    pub topic: String,
    /// Schema name (`sensor_msgs/msg/LaserScan`), empty without a schema.
    pub msg_type: String,
    pub message_encoding: String,
}

/// Calls `on_channel` once per channel (before its first message) and
/// `on_message` for every message (channel id, log time, data), in file order.
pub fn read_mcap(
    bytes: &[u8],
    mut on_channel: impl FnMut(&McapChannel) -> Result<(), McapFileError>,
    mut on_message: impl FnMut(u16, Stamp, &[u8]) -> Result<(), McapFileError>,
) -> Result<(), McapFileError> {
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::ValidateChunkCrcs.into())
            .map_err(mcap_err)?;
    let mut seen: HashMap<u16, ()> = HashMap::new();
    for m in stream {
        let m = m.map_err(mcap_err)?;
        let ch = &m.channel;
        if seen.insert(ch.id, ()).is_none() {
            on_channel(&McapChannel {
                id: ch.id,
                topic: ch.topic.clone(),
                msg_type: ch
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                message_encoding: ch.message_encoding.clone(),
            })?;
        }
        on_message(ch.id, Stamp::from_nanos(m.log_time), &m.data)?;
    }
    Ok(())
}

/// Writes ROS 2 messages (already CDR-encoded) to an MCAP file.
pub struct McapWriter<W: Write + Seek> {
    inner: mcap::Writer<W>,
    channels: HashMap<String, u16>,
    schemas: HashMap<MsgKind, u16>,
    sequence: u32,
}

impl<W: Write + Seek> McapWriter<W> {
    pub fn new(out: W) -> Result<Self, McapFileError> {
        let inner = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library(concat!("sweeper ", env!("CARGO_PKG_VERSION")))
            .create(out)
            .map_err(mcap_err)?;
        Ok(McapWriter {
            inner,
            channels: HashMap::new(),
            schemas: HashMap::new(),
            sequence: 0,
        })
    }

    fn channel(&mut self, topic: &str, kind: MsgKind) -> Result<u16, McapFileError> {
        if let Some(&id) = self.channels.get(topic) {
            return Ok(id);
        }
        let schema = match self.schemas.get(&kind) {
            Some(&s) => s,
            None => {
                let s = self
                    .inner
                    .add_schema(kind.ros2_name(), "ros2msg", kind.ros2_schema().as_bytes())
                    .map_err(mcap_err)?;
                self.schemas.insert(kind, s);
                s
            }
        };
        // rosbag2 records the QoS of each topic; /tf_static is latched
        // (transient local), as ros2 bag play needs to republish it.
        let mut meta = BTreeMap::new();
        let durability = if topic == "/tf_static" || topic == "/map" {
            "transient_local"
        } else {
            "volatile"
        };
        meta.insert(
            "offered_qos_profiles".to_string(),
            format!(
                "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {}\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n",
                if durability == "transient_local" { 1 } else { 2 }
            ),
        );
        let id = self
            .inner
            .add_channel(schema, topic, "cdr", &meta)
            .map_err(mcap_err)?;
        self.channels.insert(topic.to_string(), id);
        Ok(id)
    }

    /// Appends one CDR message on `topic`, logged (and published) at `time`.
    pub fn write(
        &mut self,
        topic: &str,
        kind: MsgKind,
        time: Stamp,
        cdr: &[u8],
    ) -> Result<(), McapFileError> {
        let channel_id = self.channel(topic, kind)?;
        self.sequence = self.sequence.wrapping_add(1);
        let ns = time.nanos();
        self.inner
            .write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id,
                    sequence: self.sequence,
                    log_time: ns,
                    publish_time: ns,
                },
                cdr,
            )
            .map_err(mcap_err)
    }

    /// Writes the summary and footer.
    pub fn finish(mut self) -> Result<W, McapFileError> {
        self.inner.finish().map_err(mcap_err)?;
        Ok(self.inner.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn written_files_read_back_and_damage_is_an_error() {
        let mut w = McapWriter::new(Cursor::new(Vec::new())).unwrap();
        for i in 0..4u64 {
            w.write(
                "/odom",
                MsgKind::Odometry,
                Stamp::from_nanos(i * 10),
                &[0, 1, 0, 0, i as u8],
            )
            .unwrap();
        }
        let bytes = w.finish().unwrap().into_inner();
        let mut chans = Vec::new();
        let mut n = 0;
        read_mcap(
            &bytes,
            |c| {
                chans.push(c.clone());
                Ok(())
            },
            |_, t, d| {
                assert_eq!(t.nanos(), d[4] as u64 * 10);
                n += 1;
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(n, 4);
        assert_eq!(chans[0].msg_type, "nav_msgs/msg/Odometry");
        assert_eq!(chans[0].message_encoding, "cdr");
        for cut in [10, bytes.len() / 2, bytes.len() - 3] {
            assert!(read_mcap(&bytes[..cut], |_| Ok(()), |_, _, _| Ok(())).is_err());
        }
    }
}
