//! MCAP files (the `mcap` crate) holding ROS 2 messages: CDR message encoding
//! and `ros2msg` schemas, the way rosbag2's MCAP storage plugin writes them and
//! Foxglove reads them with no configuration.
//!
//! Reading streams: records come from any `Read` one at a time, and a chunk
//! is held (and decompressed) only while its messages are handed on, so
//! memory is bounded by the largest chunk, not the file — a recording with
//! the depth image stream reads in a few megabytes. Chunks may be
//! uncompressed or compressed with `zstd` or `lz4` (rosbag2's MCAP storage
//! plugin and the `mcap` CLI write both); they are decoded with the pure-Rust
//! `ruzstd` and `lz4_flex` crates, and each chunk's CRC is checked. The file
//! must end with the MCAP magic (a truncated recording is an error). The
//! writer writes uncompressed chunks.

use crate::msg::{MsgKind, Stamp};
use mcap::records::{ChunkHeader, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{BTreeMap, HashMap};
use std::io::{Read, Seek, Write};

/// Why an MCAP file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum McapFileError {
    #[error("{0}")]
    Mcap(String),
    #[error("chunk compressed with `{0}`, which sweeper does not read (zstd, lz4 or none are read; `mcap convert --compression none` rewrites it)")]
    Compressed(String),
    #[error("reading: {0}")]
    Io(#[from] std::io::Error),
}

fn mcap_err(e: mcap::McapError) -> McapFileError {
    match e {
        mcap::McapError::UnsupportedCompression(c) => McapFileError::Compressed(c),
        mcap::McapError::BadChunkCrc { saved, calculated } => bad_crc(saved, calculated),
        mcap::McapError::UnexpectedEof => McapFileError::Mcap(
            "truncated: the file ends inside a record, before the end magic".into(),
        ),
        e => McapFileError::Mcap(e.to_string()),
    }
}

fn bad_crc(saved: u32, calculated: u32) -> McapFileError {
    McapFileError::Mcap(format!(
        "chunk CRC mismatch (stored {saved:08x}, computed {calculated:08x}): the file is corrupt"
    ))
}

/// A chunk claiming to decompress to more than this is refused (rosbag2
/// writes 768 KiB chunks, the `mcap` CLI 4 MiB; one message larger than the
/// chunk size gets a chunk of its own).
const MAX_CHUNK_BYTES: u64 = 1 << 30;

/// A channel as the reader sees it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct McapChannel {
    pub id: u16,
    pub topic: String,
    /// Schema name (`sensor_msgs/msg/LaserScan`), empty without a schema.
    pub msg_type: String,
    pub message_encoding: String,
}

/// Most bytes one compressed byte can become: lz4 about 255 (a match is at
/// most 255 bytes per length byte), zstd 32 768 (a 3-byte RLE block header
/// and one byte make a 128 KiB block).
fn max_ratio(kind: &str) -> usize {
    if kind == "lz4" {
        256
    } else {
        32_768
    }
}

/// What to reserve before decompressing a chunk that claims `claimed`
/// bytes from `compressed` bytes of `kind`: the claim, but never more than
/// the compressed data could become, so a corrupt size field costs no more
/// memory than the data itself can produce (found by fuzzing: 856 bytes
/// claiming 1 GB). The buffer still grows to what the data really holds,
/// up to the claim.
fn first_reserve(claimed: usize, compressed: usize, kind: &str) -> usize {
    claimed.min(compressed.saturating_mul(max_ratio(kind)))
}

/// The uncompressed records of a chunk, in `buf` unless stored uncompressed.
fn chunk_content<'a>(
    h: &ChunkHeader,
    data: &'a [u8],
    buf: &'a mut Vec<u8>,
) -> Result<&'a [u8], McapFileError> {
    if h.uncompressed_size > MAX_CHUNK_BYTES {
        return Err(McapFileError::Mcap(format!(
            "a chunk claims {} bytes uncompressed (more than {MAX_CHUNK_BYTES} is refused)",
            h.uncompressed_size
        )));
    }
    let size = h.uncompressed_size as usize;
    let content: &[u8] = match h.compression.as_str() {
        "" => data,
        kind @ ("zstd" | "lz4") => {
            buf.clear();
            buf.reserve(first_reserve(size, data.len(), kind));
            let limit = size as u64 + 1;
            let r = if kind == "zstd" {
                ruzstd::decoding::StreamingDecoder::new(data)
                    .map_err(|e| McapFileError::Mcap(format!("zstd chunk is corrupt: {e}")))?
                    .take(limit)
                    .read_to_end(buf)
            } else {
                lz4_flex::frame::FrameDecoder::new(data)
                    .take(limit)
                    .read_to_end(buf)
            };
            r.map_err(|e| McapFileError::Mcap(format!("{kind} chunk is corrupt: {e}")))?;
            buf
        }
        other => return Err(McapFileError::Compressed(other.to_string())),
    };
    if content.len() != size {
        return Err(McapFileError::Mcap(format!(
            "a chunk holds {} bytes uncompressed, its header says {size}",
            content.len()
        )));
    }
    if h.uncompressed_crc != 0 {
        let crc = crc32fast::hash(content);
        if crc != h.uncompressed_crc {
            return Err(bad_crc(h.uncompressed_crc, crc));
        }
    }
    Ok(content)
}

/// Whether every length-prefixed string of a record sweeper parses fits in
/// its body. The `mcap` crate's parser reserves a string's stated length
/// before it reads it, so a corrupt length would otherwise allocate up to
/// 4 GiB (found by fuzzing, `fuzz/`). Records sweeper does not use are
/// never parsed.
fn strings_fit(op: u8, body: &[u8]) -> bool {
    let u32_at = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(body.get(at..at.checked_add(4)?)?.try_into().ok()?) as usize)
    };
    let string = |at: usize| -> Option<usize> {
        let end = at.checked_add(4)?.checked_add(u32_at(at)?)?;
        (end <= body.len()).then_some(end)
    };
    let channel = || -> Option<()> {
        let at = string(string(4)?)?;
        let end = (at + 4).checked_add(u32_at(at)?)?;
        let mut p = at + 4;
        while p < end.min(body.len()) {
            p = string(string(p)?)?;
        }
        Some(())
    };
    use mcap::records::op;
    match op {
        op::SCHEMA => string(2).and_then(string).is_some(),
        op::CHANNEL => channel().is_some(),
        op::CHUNK => string(28).is_some(),
        _ => true,
    }
}

/// The records of a chunk's content (no magic): (opcode, body).
fn chunk_records(
    mut content: &[u8],
    mut f: impl FnMut(u8, &[u8]) -> Result<(), McapFileError>,
) -> Result<(), McapFileError> {
    let bad = || McapFileError::Mcap("a record inside a chunk runs past the chunk's end".into());
    while !content.is_empty() {
        let head = content.get(..9).ok_or_else(bad)?;
        let len = u64::from_le_bytes(head[1..9].try_into().map_err(|_| bad())?);
        let end = usize::try_from(len)
            .ok()
            .and_then(|n| n.checked_add(9))
            .ok_or_else(bad)?;
        let body = content.get(9..end).ok_or_else(bad)?;
        f(head[0], body)?;
        content = &content[end..];
    }
    Ok(())
}

/// Parses a record sweeper reads (schema, channel, message, chunk); None for
/// the others, which are skipped unparsed.
fn parse(op: u8, body: &[u8]) -> Result<Option<Record<'_>>, McapFileError> {
    use mcap::records::op;
    if !matches!(op, op::SCHEMA | op::CHANNEL | op::MESSAGE | op::CHUNK) {
        return Ok(None);
    }
    if !strings_fit(op, body) {
        return Err(McapFileError::Mcap(format!(
            "record (opcode {op:#04x}) has a string longer than the record"
        )));
    }
    mcap::parse_record(op, body).map(Some).map_err(mcap_err)
}

/// The callbacks of [`read_mcap`], as [`Channels::record`] takes them.
type OnChannel<'a> = &'a mut dyn FnMut(&McapChannel) -> Result<(), McapFileError>;
type OnMessage<'a> = &'a mut dyn FnMut(u16, Stamp, &[u8]) -> Result<(), McapFileError>;

/// Schemas and channels seen so far, and the channels already announced.
#[derive(Default)]
struct Channels {
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, mcap::records::Channel>,
    announced: HashMap<u16, ()>,
}

impl Channels {
    /// One record of the data section (or of a chunk).
    fn record(
        &mut self,
        rec: Record<'_>,
        on_channel: OnChannel<'_>,
        on_message: OnMessage<'_>,
    ) -> Result<(), McapFileError> {
        match rec {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                self.channels.insert(c.id, c);
            }
            Record::Message { header, data } => {
                let id = header.channel_id;
                if self.announced.insert(id, ()).is_none() {
                    let c = self.channels.get(&id).ok_or_else(|| {
                        McapFileError::Mcap(format!(
                            "message on channel {id}, which no channel record declares"
                        ))
                    })?;
                    on_channel(&McapChannel {
                        id,
                        topic: c.topic.clone(),
                        msg_type: self.schemas.get(&c.schema_id).cloned().unwrap_or_default(),
                        message_encoding: c.message_encoding.clone(),
                    })?;
                }
                on_message(id, Stamp::from_nanos(header.log_time), &data)?;
            }
            _ => {}
        }
        Ok(())
    }
}

/// Calls `on_channel` once per channel (before its first message) and
/// `on_message` for every message (channel id, log time, data), in file
/// order, reading `src` (`len` bytes long) front to back.
pub fn read_mcap(
    mut src: impl Read,
    len: u64,
    mut on_channel: impl FnMut(&McapChannel) -> Result<(), McapFileError>,
    mut on_message: impl FnMut(u16, Stamp, &[u8]) -> Result<(), McapFileError>,
) -> Result<(), McapFileError> {
    // No record is longer than the file: a corrupt length is refused before
    // anything is allocated for it.
    let limit = usize::try_from(len).unwrap_or(usize::MAX);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(limit),
    );
    let mut chans = Channels::default();
    let mut chunk_buf = Vec::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(mcap_err)? {
            LinearReadEvent::ReadRequest(need) => {
                // Read what arrives, at most 1 MiB at a time, so a record's
                // claimed length is never allocated ahead of its bytes.
                let buf = reader.insert(need.min(1 << 20));
                let n = loop {
                    match src.read(buf) {
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                        r => break r?,
                    }
                };
                reader.notify_read(n);
            }
            LinearReadEvent::Record { data, opcode } => match parse(opcode, data)? {
                Some(Record::Chunk { header, data }) => {
                    let content = chunk_content(&header, &data, &mut chunk_buf)?;
                    chunk_records(content, |op, body| match parse(op, body)? {
                        Some(Record::Chunk { .. }) => {
                            Err(McapFileError::Mcap("a chunk inside a chunk".into()))
                        }
                        Some(rec) => chans.record(rec, &mut on_channel, &mut on_message),
                        None => Ok(()),
                    })?;
                }
                Some(rec) => chans.record(rec, &mut on_channel, &mut on_message)?,
                None => {}
            },
        }
    }
    Ok(())
}

/// The QoS rosbag2 records for a topic (its `offered_qos_profiles` YAML):
/// reliable, keep-all; `/tf_static` and `/map` latched (transient local), as
/// `ros2 bag play` needs to republish them, the rest volatile.
pub(crate) fn offered_qos(topic: &str) -> String {
    let durability = if topic == "/tf_static" || topic == "/map" {
        1
    } else {
        2
    };
    format!(
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: {durability}\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n"
    )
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
        let mut meta = BTreeMap::new();
        meta.insert("offered_qos_profiles".to_string(), offered_qos(topic));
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
    fn a_chunks_claimed_size_reserves_no_more_than_its_data_can_become() {
        // The fuzz input: 856 bytes of zstd claiming 1 056 966 134 bytes.
        assert_eq!(first_reserve(1_056_966_134, 700, "zstd"), 700 * 32_768);
        assert_eq!(first_reserve(1_056_966_134, 700, "lz4"), 700 * 256);
        // A real chunk (rosbag2's 768 KiB, compressed 4:1) reserves its claim.
        assert_eq!(first_reserve(786_432, 196_608, "zstd"), 786_432);
        assert_eq!(first_reserve(786_432, 196_608, "lz4"), 786_432);
    }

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
            &bytes[..],
            bytes.len() as u64,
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
            let b = &bytes[..cut];
            assert!(read_mcap(b, cut as u64, |_| Ok(()), |_, _, _| Ok(())).is_err());
        }
    }
}
