//! The two byte layouts ROS messages travel in, behind one reader and one
//! writer so each message's field order is written down once (in [`crate::msg`]).
//!
//! - **ROS 1** (`rosbag`, TCPROS): little-endian, no padding, strings and
//!   variable arrays prefixed by a `u32` length, `time` as two `u32`.
//! - **ROS 2 CDR** (rosbag2, MCAP `cdr` encoding; OMG XCDR1 as Fast DDS and
//!   Cyclone DDS write it): a 4-byte encapsulation header (`00 01 00 00` little-
//!   endian, `00 00 00 00` big-endian), then every primitive aligned to its own
//!   size counted from the end of that header; strings carry their NUL and the
//!   length counts it.
//!
//! Every read is bounds-checked: a length that runs past the buffer is an error,
//! never an allocation of the claimed size.

/// Which layout a buffer uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavor {
    Ros1,
    Cdr,
}

/// Why a message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    #[error("message ends early: {what} needs {need} bytes at offset {at}, {len} in the message")]
    Truncated {
        what: &'static str,
        at: usize,
        need: usize,
        len: usize,
    },
    #[error("CDR encapsulation header {0:02x?} is not plain CDR (00 00 or 00 01)")]
    Encapsulation([u8; 2]),
    #[error("string at offset {at} is not UTF-8")]
    Utf8 { at: usize },
    #[error("{0}")]
    Invalid(String),
}

/// Reads primitives from one message buffer.
pub struct WireReader<'a> {
    buf: &'a [u8],
    pos: usize,
    origin: usize,
    flavor: Flavor,
    big_endian: bool,
}

impl<'a> WireReader<'a> {
    /// A reader over a ROS 1 message body.
    pub fn ros1(buf: &'a [u8]) -> Self {
        WireReader {
            buf,
            pos: 0,
            origin: 0,
            flavor: Flavor::Ros1,
            big_endian: false,
        }
    }

    /// A reader over a CDR message, checking its encapsulation header.
    pub fn cdr(buf: &'a [u8]) -> Result<Self, WireError> {
        if buf.len() < 4 {
            return Err(WireError::Truncated {
                what: "CDR header",
                at: 0,
                need: 4,
                len: buf.len(),
            });
        }
        let big_endian = match [buf[0], buf[1]] {
            [0, 1] => false,
            [0, 0] => true,
            other => return Err(WireError::Encapsulation(other)),
        };
        Ok(WireReader {
            buf,
            pos: 4,
            origin: 4,
            flavor: Flavor::Cdr,
            big_endian,
        })
    }

    pub fn flavor(&self) -> Flavor {
        self.flavor
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    fn align(&mut self, n: usize) {
        if self.flavor == Flavor::Cdr {
            let off = (self.pos - self.origin) % n;
            if off != 0 {
                self.pos = (self.pos + n - off).min(self.buf.len());
            }
        }
    }

    fn take(&mut self, what: &'static str, n: usize) -> Result<&'a [u8], WireError> {
        if self.remaining() < n {
            return Err(WireError::Truncated {
                what,
                at: self.pos,
                need: n,
                len: self.buf.len(),
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &'static str) -> Result<[u8; N], WireError> {
        self.align(N);
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(what, N)?);
        if self.big_endian {
            a.reverse();
        }
        Ok(a)
    }

    pub fn u8(&mut self) -> Result<u8, WireError> {
        Ok(self.take("u8", 1)?[0])
    }

    pub fn bool(&mut self) -> Result<bool, WireError> {
        Ok(self.u8()? != 0)
    }

    pub fn u32(&mut self) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.array("u32")?))
    }

    pub fn i32(&mut self) -> Result<i32, WireError> {
        Ok(i32::from_le_bytes(self.array("i32")?))
    }

    pub fn f32(&mut self) -> Result<f32, WireError> {
        Ok(f32::from_le_bytes(self.array("f32")?))
    }

    pub fn f64(&mut self) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.array("f64")?))
    }

    /// A sequence length, checked against the bytes left for `elem` bytes
    /// per element (so a corrupt length cannot ask for a huge allocation).
    pub fn seq_len(&mut self, elem: usize) -> Result<usize, WireError> {
        let n = self.u32()? as usize;
        let need = n.saturating_mul(elem.max(1));
        if need > self.remaining() {
            return Err(WireError::Truncated {
                what: "sequence",
                at: self.pos,
                need,
                len: self.buf.len(),
            });
        }
        Ok(n)
    }

    pub fn string(&mut self) -> Result<String, WireError> {
        let n = self.seq_len(1)?;
        let at = self.pos;
        let mut s = self.take("string", n)?;
        if self.flavor == Flavor::Cdr {
            // The length counts the terminating NUL.
            if let Some((&0, head)) = s.split_last() {
                s = head;
            }
        }
        std::str::from_utf8(s)
            .map(str::to_owned)
            .map_err(|_| WireError::Utf8 { at })
    }

    /// Raw bytes of a `uint8[]` / `int8[]` sequence.
    pub fn byte_seq(&mut self) -> Result<&'a [u8], WireError> {
        let n = self.seq_len(1)?;
        self.take("byte sequence", n)
    }

    pub fn f32_seq(&mut self) -> Result<Vec<f32>, WireError> {
        let n = self.seq_len(4)?;
        self.align(4);
        let bytes = self.take("float32 sequence", n * 4)?;
        let be = self.big_endian;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| {
                let a = [c[0], c[1], c[2], c[3]];
                if be {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }
            })
            .collect())
    }

    pub fn f64_seq(&mut self) -> Result<Vec<f64>, WireError> {
        let n = self.seq_len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }

    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], WireError> {
        let mut a = [0.0; N];
        for v in &mut a {
            *v = self.f64()?;
        }
        Ok(a)
    }
}

/// Writes primitives into one message buffer (little-endian).
pub struct WireWriter {
    buf: Vec<u8>,
    origin: usize,
    flavor: Flavor,
}

impl WireWriter {
    pub fn ros1() -> Self {
        WireWriter {
            buf: Vec::new(),
            origin: 0,
            flavor: Flavor::Ros1,
        }
    }

    /// A CDR little-endian message (the encapsulation rosbag2 writes).
    pub fn cdr() -> Self {
        WireWriter {
            buf: vec![0, 1, 0, 0],
            origin: 4,
            flavor: Flavor::Cdr,
        }
    }

    pub fn flavor(&self) -> Flavor {
        self.flavor
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    fn align(&mut self, n: usize) {
        if self.flavor == Flavor::Cdr {
            while (self.buf.len() - self.origin) % n != 0 {
                self.buf.push(0);
            }
        }
    }

    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f32(&mut self, v: f32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    pub fn string(&mut self, s: &str) {
        if self.flavor == Flavor::Cdr {
            self.len(s.len() + 1);
            self.buf.extend_from_slice(s.as_bytes());
            self.buf.push(0);
        } else {
            self.len(s.len());
            self.buf.extend_from_slice(s.as_bytes());
        }
    }

    pub fn byte_seq(&mut self, b: &[u8]) {
        self.len(b.len());
        self.buf.extend_from_slice(b);
    }

    pub fn f32_seq(&mut self, v: &[f32]) {
        self.len(v.len());
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    pub fn f64_seq(&mut self, v: &[f64]) {
        self.len(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    pub fn f64_array(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }

    /// A sequence of structs: the count, then `each` for every item.
    pub fn seq<T>(&mut self, items: &[T], mut each: impl FnMut(&mut Self, &T)) {
        self.len(items.len());
        for it in items {
            each(self, it);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_the_end_of_the_header() {
        let mut w = WireWriter::cdr();
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.f32_seq(&[2.0]);
        let b = w.into_bytes();
        // header 4, u8 at 4, pad to 8 after origin -> f64 at 12.
        assert_eq!(&b[..5], &[0, 1, 0, 0, 7]);
        assert_eq!(&b[12..20], &1.5f64.to_le_bytes());
        assert_eq!(&b[20..27], &[3, 0, 0, 0, b'a', b'b', 0]);
        let mut r = WireReader::cdr(&b).unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap(), 1.5);
        assert_eq!(r.string().unwrap(), "ab");
        assert_eq!(r.f32_seq().unwrap(), vec![2.0]);
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn ros1_has_no_padding_and_no_nul() {
        let mut w = WireWriter::ros1();
        w.u8(1);
        w.f64(2.0);
        w.string("xy");
        let b = w.into_bytes();
        assert_eq!(b.len(), 1 + 8 + 4 + 2);
        let mut r = WireReader::ros1(&b);
        assert_eq!(r.u8().unwrap(), 1);
        assert_eq!(r.f64().unwrap(), 2.0);
        assert_eq!(r.string().unwrap(), "xy");
    }

    #[test]
    fn huge_lengths_are_errors_not_allocations() {
        let b = [0xff, 0xff, 0xff, 0x7f, 1, 2];
        let mut r = WireReader::ros1(&b);
        assert!(matches!(r.f32_seq(), Err(WireError::Truncated { .. })));
        let mut r = WireReader::ros1(&b[..2]);
        assert!(r.u32().is_err());
        assert!(WireReader::cdr(&[0, 9, 0, 0]).is_err());
    }
}
