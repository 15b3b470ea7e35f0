//! OMG CDR, as ROS 2 (rmw over DDS) serializes messages: a 4-byte
//! encapsulation header, then the fields in order, each primitive aligned to
//! its size relative to the end of the header (XCDR1: 8-byte values on 8;
//! XCDR2 "plain" encapsulation: at most 4). Strings are a `u32` length that
//! counts the terminating NUL, the bytes and the NUL; sequences a `u32`
//! count then the elements; fixed arrays the elements only.
//!
//! Written here rather than taken from a crate (ARCHITECTURE.md): the
//! serde-based CDR crates decode `uint8[]` image and point-cloud payloads
//! element by element into a fresh `Vec`, where this reader hands out the
//! payload as a borrowed slice of the MCAP chunk (zero copies), and the
//! writer must emit exactly the layout the official `mcap-ros2-support`
//! decoder expects, which the tests check.

use thiserror::Error;

/// A CDR payload that cannot be decoded.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("CDR at byte {offset}: {what}")]
pub struct CdrError {
    /// Byte offset into the payload (after the 4-byte header).
    pub offset: usize,
    /// What was wrong.
    pub what: String,
}

/// Reads one CDR-encoded message.
#[derive(Debug, Clone)]
pub struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
    little_endian: bool,
    max_align: usize,
}

impl<'a> CdrReader<'a> {
    /// A reader over a whole message: the encapsulation header is checked.
    ///
    /// # Errors
    /// A payload shorter than its header or with an encapsulation other than
    /// plain CDR / XCDR2 (big or little endian).
    pub fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        if data.len() < 4 {
            return Err(CdrError {
                offset: 0,
                what: format!(
                    "payload of {} bytes is shorter than the 4-byte encapsulation header",
                    data.len()
                ),
            });
        }
        let (little_endian, max_align) = match (data[0], data[1]) {
            (0, 0) => (false, 8),
            (0, 1) => (true, 8),
            (0, 6) | (0, 0x0a) => (false, 4),
            (0, 7) | (0, 0x0b) => (true, 4),
            (a, b) => {
                return Err(CdrError {
                    offset: 0,
                    what: format!(
                        "encapsulation 0x{a:02x}{b:02x} is not plain CDR (0x0000/0x0001) or \
                         XCDR2 (0x0006/0x0007); parameter lists are not supported"
                    ),
                });
            }
        };
        Ok(CdrReader {
            body: &data[4..],
            pos: 0,
            little_endian,
            max_align,
        })
    }

    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.body.len() - self.pos
    }

    fn err(&self, what: impl Into<String>) -> CdrError {
        CdrError {
            offset: self.pos,
            what: what.into(),
        }
    }

    fn align(&mut self, size: usize) -> Result<(), CdrError> {
        let a = size.min(self.max_align);
        let pad = (a - self.pos % a) % a;
        if pad > self.remaining() {
            return Err(self.err("payload ends inside alignment padding"));
        }
        self.pos += pad;
        Ok(())
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], CdrError> {
        if n > self.remaining() {
            return Err(self.err(format!(
                "payload ends inside {what}: needs {n} bytes, {} left",
                self.remaining()
            )));
        }
        let s = &self.body[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn fixed<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        self.align(N)?;
        let mut b = [0u8; N];
        b.copy_from_slice(self.take(N, what)?);
        if !self.little_endian {
            b.reverse();
        }
        Ok(b)
    }

    /// `uint8` / `byte` / `char`.
    pub fn u8(&mut self) -> Result<u8, CdrError> {
        Ok(self.take(1, "a uint8")?[0])
    }

    /// `bool` (any non-zero byte is true).
    pub fn bool(&mut self) -> Result<bool, CdrError> {
        Ok(self.u8()? != 0)
    }

    /// `uint32`.
    pub fn u32(&mut self) -> Result<u32, CdrError> {
        Ok(u32::from_le_bytes(self.fixed::<4>("a uint32")?))
    }

    /// `int32`.
    pub fn i32(&mut self) -> Result<i32, CdrError> {
        Ok(i32::from_le_bytes(self.fixed::<4>("an int32")?))
    }

    /// `float32`.
    pub fn f32(&mut self) -> Result<f32, CdrError> {
        Ok(f32::from_le_bytes(self.fixed::<4>("a float32")?))
    }

    /// `float64`.
    pub fn f64(&mut self) -> Result<f64, CdrError> {
        Ok(f64::from_le_bytes(self.fixed::<8>("a float64")?))
    }

    /// `string` (UTF-8; the terminating NUL is dropped).
    pub fn string(&mut self) -> Result<String, CdrError> {
        let n = self.u32()? as usize;
        let at = self.pos;
        let raw = self.take(n, "a string")?;
        let text = match raw.split_last() {
            Some((0, text)) => text,
            Some(_) => raw, // tolerate a writer that omits the NUL
            None => raw,
        };
        std::str::from_utf8(text)
            .map(str::to_owned)
            .map_err(|e| CdrError {
                offset: at,
                what: format!("string is not UTF-8: {e}"),
            })
    }

    /// A sequence length whose elements take at least `min_elem_bytes`
    /// each: checked against the bytes left, so a corrupt count can never
    /// make the caller allocate more than the payload holds.
    pub fn seq_len(&mut self, min_elem_bytes: usize) -> Result<usize, CdrError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(min_elem_bytes.max(1)) > self.remaining() {
            return Err(self.err(format!(
                "sequence of {n} elements cannot fit in the {} bytes left",
                self.remaining()
            )));
        }
        Ok(n)
    }

    /// `uint8[]`, borrowed from the payload.
    pub fn bytes(&mut self) -> Result<&'a [u8], CdrError> {
        let n = self.seq_len(1)?;
        self.take(n, "a byte sequence")
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self) -> Result<Vec<f64>, CdrError> {
        let n = self.seq_len(8)?;
        (0..n).map(|_| self.f64()).collect()
    }

    /// `float64[N]`.
    pub fn f64_array<const N: usize>(&mut self) -> Result<[f64; N], CdrError> {
        let mut a = [0.0; N];
        for v in &mut a {
            *v = self.f64()?;
        }
        Ok(a)
    }

    /// `string[]`.
    pub fn string_seq(&mut self) -> Result<Vec<String>, CdrError> {
        let n = self.seq_len(5)?;
        (0..n).map(|_| self.string()).collect()
    }
}

/// Writes one message as little-endian plain CDR (encapsulation 0x0001,
/// what rmw implementations and `mcap-ros2-support` write).
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// An empty message (header only).
    pub fn new() -> Self {
        CdrWriter {
            buf: vec![0, 1, 0, 0],
        }
    }

    /// The encoded message.
    pub fn finish(self) -> Vec<u8> {
        self.buf
    }

    fn align(&mut self, size: usize) {
        let pos = self.buf.len() - 4;
        let pad = (size - pos % size) % size;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// `uint8`.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// `bool`.
    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    /// `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A length field; lengths beyond `u32` cannot be written in CDR, the
    /// callers' data (images, clouds, grids) are far below it.
    fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// `string`.
    pub fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// `uint8[]`.
    pub fn bytes(&mut self, b: &[u8]) {
        self.len(b.len());
        self.buf.extend_from_slice(b);
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.len(v.len());
        for &x in v {
            self.f64(x);
        }
    }

    /// `float64[N]`.
    pub fn f64_array(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }

    /// `string[]`.
    pub fn string_seq(&mut self, v: &[String]) {
        self.len(v.len());
        for s in v {
            self.string(s);
        }
    }

    /// A sequence count, before its elements are written one by one.
    pub fn seq_len(&mut self, n: usize) {
        self.len(n);
    }
}

/// A value with a CDR wire form: how a message field of this type is
/// decoded and encoded (the message types of `msgs` list their fields once
/// and are read and written field by field through this).
pub trait CdrField<'a>: Sized {
    /// Decode one value.
    ///
    /// # Errors
    /// [`CdrError`] when the payload is short or malformed.
    fn read_cdr(r: &mut CdrReader<'a>) -> Result<Self, CdrError>;
    /// Encode one value.
    fn write_cdr(&self, w: &mut CdrWriter);
}

/// [`CdrField`] impls that forward to one reader and one writer method.
macro_rules! cdr_field_via {
    ($($ty:ty => $read:ident, $write:ident;)*) => {
        $(impl<'a> CdrField<'a> for $ty {
            fn read_cdr(r: &mut CdrReader<'a>) -> Result<Self, CdrError> {
                r.$read()
            }
            fn write_cdr(&self, w: &mut CdrWriter) {
                w.$write(self);
            }
        })*
    };
}

cdr_field_via! {
    String => string, string;
    Vec<f64> => f64_seq, f64_seq;
    Vec<String> => string_seq, string_seq;
    &'a [u8] => bytes, bytes;
}

/// [`CdrField`] impls of the primitives (passed by value to the writer).
macro_rules! cdr_field_primitive {
    ($($ty:ty => $method:ident;)*) => {
        $(impl<'a> CdrField<'a> for $ty {
            fn read_cdr(r: &mut CdrReader<'a>) -> Result<Self, CdrError> {
                r.$method()
            }
            fn write_cdr(&self, w: &mut CdrWriter) {
                w.$method(*self);
            }
        })*
    };
}

cdr_field_primitive! {
    u8 => u8;
    bool => bool;
    u32 => u32;
    i32 => i32;
    f64 => f64;
}

impl<'a, const N: usize> CdrField<'a> for [f64; N] {
    fn read_cdr(r: &mut CdrReader<'a>) -> Result<Self, CdrError> {
        r.f64_array()
    }
    fn write_cdr(&self, w: &mut CdrWriter) {
        w.f64_array(self);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_alignment() {
        let mut w = CdrWriter::new();
        w.u8(7);
        w.f64(1.5);
        w.string("ab");
        w.f64_seq(&[2.0, -0.0]);
        w.bytes(&[1, 2, 3]);
        w.u32(9);
        let buf = w.finish();
        // u8 at 0, f64 aligned to 8.
        assert_eq!(&buf[4..5], &[7]);
        assert!(buf[5..12].iter().all(|&b| b == 0));
        let mut r = CdrReader::new(&buf).unwrap();
        assert_eq!(r.u8().unwrap(), 7);
        assert_eq!(r.f64().unwrap(), 1.5);
        assert_eq!(r.string().unwrap(), "ab");
        let s = r.f64_seq().unwrap();
        assert_eq!(s[0], 2.0);
        assert!(s[1] == 0.0 && s[1].is_sign_negative());
        assert_eq!(r.bytes().unwrap(), &[1, 2, 3]);
        assert_eq!(r.u32().unwrap(), 9);
        assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn big_endian_and_bad_input() {
        // Big-endian uint32 5 then a string "x".
        let data = [0, 0, 0, 0, 0, 0, 0, 5, 0, 0, 0, 2, b'x', 0];
        let mut r = CdrReader::new(&data).unwrap();
        assert_eq!(r.u32().unwrap(), 5);
        assert_eq!(r.string().unwrap(), "x");
        assert!(CdrReader::new(&[0, 2, 0, 0]).is_err());
        assert!(CdrReader::new(&[0]).is_err());
        // A sequence that claims 10^9 float64 in 8 bytes.
        let mut w = CdrWriter::new();
        w.u32(1_000_000_000);
        w.f64(1.0);
        let buf = w.finish();
        let e = CdrReader::new(&buf).unwrap().f64_seq().unwrap_err();
        assert!(e.what.contains("cannot fit"), "{e}");
        // Truncated float.
        let e = CdrReader::new(&[0, 1, 0, 0, 1, 2])
            .unwrap()
            .f64()
            .unwrap_err();
        assert!(e.what.contains("float64"), "{e}");
    }
}
