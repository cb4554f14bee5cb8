//! ROS 1 bag files, format 2.0 (as `rosbag record` writes them), read and
//! written by sweeper itself.
//!
//! A bag is `#ROSBAG V2.0\n` then records: `u32` header length, header fields
//! (`u32` length, `name=value`), `u32` data length, data. Record kinds (`op`):
//! bag header (0x03), chunk (0x05: compressed records, `none`, `bz2` or
//! `lz4`), connection (0x07), message data (0x02), index data (0x04), chunk
//! info (0x06).
//!
//! The reader walks the records from the start and does not need the index,
//! so a bag whose recording was cut short (index missing) still reads up to
//! the last whole chunk; a record that runs past the end of the file is an
//! error naming its offset. It streams: one top-level record (a chunk, at
//! most) is in memory at a time, so a recording with the depth image stream
//! reads in a few megabytes; every length is checked against the bytes left
//! before anything is allocated, so it never panics or over-allocates on bad
//! input (it is fuzzed: `fuzz/`). The `rosbag` crate was considered; it
//! maps the file with `unsafe` and indexes slices with offsets read from the
//! file, which panics on truncated bags.
//!
//! The writer writes uncompressed chunks, the per-chunk index, the connection
//! and chunk-info records, as `rosbag` does; Debian's `rosbag` and PyPI
//! `rosbags` read its output.

use crate::msg::{MsgKind, Stamp};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom, Write};

const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
const OP_MSG: u8 = 0x02;
const OP_BAG_HEADER: u8 = 0x03;
const OP_INDEX: u8 = 0x04;
const OP_CHUNK: u8 = 0x05;
const OP_CHUNK_INFO: u8 = 0x06;
const OP_CONNECTION: u8 = 0x07;
/// `rosbag`'s default chunk size (768 KiB).
const CHUNK_THRESHOLD: usize = 768 * 1024;

/// Why a bag could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BagError {
    #[error("not a ROS 1 bag (format 2.0): the file does not start with `#ROSBAG V2.0`")]
    NotABag,
    #[error("truncated: the record at byte {at} needs {need} bytes, the file ends at {len}")]
    Truncated { at: usize, need: usize, len: usize },
    #[error("record at byte {at}: {message}")]
    Record { at: usize, message: String },
    #[error("chunk at byte {at}: {message}")]
    Chunk { at: usize, message: String },
    #[error("reading: {0}")]
    Io(String),
}

/// One connection: a topic and its message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub id: u32,
    pub topic: String,
    pub msg_type: String,
    pub md5sum: String,
    /// The header's `latching` field is `1`: the recorded publisher
    /// latched the topic, and `rosbag play` latches it too.
    pub latching: bool,
}

struct Record<'a> {
    at: usize,
    fields: Vec<(&'a [u8], &'a [u8])>,
    data: &'a [u8],
}

impl<'a> Record<'a> {
    fn field(&self, name: &str) -> Option<&'a [u8]> {
        self.fields
            .iter()
            .find(|(k, _)| *k == name.as_bytes())
            .map(|(_, v)| *v)
    }

    fn op(&self) -> Option<u8> {
        self.field("op").and_then(|v| v.first().copied())
    }

    fn err(&self, message: impl Into<String>) -> BagError {
        BagError::Record {
            at: self.at,
            message: message.into(),
        }
    }

    fn u32(&self, name: &str) -> Result<u32, BagError> {
        match self.field(name) {
            Some(v) if v.len() == 4 => Ok(u32::from_le_bytes([v[0], v[1], v[2], v[3]])),
            _ => Err(self.err(format!("field `{name}` missing or not 4 bytes"))),
        }
    }

    fn time(&self, name: &str) -> Result<Stamp, BagError> {
        match self.field(name) {
            Some(v) if v.len() == 8 => Ok(Stamp {
                sec: u32::from_le_bytes([v[0], v[1], v[2], v[3]]) as i64,
                nsec: u32::from_le_bytes([v[4], v[5], v[6], v[7]]),
            }),
            _ => Err(self.err(format!("field `{name}` missing or not 8 bytes"))),
        }
    }

    fn string(&self, name: &str) -> Result<String, BagError> {
        let v = self
            .field(name)
            .ok_or_else(|| self.err(format!("field `{name}` missing")))?;
        String::from_utf8(v.to_vec()).map_err(|_| self.err(format!("field `{name}` not UTF-8")))
    }
}

fn read_u32(buf: &[u8], at: usize) -> Result<u32, BagError> {
    match buf.get(at..at + 4) {
        Some(b) => Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        None => Err(BagError::Truncated {
            at,
            need: 4,
            len: buf.len(),
        }),
    }
}

/// Parses `name=value` fields.
/// `name=value` pairs of a record header.
type Fields<'a> = Vec<(&'a [u8], &'a [u8])>;

fn parse_fields(at: usize, mut h: &[u8]) -> Result<Fields<'_>, BagError> {
    let mut out = Vec::new();
    while !h.is_empty() {
        let n = read_u32(h, 0).map_err(|_| BagError::Record {
            at,
            message: "header field length cut off".into(),
        })? as usize;
        let f = h.get(4..4 + n).ok_or(BagError::Record {
            at,
            message: format!("header field of {n} bytes runs past the header"),
        })?;
        let eq = f.iter().position(|&b| b == b'=').ok_or(BagError::Record {
            at,
            message: "header field without `=`".into(),
        })?;
        out.push((&f[..eq], &f[eq + 1..]));
        h = &h[4 + n..];
    }
    Ok(out)
}

/// Reads the record at `pos` of `buf` (`base` = offset of `buf` in the file,
/// for messages); returns it and the position after it.
fn record(buf: &[u8], pos: usize, base: usize) -> Result<(Record<'_>, usize), BagError> {
    let at = base + pos;
    let trunc = |need: usize| BagError::Truncated {
        at,
        need,
        len: base + buf.len(),
    };
    let hlen = read_u32(buf, pos).map_err(|_| trunc(4))? as usize;
    let h_end = (pos + 4).checked_add(hlen).ok_or_else(|| trunc(hlen))?;
    let header = buf.get(pos + 4..h_end).ok_or_else(|| trunc(4 + hlen))?;
    let dlen = read_u32(buf, h_end).map_err(|_| trunc(8 + hlen))? as usize;
    let d_end = (h_end + 4).checked_add(dlen).ok_or_else(|| trunc(dlen))?;
    let data = buf
        .get(h_end + 4..d_end)
        .ok_or_else(|| trunc(8 + hlen + dlen))?;
    Ok((
        Record {
            at,
            fields: parse_fields(at, header)?,
            data,
        },
        d_end,
    ))
}

/// What a pass over a bag saw besides its messages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BagStats {
    pub chunks: usize,
    pub compressed_chunks: usize,
    /// The bag has no index (its recording was cut short); read all the same.
    pub unindexed: bool,
}

/// Fills `buf` from `src`; the number of bytes read (short only at the end).
fn fill(src: &mut impl Read, buf: &mut [u8]) -> Result<usize, BagError> {
    let mut n = 0;
    while n < buf.len() {
        match src.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(BagError::Io(e.to_string())),
        }
    }
    Ok(n)
}

/// Reads the top-level records of a bag one at a time, into buffers that
/// are reused, so memory is bounded by the largest record (a chunk).
struct RecordStream<R> {
    src: R,
    pos: usize,
    len: usize,
    header: Vec<u8>,
    data: Vec<u8>,
}

impl<R: Read> RecordStream<R> {
    /// A length field of the record at `at`, checked against the bytes left.
    fn length(&mut self, at: usize, need_before: usize) -> Result<usize, BagError> {
        let mut b = [0u8; 4];
        let got = fill(&mut self.src, &mut b)?;
        self.pos += got;
        let trunc = |need| BagError::Truncated {
            at,
            need,
            len: self.len,
        };
        if got < 4 {
            return Err(trunc(need_before + 4));
        }
        let n = u32::from_le_bytes(b) as usize;
        if n > self.len.saturating_sub(self.pos) {
            return Err(trunc(need_before + 4 + n));
        }
        Ok(n)
    }

    fn body(buf: &mut Vec<u8>, src: &mut R, pos: &mut usize, n: usize) -> Result<usize, BagError> {
        buf.clear();
        buf.resize(n, 0);
        let got = fill(src, buf)?;
        *pos += got;
        Ok(got)
    }

    /// The next record, or `None` at the end of the file.
    fn next(&mut self) -> Result<Option<Record<'_>>, BagError> {
        let at = self.pos;
        if at >= self.len {
            return Ok(None);
        }
        let trunc = |need, len| BagError::Truncated { at, need, len };
        let hlen = self.length(at, 0)?;
        if Self::body(&mut self.header, &mut self.src, &mut self.pos, hlen)? < hlen {
            return Err(trunc(4 + hlen, self.pos));
        }
        let dlen = self.length(at, 4 + hlen)?;
        if Self::body(&mut self.data, &mut self.src, &mut self.pos, dlen)? < dlen {
            return Err(trunc(8 + hlen + dlen, self.pos));
        }
        Ok(Some(Record {
            at,
            fields: parse_fields(at, &self.header)?,
            data: &self.data,
        }))
    }
}

/// Calls `on_connection` for each new connection and `on_message` for every
/// message (connection id, record time, serialized body), in file order,
/// reading `src` (`len` bytes long) front to back.
pub fn read_bag(
    src: impl Read,
    len: u64,
    mut on_connection: impl FnMut(&Connection) -> Result<(), BagError>,
    mut on_message: impl FnMut(u32, Stamp, &[u8]) -> Result<(), BagError>,
) -> Result<BagStats, BagError> {
    let mut records = RecordStream {
        src,
        pos: 0,
        len: usize::try_from(len).unwrap_or(usize::MAX),
        header: Vec::new(),
        data: Vec::new(),
    };
    let mut magic = [0u8; MAGIC.len()];
    if fill(&mut records.src, &mut magic)? < MAGIC.len() || magic[..] != *MAGIC {
        return Err(BagError::NotABag);
    }
    records.pos = MAGIC.len();
    let mut stats = BagStats::default();
    let mut seen = std::collections::HashSet::new();
    let mut chunk_buf = Vec::new();
    let mut index_pos = None;
    while let Some(rec) = records.next()? {
        match rec.op() {
            Some(OP_BAG_HEADER) => {
                if let Some(v) = rec.field("index_pos").filter(|v| v.len() == 8) {
                    let mut a = [0u8; 8];
                    a.copy_from_slice(v);
                    index_pos = Some(u64::from_le_bytes(a));
                }
            }
            Some(OP_CHUNK) => {
                stats.chunks += 1;
                let compression = rec.string("compression")?;
                let size = rec.u32("size")? as usize;
                let inner: &[u8] = match compression.as_str() {
                    "none" => rec.data,
                    "bz2" | "lz4" => {
                        stats.compressed_chunks += 1;
                        decompress(&compression, rec.data, size, &mut chunk_buf).map_err(
                            |message| BagError::Chunk {
                                at: rec.at,
                                message,
                            },
                        )?;
                        &chunk_buf
                    }
                    other => {
                        return Err(BagError::Chunk {
                            at: rec.at,
                            message: format!("unknown compression `{other}`"),
                        })
                    }
                };
                if inner.len() != size {
                    return Err(BagError::Chunk {
                        at: rec.at,
                        message: format!("holds {} bytes, its header says {size}", inner.len()),
                    });
                }
                let base = rec.at;
                let mut p = 0;
                while p < inner.len() {
                    let (r, n) = record(inner, p, base).map_err(|e| BagError::Chunk {
                        at: rec.at,
                        message: e.to_string(),
                    })?;
                    match r.op() {
                        Some(OP_CONNECTION) => {
                            let c = connection(&r)?;
                            if seen.insert(c.id) {
                                on_connection(&c)?;
                            }
                        }
                        Some(OP_MSG) => on_message(r.u32("conn")?, r.time("time")?, r.data)?,
                        _ => {}
                    }
                    p = n;
                }
            }
            Some(OP_CONNECTION) => {
                let c = connection(&rec)?;
                if seen.insert(c.id) {
                    on_connection(&c)?;
                }
            }
            Some(OP_MSG) => on_message(rec.u32("conn")?, rec.time("time")?, rec.data)?,
            Some(OP_INDEX) | Some(OP_CHUNK_INFO) => {}
            Some(op) => return Err(rec.err(format!("unknown record op {op:#04x}"))),
            None => return Err(rec.err("record without `op`")),
        }
    }
    stats.unindexed = matches!(index_pos, None | Some(0));
    Ok(stats)
}

fn connection(r: &Record<'_>) -> Result<Connection, BagError> {
    let id = r.u32("conn")?;
    let fields = parse_fields(r.at, r.data)?;
    let get = |name: &str| -> Result<String, BagError> {
        let v = fields
            .iter()
            .find(|(k, _)| *k == name.as_bytes())
            .map(|(_, v)| *v)
            .ok_or_else(|| r.err(format!("connection {id}: field `{name}` missing")))?;
        String::from_utf8(v.to_vec()).map_err(|_| r.err(format!("connection {id}: not UTF-8")))
    };
    Ok(Connection {
        id,
        topic: r.string("topic").or_else(|_| get("topic"))?,
        msg_type: get("type")?,
        md5sum: get("md5sum").unwrap_or_default(),
        latching: get("latching").is_ok_and(|v| v == "1"),
    })
}

fn decompress(kind: &str, data: &[u8], size: usize, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    // Never trust the stated size beyond a sane bound for one chunk.
    out.reserve(size.min(1 << 28));
    let limit = size as u64 + 1;
    let r = match kind {
        "bz2" => bzip2::read::BzDecoder::new(data)
            .take(limit)
            .read_to_end(out),
        _ => lz4_flex::frame::FrameDecoder::new(data)
            .take(limit)
            .read_to_end(out),
    };
    r.map(|_| ())
        .map_err(|e| format!("{kind} data is corrupt: {e}"))
}

/// A written chunk: position, first and last time, (connection, count).
type ChunkInfo = (u64, Stamp, Stamp, Vec<(u32, u32)>);

/// Writes a bag, message by message (messages in time order per topic).
pub struct BagWriter<W: Write + Seek> {
    out: W,
    pos: u64,
    conns: Vec<(Connection, String)>,
    by_topic: BTreeMap<String, u32>,
    chunk: Vec<u8>,
    chunk_start: Option<Stamp>,
    chunk_end: Stamp,
    /// Per connection in the current chunk: (time, offset in chunk).
    chunk_index: BTreeMap<u32, Vec<(Stamp, u32)>>,
    conns_in_chunk: std::collections::HashSet<u32>,
    chunk_infos: Vec<ChunkInfo>,
}

/// Whether the publishers of `c`'s topic latch it in ROS: tf2's static
/// broadcaster (`/tf_static`), map_server and slam_gmapping (maps).
fn is_latched(topic: &str, kind: MsgKind) -> bool {
    topic == "/tf_static" || kind == MsgKind::OccupancyGrid
}

fn put_field(h: &mut Vec<u8>, name: &str, value: &[u8]) {
    h.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
    h.extend_from_slice(name.as_bytes());
    h.push(b'=');
    h.extend_from_slice(value);
}

fn time_bytes(t: Stamp) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&(t.sec.clamp(0, u32::MAX as i64) as u32).to_le_bytes());
    b[4..].copy_from_slice(&t.nsec.to_le_bytes());
    b
}

fn put_record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

impl<W: Write + Seek> BagWriter<W> {
    pub fn new(mut out: W) -> std::io::Result<Self> {
        out.write_all(MAGIC)?;
        let header = bag_header(0, 0, 0);
        out.write_all(&header)?;
        Ok(BagWriter {
            out,
            pos: (MAGIC.len() + header.len()) as u64,
            conns: Vec::new(),
            by_topic: BTreeMap::new(),
            chunk: Vec::new(),
            chunk_start: None,
            chunk_end: Stamp::default(),
            chunk_index: BTreeMap::new(),
            conns_in_chunk: Default::default(),
            chunk_infos: Vec::new(),
        })
    }

    /// The connection for `topic` with message type `kind`, created on first use.
    pub fn connection(&mut self, topic: &str, kind: MsgKind) -> u32 {
        if let Some(&id) = self.by_topic.get(topic) {
            return id;
        }
        let id = self.conns.len() as u32;
        self.conns.push((
            Connection {
                id,
                topic: topic.to_string(),
                msg_type: kind.ros1_name().to_string(),
                md5sum: kind.ros1_md5().to_string(),
                latching: is_latched(topic, kind),
            },
            kind.ros1_definition(),
        ));
        self.by_topic.insert(topic.to_string(), id);
        id
    }

    /// The connection record; its `latching` field tells `rosbag play` to
    /// latch the topic, as `rosbag record` stores it for latched publishers.
    fn connection_record(&self, id: u32, out: &mut Vec<u8>) {
        let (c, def) = &self.conns[id as usize];
        let mut h = Vec::new();
        put_field(&mut h, "op", &[OP_CONNECTION]);
        put_field(&mut h, "conn", &id.to_le_bytes());
        put_field(&mut h, "topic", c.topic.as_bytes());
        let mut d = Vec::new();
        put_field(&mut d, "topic", c.topic.as_bytes());
        put_field(&mut d, "type", c.msg_type.as_bytes());
        put_field(&mut d, "md5sum", c.md5sum.as_bytes());
        put_field(&mut d, "message_definition", def.as_bytes());
        put_field(&mut d, "callerid", b"/sweeper");
        let latching: &[u8] = if c.latching { b"1" } else { b"0" };
        put_field(&mut d, "latching", latching);
        put_record(out, &h, &d);
    }

    /// Appends one serialized ROS 1 message on `topic`.
    pub fn write(
        &mut self,
        topic: &str,
        kind: MsgKind,
        time: Stamp,
        body: &[u8],
    ) -> std::io::Result<()> {
        let id = self.connection(topic, kind);
        if self.conns_in_chunk.insert(id) {
            let mut rec = Vec::new();
            self.connection_record(id, &mut rec);
            self.chunk.extend_from_slice(&rec);
        }
        let offset = self.chunk.len() as u32;
        let mut h = Vec::with_capacity(40);
        put_field(&mut h, "op", &[OP_MSG]);
        put_field(&mut h, "conn", &id.to_le_bytes());
        put_field(&mut h, "time", &time_bytes(time));
        put_record(&mut self.chunk, &h, body);
        self.chunk_index.entry(id).or_default().push((time, offset));
        self.chunk_start = Some(self.chunk_start.map_or(time, |s| s.min(time)));
        self.chunk_end = self.chunk_end.max(time);
        if self.chunk.len() >= CHUNK_THRESHOLD {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn flush_chunk(&mut self) -> std::io::Result<()> {
        let Some(start) = self.chunk_start else {
            return Ok(());
        };
        let chunk_pos = self.pos;
        let mut h = Vec::new();
        put_field(&mut h, "op", &[OP_CHUNK]);
        put_field(&mut h, "compression", b"none");
        put_field(&mut h, "size", &(self.chunk.len() as u32).to_le_bytes());
        let mut out = Vec::with_capacity(self.chunk.len() + 64);
        put_record(&mut out, &h, &self.chunk);
        let mut counts = Vec::new();
        for (&id, entries) in &self.chunk_index {
            let mut h = Vec::new();
            put_field(&mut h, "op", &[OP_INDEX]);
            put_field(&mut h, "ver", &1u32.to_le_bytes());
            put_field(&mut h, "conn", &id.to_le_bytes());
            put_field(&mut h, "count", &(entries.len() as u32).to_le_bytes());
            let mut d = Vec::with_capacity(entries.len() * 12);
            for (t, off) in entries {
                d.extend_from_slice(&time_bytes(*t));
                d.extend_from_slice(&off.to_le_bytes());
            }
            put_record(&mut out, &h, &d);
            counts.push((id, entries.len() as u32));
        }
        self.out.write_all(&out)?;
        self.pos += out.len() as u64;
        self.chunk_infos
            .push((chunk_pos, start, self.chunk_end, counts));
        self.chunk.clear();
        self.chunk_index.clear();
        self.conns_in_chunk.clear();
        self.chunk_start = None;
        self.chunk_end = Stamp::default();
        Ok(())
    }

    /// Writes the last chunk, the index section and the final bag header.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.flush_chunk()?;
        let index_pos = self.pos;
        let mut out = Vec::new();
        for id in 0..self.conns.len() as u32 {
            self.connection_record(id, &mut out);
        }
        for (pos, start, end, counts) in &self.chunk_infos {
            let mut h = Vec::new();
            put_field(&mut h, "op", &[OP_CHUNK_INFO]);
            put_field(&mut h, "ver", &1u32.to_le_bytes());
            put_field(&mut h, "chunk_pos", &pos.to_le_bytes());
            put_field(&mut h, "start_time", &time_bytes(*start));
            put_field(&mut h, "end_time", &time_bytes(*end));
            put_field(&mut h, "count", &(counts.len() as u32).to_le_bytes());
            let mut d = Vec::new();
            for (id, n) in counts {
                d.extend_from_slice(&id.to_le_bytes());
                d.extend_from_slice(&n.to_le_bytes());
            }
            put_record(&mut out, &h, &d);
        }
        self.out.write_all(&out)?;
        self.out.seek(SeekFrom::Start(MAGIC.len() as u64))?;
        self.out.write_all(&bag_header(
            index_pos,
            self.conns.len() as u32,
            self.chunk_infos.len() as u32,
        ))?;
        self.out.seek(SeekFrom::End(0))?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// The bag header record, padded to 4096 bytes as `rosbag` writes it.
fn bag_header(index_pos: u64, conns: u32, chunks: u32) -> Vec<u8> {
    let mut h = Vec::new();
    put_field(&mut h, "op", &[OP_BAG_HEADER]);
    put_field(&mut h, "index_pos", &index_pos.to_le_bytes());
    put_field(&mut h, "conn_count", &conns.to_le_bytes());
    put_field(&mut h, "chunk_count", &chunks.to_le_bytes());
    let pad = 4096 - 8 - h.len();
    let mut out = Vec::with_capacity(4096);
    put_record(&mut out, &h, &vec![b' '; pad]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn sample() -> Vec<u8> {
        let mut w = BagWriter::new(Cursor::new(Vec::new())).unwrap();
        for i in 0..3u32 {
            let t = Stamp {
                sec: 10 + i as i64,
                nsec: 5,
            };
            w.write("/scan", MsgKind::LaserScan, t, &[i as u8; 7])
                .unwrap();
            w.write("/odom", MsgKind::Odometry, t, &[9; 3]).unwrap();
        }
        w.finish().unwrap().into_inner()
    }

    type Messages = Vec<(u32, Stamp, Vec<u8>)>;

    fn collect(bytes: &[u8]) -> Result<(Vec<Connection>, Messages), BagError> {
        let mut conns = Vec::new();
        let mut msgs = Vec::new();
        read_bag(
            bytes,
            bytes.len() as u64,
            |c| {
                conns.push(c.clone());
                Ok(())
            },
            |id, t, d| {
                msgs.push((id, t, d.to_vec()));
                Ok(())
            },
        )?;
        Ok((conns, msgs))
    }

    #[test]
    fn written_bags_read_back() {
        let b = sample();
        assert!(b.len() > 4096);
        let (conns, msgs) = collect(&b).unwrap();
        assert_eq!(conns.len(), 2);
        assert_eq!(conns[0].topic, "/scan");
        assert_eq!(conns[1].msg_type, "nav_msgs/Odometry");
        assert_eq!(msgs.len(), 6);
        assert_eq!(msgs[2], (0, Stamp { sec: 11, nsec: 5 }, vec![1; 7]));
    }

    #[test]
    fn static_tf_and_maps_are_written_latched() {
        let mut w = BagWriter::new(Cursor::new(Vec::new())).unwrap();
        let t = Stamp { sec: 1, nsec: 0 };
        for (topic, kind) in [
            ("/tf_static", MsgKind::TfMessage),
            ("/tf", MsgKind::TfMessage),
            ("/scan", MsgKind::LaserScan),
            ("/map", MsgKind::OccupancyGrid),
        ] {
            w.write(topic, kind, t, &[0; 4]).unwrap();
        }
        let b = w.finish().unwrap().into_inner();
        let (conns, _) = collect(&b).unwrap();
        let latched: Vec<(&str, bool)> = conns
            .iter()
            .map(|c| (c.topic.as_str(), c.latching))
            .collect();
        assert_eq!(
            latched,
            vec![
                ("/tf_static", true),
                ("/tf", false),
                ("/scan", false),
                ("/map", true)
            ]
        );
    }

    #[test]
    fn truncation_anywhere_is_an_error_or_fewer_messages() {
        let b = sample();
        for cut in 0..b.len() {
            match collect(&b[..cut]) {
                Ok((_, m)) => assert!(m.len() <= 6),
                Err(e) => assert!(!e.to_string().is_empty()),
            }
        }
    }

    #[test]
    fn compressed_chunks_read() {
        // A chunk holding one connection and one message, lz4 and bz2.
        let mut inner = Vec::new();
        let mut w = BagWriter::new(Cursor::new(Vec::new())).unwrap();
        w.connection("/odom", MsgKind::Odometry);
        w.connection_record(0, &mut inner);
        let mut h = Vec::new();
        put_field(&mut h, "op", &[OP_MSG]);
        put_field(&mut h, "conn", &0u32.to_le_bytes());
        put_field(&mut h, "time", &time_bytes(Stamp { sec: 1, nsec: 2 }));
        put_record(&mut inner, &h, b"abc");
        for kind in ["lz4", "bz2"] {
            let packed = match kind {
                "lz4" => {
                    let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
                    e.write_all(&inner).unwrap();
                    e.finish().unwrap()
                }
                _ => {
                    let mut e =
                        bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::fast());
                    e.write_all(&inner).unwrap();
                    e.finish().unwrap()
                }
            };
            let mut bag = MAGIC.to_vec();
            bag.extend_from_slice(&bag_header(0, 1, 1));
            let mut h = Vec::new();
            put_field(&mut h, "op", &[OP_CHUNK]);
            put_field(&mut h, "compression", kind.as_bytes());
            put_field(&mut h, "size", &(inner.len() as u32).to_le_bytes());
            put_record(&mut bag, &h, &packed);
            let (c, m) = collect(&bag).unwrap();
            assert_eq!(c[0].topic, "/odom");
            assert_eq!(m, vec![(0, Stamp { sec: 1, nsec: 2 }, b"abc".to_vec())]);
            // Corrupt the compressed data: an error, not a panic.
            let n = bag.len();
            bag[n - 3] ^= 0x55;
            bag[n - 8] ^= 0x55;
            let _ = collect(&bag);
        }
    }
}
