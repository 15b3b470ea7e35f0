//! Mutators: from one valid file, a corrupted copy chosen by a seeded RNG.
//!
//! Every mutant is a pure function of `(kind, seed bytes, rng state)`, so a
//! failing mutant is reproduced by its target name and index (see
//! [`crate::runner::mutant_rng`]).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// What a file is, so the mutator knows its structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// NumPy `.npy`: magic, version, header length, Python-dict header, data.
    Npy,
    /// RIFF WAVE: `RIFF` header, chunks (`fmt `, `data`, ...).
    Wav,
    /// PNG: signature, chunks (`IHDR`, `IDAT`, `IEND`) with CRCs.
    Png,
    /// JSON text.
    Json,
    /// TOML text.
    Toml,
    /// Other line-oriented text (LIBSVM, CSV).
    Text,
    /// MCAP: magic, then records (opcode u8, length u64, body); chunks
    /// hold compressed records, with CRCs.
    Mcap,
}

impl Kind {
    fn is_text(self) -> bool {
        matches!(self, Kind::Json | Kind::Toml | Kind::Text)
    }
}

/// One corrupted file and a short description of what was done to it.
#[derive(Debug, Clone)]
pub struct Mutant {
    /// The corrupted bytes.
    pub bytes: Vec<u8>,
    /// What was done, e.g. `"truncate at 74 (structural)"`.
    pub how: String,
}

/// Numbers that break parsers: huge, negative, overflowing, non-finite, −0.
pub const EVIL_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "1e400",
    "5e-324",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "4294967296",
    "2147483648",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551616",
    "100000000000",
    "340282366920938463463374607431768211456",
    "0.1e-99999",
];

/// Huge or negative values for binary length and size fields.
const EVIL_U32: &[u32] = &[
    0,
    1,
    2,
    3,
    0x7FFF_FFFF,
    0x8000_0000,
    0xFFFF_FFFF,
    0xFFFF_FFFE,
    0x0001_0000,
    0x0100_0000,
];

/// Replacement `shape` tuples for `.npy` headers.
const EVIL_SHAPES: &[&str] = &[
    "(100000000000, 17)",
    "(18446744073709551615,)",
    "(18446744073709551616, 1)",
    "(-1, 2)",
    "(0, 100000000000000000)",
    "(9223372036854775807, 9223372036854775807)",
    "()",
    "(1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1)",
    "(2.5, 2)",
    "((((1,),),),)",
    "(1, 'a')",
    "(0,)",
    "(0, 0)",
    "(3, 0)",
    "(1000000, 1000000, 3)",
];

/// Replacement `descr` values for `.npy` headers.
const EVIL_DESCRS: &[&str] = &[
    "'>f8'",
    "'<f4'",
    "'<i8'",
    "'|u1'",
    "'|O'",
    "'<U100000000000'",
    "'<f16'",
    "'<V99999999999'",
    "'<c16'",
    "'|b1'",
    "'<f0'",
    "'f8'",
    "''",
    "[('a', '<f8')]",
    "'<M8[ns]'",
    "None",
];

/// Bytes that are never valid UTF-8 at the place they are put.
const BAD_UTF8: &[&[u8]] = &[
    b"\xFF",
    b"\xC0\x80",
    b"\xED\xA0\x80",
    b"\x80",
    b"\xF8\x88\x80\x80\x80",
    b"\xE2\x82",
    b"\xF4\x90\x80\x80",
];

/// A corrupted copy of `seed`, a valid file of kind `kind`.
pub fn mutate(kind: Kind, seed: &[u8], rng: &mut ChaCha8Rng) -> Mutant {
    let first = mutate_once(kind, seed, rng);
    // One mutant in eight gets a second mutation on top of the first.
    if rng.random_range(0..8) == 0 {
        let second = mutate_once(kind, &first.bytes, rng);
        return Mutant {
            bytes: second.bytes,
            how: format!("{}; then {}", first.how, second.how),
        };
    }
    first
}

fn mutate_once(kind: Kind, seed: &[u8], rng: &mut ChaCha8Rng) -> Mutant {
    let mut b = seed.to_vec();
    if b.is_empty() {
        b.push(0);
    }
    let how = match rng.random_range(0..10) {
        0 => bit_flips(&mut b, rng),
        1 => byte_run(&mut b, rng),
        2 => {
            let cuts = boundaries(kind, seed);
            let at = cuts[rng.random_range(0..cuts.len())].min(b.len());
            b.truncate(at);
            format!("truncate at {at} (structural)")
        }
        3 => {
            let at = rng.random_range(0..b.len());
            b.truncate(at);
            format!("truncate at {at}")
        }
        4 => match kind {
            Kind::Npy => npy_field(&mut b, rng),
            Kind::Mcap => mcap_field(&mut b, rng),
            Kind::Wav => wav_field(&mut b, rng),
            Kind::Png => png_field(&mut b, rng),
            _ => text_number(&mut b, rng),
        },
        5 => match kind {
            Kind::Npy => npy_special_floats(&mut b, rng),
            Kind::Mcap => mcap_field(&mut b, rng),
            k if k.is_text() => text_number(&mut b, rng),
            Kind::Wav => wav_field(&mut b, rng),
            _ => png_field(&mut b, rng),
        },
        6 => match kind {
            Kind::Json => json_nesting(&mut b, rng),
            Kind::Toml => toml_nesting(&mut b, rng),
            Kind::Text => long_line(&mut b, rng),
            _ => splice(&mut b, rng),
        },
        7 => {
            let bad = BAD_UTF8[rng.random_range(0..BAD_UTF8.len())];
            let at = match kind {
                // Inside the header dict, where text is parsed.
                Kind::Npy if b.len() > 12 => rng.random_range(10..npy_data_offset(&b).max(11)),
                _ => rng.random_range(0..=b.len()),
            }
            .min(b.len());
            b.splice(at..at, bad.iter().copied());
            format!("invalid UTF-8 {bad:02x?} at {at}")
        }
        8 => insert_delete(&mut b, rng),
        _ => {
            // Structural truncation of text at a token boundary, or
            // repeating a structural unit of a binary file.
            if kind.is_text() {
                let cuts = boundaries(kind, seed);
                let at = cuts[rng.random_range(0..cuts.len())].min(b.len());
                b.truncate(at);
                format!("truncate at {at} (token boundary)")
            } else {
                splice(&mut b, rng)
            }
        }
    };
    Mutant { bytes: b, how }
}

fn bit_flips(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let n = rng.random_range(1..=8);
    for _ in 0..n {
        let i = rng.random_range(0..b.len());
        b[i] ^= 1 << rng.random_range(0..8);
    }
    format!("{n} bit flip(s)")
}

fn byte_run(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let start = rng.random_range(0..b.len());
    let len = rng.random_range(1..=64).min(b.len() - start);
    let value: u8 = match rng.random_range(0..5) {
        0 => 0x00,
        1 => 0xFF,
        2 => 0x7F,
        3 => 0x80,
        _ => rng.random(),
    };
    let random = rng.random_range(0..3) == 0;
    for x in &mut b[start..start + len] {
        *x = if random { rng.random() } else { value };
    }
    format!("byte run of {len} at {start}")
}

fn insert_delete(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let at = rng.random_range(0..=b.len());
    if rng.random_range(0..2) == 0 && at < b.len() {
        let len = rng.random_range(1..=32).min(b.len() - at);
        b.drain(at..at + len);
        format!("delete {len} bytes at {at}")
    } else {
        let len = rng.random_range(1..=32);
        let fill: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        b.splice(at..at, fill);
        format!("insert {len} random bytes at {at}")
    }
}

/// Duplicate a block (a chunk-sized piece) somewhere else in the file.
fn splice(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let start = rng.random_range(0..b.len());
    let len = rng.random_range(1..=256).min(b.len() - start);
    let block = b[start..start + len].to_vec();
    let at = rng.random_range(0..=b.len());
    b.splice(at..at, block);
    format!("copy {len} bytes from {start} to {at}")
}

/// Offsets where a truncation cuts between structural parts of the file.
pub fn boundaries(kind: Kind, b: &[u8]) -> Vec<usize> {
    let mut out = vec![0, b.len().saturating_sub(1)];
    match kind {
        Kind::Npy => {
            let data = npy_data_offset(b);
            out.extend([1, 3, 6, 7, 8, 9, 10, 11, 12, data.saturating_sub(1), data]);
            out.extend((data..b.len()).step_by(8).take(4).map(|o| o + 1));
            out.extend(token_boundaries(&b[10.min(b.len())..data.min(b.len())]).map(|o| o + 10));
        }
        Kind::Png => {
            out.extend(1..=8);
            for (off, len) in png_chunks(b) {
                out.extend([off, off + 4, off + 8, off + 8 + len, off + 12 + len]);
                out.push(off + 8 + len / 2);
            }
        }
        Kind::Wav => {
            out.extend([4, 8, 12]);
            for (off, len) in riff_chunks(b) {
                out.extend([off, off + 4, off + 8, off + 8 + len]);
                out.push(off + 8 + len / 2);
            }
        }
        Kind::Mcap => {
            out.extend(1..=8);
            for (off, _, len) in mcap_records(b) {
                out.extend([off, off + 1, off + 9, off + 9 + len / 2, off + 9 + len]);
            }
        }
        Kind::Json | Kind::Toml | Kind::Text => out.extend(token_boundaries(b)),
    }
    out.retain(|&o| o <= b.len());
    out.sort_unstable();
    out.dedup();
    out
}

/// Positions where the character class changes (letter/digit, space,
/// punctuation): the places between tokens.
fn token_boundaries(b: &[u8]) -> impl Iterator<Item = usize> + '_ {
    let class = |c: u8| {
        if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' {
            0
        } else if c.is_ascii_whitespace() {
            1
        } else {
            2 + u16::from(c)
        }
    };
    (1..b.len()).filter(move |&i| class(b[i - 1]) != class(b[i]))
}

/// Where the data of a `.npy` starts, per its own (possibly corrupt)
/// header length; clamped to the file.
pub fn npy_data_offset(b: &[u8]) -> usize {
    if b.len() < 10 {
        return b.len();
    }
    let (len, prefix) = if b[6] >= 2 && b.len() >= 12 {
        (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12)
    } else {
        (usize::from(u16::from_le_bytes([b[8], b[9]])), 10)
    };
    (prefix + len).min(b.len())
}

/// A `.npy` with the header dict `dict` (version 1.0, padded) and `data`.
pub fn npy_with_header(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut header = dict.trim_end().to_owned();
    let total = 10 + header.len() + 1;
    header.extend(std::iter::repeat_n(' ', (64 - total % 64) % 64));
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    let len = u16::try_from(header.len()).unwrap_or(u16::MAX);
    out.extend(len.to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(data);
    out
}

fn npy_parts(b: &[u8]) -> Option<(String, Vec<u8>)> {
    let data = npy_data_offset(b);
    let dict = std::str::from_utf8(b.get(10..data)?).ok()?.to_owned();
    Some((dict, b[data..].to_vec()))
}

/// Replace the value of `key` in a `.npy` header dict (up to the next `,
/// '` or `}` at the same level).
fn replace_dict_value(dict: &str, key: &str, value: &str) -> Option<String> {
    let k = dict.find(&format!("'{key}':"))?;
    let start = k + key.len() + 3;
    let rest = &dict[start..];
    let mut depth = 0i32;
    let mut end = rest.len();
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' | '}' if depth <= 0 => {
                end = i;
                break;
            }
            _ => {}
        }
    }
    Some(format!("{} {value}{}", &dict[..start], &rest[end..]))
}

fn npy_field(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let Some((dict, data)) = npy_parts(b) else {
        return bit_flips(b, rng);
    };
    match rng.random_range(0..5) {
        0 | 1 => {
            let shape = EVIL_SHAPES[rng.random_range(0..EVIL_SHAPES.len())];
            if let Some(d) = replace_dict_value(&dict, "shape", shape) {
                // Keep the data, or keep only a few bytes (a 200-byte file
                // that claims 10^11 rows).
                let keep = if rng.random_range(0..2) == 0 {
                    data.len()
                } else {
                    data.len().min(64)
                };
                *b = npy_with_header(&d, &data[..keep]);
                return format!("npy shape {shape}, {keep} data bytes");
            }
        }
        2 => {
            let descr = EVIL_DESCRS[rng.random_range(0..EVIL_DESCRS.len())];
            if let Some(d) = replace_dict_value(&dict, "descr", descr) {
                *b = npy_with_header(&d, &data);
                return format!("npy descr {descr}");
            }
        }
        3 => {
            let v = ["True", "1", "None", "'yes'"][rng.random_range(0..4)];
            if let Some(d) = replace_dict_value(&dict, "fortran_order", v) {
                *b = npy_with_header(&d, &data);
                return format!("npy fortran_order {v}");
            }
        }
        _ => {
            // The header-length field itself, or the version byte.
            if rng.random_range(0..2) == 0 {
                let v = [0u16, 1, 0x7FFF, 0xFFFF][rng.random_range(0..4)];
                b[8..10].copy_from_slice(&v.to_le_bytes());
                return format!("npy header length {v}");
            }
            let v = [0u8, 2, 3, 4, 255][rng.random_range(0..5)];
            b[6] = v;
            return format!("npy version byte {v}");
        }
    }
    bit_flips(b, rng)
}

fn npy_special_floats(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let data = npy_data_offset(b);
    if data + 8 > b.len() {
        return bit_flips(b, rng);
    }
    let f8 = b[10..data].windows(3).any(|w| w == b"<f8");
    let values: [f64; 6] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -0.0,
        1e308,
        -1e308,
    ];
    let n = rng.random_range(1..=4);
    for _ in 0..n {
        let v = values[rng.random_range(0..values.len())];
        let size = if f8 { 8 } else { 4 };
        let slots = (b.len() - data) / size;
        if slots == 0 {
            break;
        }
        let at = data + rng.random_range(0..slots) * size;
        if f8 {
            b[at..at + 8].copy_from_slice(&v.to_le_bytes());
        } else {
            b[at..at + 4].copy_from_slice(&(v as f32).to_le_bytes());
        }
    }
    format!("{n} data value(s) set to NaN/inf/-0/huge")
}

/// `(offset, data length)` of each RIFF chunk after the 12-byte header.
fn riff_chunks(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut off = 12;
    while off + 8 <= b.len() && out.len() < 64 {
        let len = u32::from_le_bytes([b[off + 4], b[off + 5], b[off + 6], b[off + 7]]) as usize;
        out.push((off, len));
        off = off.saturating_add(8 + len + len % 2);
    }
    out
}

/// `(offset, opcode, body length)` of the top-level MCAP records after
/// the 8-byte magic (at most 4096; stops where a length runs out).
fn mcap_records(b: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut off = 8;
    while off + 9 <= b.len() && out.len() < 4096 {
        let mut len = [0u8; 8];
        len.copy_from_slice(&b[off + 1..off + 9]);
        let len = usize::try_from(u64::from_le_bytes(len)).unwrap_or(usize::MAX);
        out.push((off, b[off], len));
        off = off.saturating_add(9).saturating_add(len);
    }
    out
}

/// Huge, off-by-one or zero values in an MCAP record's length, or in a
/// 4- or 8-byte field inside its body (string and byte-array lengths,
/// sizes, CRCs, times, ids).
fn mcap_field(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let records = mcap_records(b);
    if records.is_empty() {
        return bit_flips(b, rng);
    }
    let (off, op, len) = records[rng.random_range(0..records.len())];
    const EVIL_U64: [u64; 7] = [0, 1, u32::MAX as u64, 1 << 40, i64::MAX as u64, u64::MAX, 9];
    if rng.random_range(0..3) == 0 {
        let v = match rng.random_range(0..3) {
            0 => EVIL_U64[rng.random_range(0..EVIL_U64.len())],
            1 => len as u64 + 1,
            _ => (len as u64).wrapping_sub(1),
        };
        if off + 9 <= b.len() {
            b[off + 1..off + 9].copy_from_slice(&v.to_le_bytes());
        }
        return format!("record {op:#04x} at {off}: length {v:#x}");
    }
    let body = off + 9;
    let end = body.saturating_add(len).min(b.len());
    if end < body + 4 {
        return bit_flips(b, rng);
    }
    let at = rng.random_range(body..=end - 4);
    if rng.random_range(0..2) == 0 && at + 8 <= end {
        let v = EVIL_U64[rng.random_range(0..EVIL_U64.len())];
        b[at..at + 8].copy_from_slice(&v.to_le_bytes());
        format!("record {op:#04x} at {off}: u64 at {at} = {v:#x}")
    } else {
        let v = EVIL_U32[rng.random_range(0..EVIL_U32.len())];
        put_u32(b, at, v);
        format!("record {op:#04x} at {off}: u32 at {at} = {v:#x}")
    }
}

fn put_u32(b: &mut [u8], at: usize, v: u32) {
    if at + 4 <= b.len() {
        b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    }
}

fn put_u16(b: &mut [u8], at: usize, v: u16) {
    if at + 2 <= b.len() {
        b[at..at + 2].copy_from_slice(&v.to_le_bytes());
    }
}

fn wav_field(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let chunks = riff_chunks(b);
    let v = EVIL_U32[rng.random_range(0..EVIL_U32.len())];
    match rng.random_range(0..3) {
        0 => {
            put_u32(b, 4, v);
            format!("RIFF size {v:#x}")
        }
        1 if !chunks.is_empty() => {
            let (off, len) = chunks[rng.random_range(0..chunks.len())];
            let v = match rng.random_range(0..3) {
                0 => v,
                1 => (len as u32).wrapping_add(1),
                _ => (len as u32).wrapping_sub(1),
            };
            put_u32(b, off + 4, v);
            format!("chunk at {off} size {v:#x}")
        }
        _ => {
            let Some(&(off, _)) = chunks
                .iter()
                .find(|(o, _)| b.get(*o..*o + 4) == Some(b"fmt "))
            else {
                return bit_flips(b, rng);
            };
            let d = off + 8;
            let (name, at) = [
                ("format tag", d),
                ("channels", d + 2),
                ("sample rate", d + 4),
                ("byte rate", d + 8),
                ("block align", d + 12),
                ("bits per sample", d + 14),
            ][rng.random_range(0..6)];
            let v16 = [0u16, 1, 2, 3, 8, 24, 32, 0xFFFE, 0xFFFF][rng.random_range(0..9)];
            if name == "sample rate" || name == "byte rate" {
                put_u32(b, at, v);
                format!("fmt {name} {v:#x}")
            } else {
                put_u16(b, at, v16);
                format!("fmt {name} {v16}")
            }
        }
    }
}

/// `(offset, data length)` of each PNG chunk after the 8-byte signature.
fn png_chunks(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut off = 8;
    while off + 8 <= b.len() && out.len() < 256 {
        let len = u32::from_be_bytes([b[off], b[off + 1], b[off + 2], b[off + 3]]) as usize;
        out.push((off, len));
        off = off.saturating_add(12 + len);
    }
    out
}

/// Recompute the CRC of the chunk at `off` (when it lies in the file), so
/// a corrupt field gets past the CRC check to the code that uses it.
fn fix_png_crc(b: &mut [u8], off: usize, len: usize) {
    let end = off + 8 + len;
    if end + 4 <= b.len() {
        let crc = crc32fast::hash(&b[off + 4..end]);
        b[end..end + 4].copy_from_slice(&crc.to_be_bytes());
    }
}

fn png_field(b: &mut [u8], rng: &mut ChaCha8Rng) -> String {
    let chunks = png_chunks(b);
    let Some(&(ihdr, ihdr_len)) = chunks.first() else {
        return bit_flips(b, rng);
    };
    let v = EVIL_U32[rng.random_range(0..EVIL_U32.len())];
    let how = match rng.random_range(0..4) {
        0 => {
            b[ihdr + 8..ihdr + 12].copy_from_slice(&v.to_be_bytes());
            format!("IHDR width {v:#x}")
        }
        1 => {
            if ihdr + 16 <= b.len() {
                b[ihdr + 12..ihdr + 16].copy_from_slice(&v.to_be_bytes());
            }
            format!("IHDR height {v:#x}")
        }
        2 => {
            let (name, at) = [
                ("bit depth", 8),
                ("colour type", 9),
                ("compression", 10),
                ("filter", 11),
                ("interlace", 12),
            ][rng.random_range(0..5)];
            let x = [0u8, 1, 2, 3, 4, 6, 16, 255][rng.random_range(0..8)];
            if let Some(p) = b.get_mut(ihdr + 8 + at) {
                *p = x;
            }
            format!("IHDR {name} {x}")
        }
        _ => {
            let (off, _) = chunks[rng.random_range(0..chunks.len())];
            b[off..off + 4].copy_from_slice(&v.to_be_bytes());
            return format!("chunk at {off} length {v:#x}");
        }
    };
    fix_png_crc(b, ihdr, ihdr_len);
    how + " (CRC fixed)"
}

/// Byte spans of number tokens in text.
fn number_spans(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphabetic() || b[i - 1] == b'_');
        if starts && !after_word {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b"._eE+-".contains(&b[j])) {
                j += 1;
            }
            out.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn text_number(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let spans = number_spans(b);
    if spans.is_empty() {
        return bit_flips(b, rng);
    }
    let (s, e) = spans[rng.random_range(0..spans.len())];
    let v = EVIL_NUMBERS[rng.random_range(0..EVIL_NUMBERS.len())];
    let old = String::from_utf8_lossy(&b[s..e]).into_owned();
    b.splice(s..e, v.bytes());
    format!("number {old} at {s} -> {v}")
}

fn nesting_depth(rng: &mut ChaCha8Rng) -> usize {
    [64, 127, 128, 129, 1_000, 20_000, 200_000][rng.random_range(0..7)]
}

fn json_nesting(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let n = nesting_depth(rng);
    let value = if rng.random_range(0..2) == 0 {
        format!("{}{}", "[".repeat(n), "]".repeat(n))
    } else {
        format!("{}1{}", "{\"a\":".repeat(n), "}".repeat(n))
    };
    // Replace a value: right after a random ':'.
    let colons: Vec<usize> = (0..b.len()).filter(|&i| b[i] == b':').collect();
    let at = if colons.is_empty() {
        0
    } else {
        colons[rng.random_range(0..colons.len())] + 1
    };
    b.splice(at..at, value.bytes().chain(*b","));
    format!("JSON nesting depth {n} at {at}")
}

fn toml_nesting(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let n = nesting_depth(rng);
    let (line, what) = match rng.random_range(0..3) {
        0 => (
            format!("deep = {}{}\n", "[".repeat(n), "]".repeat(n)),
            "array",
        ),
        1 => (
            format!("deep = {}1{}\n", "{a = ".repeat(n), "}".repeat(n)),
            "inline table",
        ),
        _ => (format!("[{}]\n", vec!["a"; n].join(".")), "dotted table"),
    };
    // At the top (root table) or after a random newline (inside a table).
    let newlines: Vec<usize> = (0..b.len()).filter(|&i| b[i] == b'\n').collect();
    let at = if newlines.is_empty() || rng.random_range(0..2) == 0 {
        0
    } else {
        newlines[rng.random_range(0..newlines.len())] + 1
    };
    b.splice(at..at, line.bytes());
    format!("TOML {what} nesting depth {n} at {at}")
}

fn long_line(b: &mut Vec<u8>, rng: &mut ChaCha8Rng) -> String {
    let n = [1_000, 100_000][rng.random_range(0..2)];
    let piece: &[u8] = [&b"1:1 "[..], b"9,", b"\"", b" "][rng.random_range(0..4)];
    let at = rng.random_range(0..=b.len());
    let run: Vec<u8> = piece
        .iter()
        .copied()
        .cycle()
        .take(piece.len() * n)
        .collect();
    b.splice(at..at, run);
    format!("{n} x {:?} at {at}", String::from_utf8_lossy(piece))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn mutants_differ_from_the_seed_and_are_reproducible() {
        let seed = npy_with_header(
            "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }",
            &[0u8; 32],
        );
        assert_eq!(seed.len() % 64, 32);
        let mut changed = 0;
        for i in 0..200 {
            let a = mutate(Kind::Npy, &seed, &mut ChaCha8Rng::seed_from_u64(i));
            let b = mutate(Kind::Npy, &seed, &mut ChaCha8Rng::seed_from_u64(i));
            assert_eq!(a.bytes, b.bytes, "{}", a.how);
            changed += usize::from(a.bytes != seed);
        }
        assert!(changed > 180, "{changed} of 200 changed");
    }

    #[test]
    fn npy_shape_replacement_keeps_a_valid_header() {
        let d = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }";
        let r = replace_dict_value(d, "shape", "(100000000000, 17)").unwrap_or_default();
        assert!(r.contains("'shape': (100000000000, 17), }"), "{r}");
        let b = npy_with_header(&r, &[]);
        assert_eq!(npy_data_offset(&b), b.len());
        assert_eq!(b.len() % 64, 0);
    }

    #[test]
    fn number_spans_find_numbers_not_words() {
        let s = b"a1 = -2.5e3, x: 7\n";
        let spans: Vec<&[u8]> = number_spans(s).iter().map(|&(a, b)| &s[a..b]).collect();
        assert_eq!(spans, vec![&b"-2.5e3"[..], b"7"]);
    }
}
