//! Reading MCAP bags record by record (`mcap::sans_io::LinearReader` over
//! the file, chunks decompressed and CRC-checked as they come): memory
//! follows the largest chunk, not the bag. [`BagSummary`] lists topics,
//! types, counts and rates (`terralearn log info BAG.mcap`).

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::error::{RosError, io_err};

/// The largest record accepted (a chunk, decompressed, or one message), bytes.
pub const MAX_RECORD_BYTES: usize = 1 << 30;

/// The record length limit for a bag of `file_bytes`: no record can be
/// longer than the file, and a compressed chunk is taken to expand at most
/// 16-fold; at least 16 MiB, at most [`MAX_RECORD_BYTES`]. A corrupt length
/// field so cannot make the reader reserve more than the data can hold.
pub fn record_length_limit(file_bytes: u64) -> usize {
    usize::try_from(file_bytes.saturating_mul(16))
        .unwrap_or(usize::MAX)
        .clamp(16 << 20, MAX_RECORD_BYTES)
}

/// MCAP opcodes of the records [`read_bag`] decodes.
mod op {
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const METADATA: u8 = 0x0C;
}

/// Check that every length prefix of a Schema, Channel or Metadata record
/// fits in the record before it is decoded: the decoder would otherwise
/// reserve what a corrupt prefix claims (up to 4 GiB for a `u32`).
fn check_lengths(opcode: u8, data: &[u8]) -> Result<(), String> {
    struct Fields<'a> {
        data: &'a [u8],
        at: usize,
    }
    impl Fields<'_> {
        fn take(&mut self, n: usize, what: &str) -> Result<&[u8], String> {
            let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
            let Some(end) = end else {
                return Err(format!(
                    "{what} needs {n} bytes at offset {} of a {}-byte record",
                    self.at,
                    self.data.len()
                ));
            };
            let out = &self.data[self.at..end];
            self.at = end;
            Ok(out)
        }
        fn prefixed(&mut self, what: &str) -> Result<&[u8], String> {
            let n = self.take(4, what)?;
            let n = u32::from_le_bytes([n[0], n[1], n[2], n[3]]) as usize;
            self.take(n, what)
        }
        fn map(&mut self, what: &str) -> Result<(), String> {
            let mut inner = Fields {
                data: self.prefixed(what)?,
                at: 0,
            };
            while inner.at < inner.data.len() {
                inner.prefixed(what)?;
                inner.prefixed(what)?;
            }
            Ok(())
        }
    }
    let mut f = Fields { data, at: 0 };
    match opcode {
        op::SCHEMA => {
            f.take(2, "schema id")?;
            f.prefixed("schema name")?;
            f.prefixed("schema encoding")?;
            f.prefixed("schema data")?;
        }
        op::CHANNEL => {
            f.take(4, "channel and schema id")?;
            f.prefixed("channel topic")?;
            f.prefixed("channel message encoding")?;
            f.map("channel metadata")?;
        }
        op::METADATA => {
            f.prefixed("metadata name")?;
            f.map("metadata")?;
        }
        _ => {}
    }
    Ok(())
}

/// A channel of the bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    /// Topic name.
    pub topic: String,
    /// Schema name (`sensor_msgs/msg/Image`), empty without a schema.
    pub schema_name: String,
    /// Schema encoding (`ros2msg`, ...).
    pub schema_encoding: String,
    /// Message encoding (`cdr`, ...).
    pub message_encoding: String,
}

/// One message as the reader hands it out.
#[derive(Debug)]
pub struct BagMessage<'a> {
    /// Its channel.
    pub channel: &'a ChannelInfo,
    /// Index of the message on its topic, from 0.
    pub index: u64,
    /// MCAP log time, ns.
    pub log_time_ns: u64,
    /// The encoded message.
    pub data: &'a [u8],
}

/// Read every record of the bag at `path`, calling `on_message` for each
/// message (in file order) and collecting metadata records.
///
/// # Errors
/// [`RosError::Mcap`] for a malformed file (truncated, bad CRC, a message
/// on an unknown channel), [`RosError::Io`], or what `on_message` returns.
pub fn read_bag(
    path: &Path,
    mut on_message: impl FnMut(BagMessage<'_>) -> Result<(), RosError>,
) -> Result<BTreeMap<String, BTreeMap<String, String>>, RosError> {
    let mut file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let file_bytes = file.metadata().map_err(|e| io_err(path, e))?.len();
    let opts = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_record_length_limit(record_length_limit(file_bytes));
    let mut reader = LinearReader::new_with_options(opts);
    let bad = |m: String| RosError::Mcap {
        path: path.to_owned(),
        message: m,
    };
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut metadata = BTreeMap::new();
    let mut saw_footer = false;
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| bad(e.to_string()))? {
            LinearReadEvent::ReadRequest(n) => {
                let buf = reader.insert(n);
                let got = file.read(buf).map_err(|e| io_err(path, e))?;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { data, opcode } => {
                // Only the records used here are decoded (index and summary
                // records are not needed when reading front to back).
                if ![
                    op::FOOTER,
                    op::SCHEMA,
                    op::CHANNEL,
                    op::MESSAGE,
                    op::METADATA,
                ]
                .contains(&opcode)
                {
                    continue;
                }
                check_lengths(opcode, data)
                    .map_err(|m| bad(format!("record {opcode:#04x}: {m}")))?;
                match mcap::read::parse_record(opcode, data).map_err(|e| bad(e.to_string()))? {
                    Record::Schema { header, .. } if header.id == 0 => {}
                    Record::Schema { header, .. } => {
                        schemas.insert(header.id, (header.name, header.encoding));
                    }
                    Record::Channel(c) => {
                        let (schema_name, schema_encoding) = if c.schema_id == 0 {
                            (String::new(), String::new())
                        } else {
                            schemas.get(&c.schema_id).cloned().ok_or_else(|| {
                                bad(format!(
                                    "channel {} ({}) refers to schema {}, which has not been defined",
                                    c.id, c.topic, c.schema_id
                                ))
                            })?
                        };
                        channels.insert(
                            c.id,
                            ChannelInfo {
                                topic: c.topic,
                                schema_name,
                                schema_encoding,
                                message_encoding: c.message_encoding,
                            },
                        );
                    }
                    Record::Message { header, data } => {
                        let channel = channels.get(&header.channel_id).ok_or_else(|| {
                            bad(format!(
                                "a message refers to channel {}, which has not been defined",
                                header.channel_id
                            ))
                        })?;
                        let index = counts.entry(header.channel_id).or_insert(0);
                        on_message(BagMessage {
                            channel,
                            index: *index,
                            log_time_ns: header.log_time,
                            data: &data,
                        })?;
                        *index += 1;
                    }
                    Record::Metadata(m) => {
                        metadata.insert(m.name, m.metadata);
                    }
                    Record::Footer(_) => saw_footer = true,
                    _ => {}
                }
            }
        }
    }
    if !saw_footer {
        return Err(bad("file ends before its footer: truncated".into()));
    }
    Ok(metadata)
}

/// One topic of a [`BagSummary`].
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSummary {
    /// The channel (the first one, if a topic has several).
    pub channel: ChannelInfo,
    /// Messages.
    pub count: u64,
    /// First and last log time, ns.
    pub first_ns: u64,
    /// Last log time, ns.
    pub last_ns: u64,
    /// Bytes of message data.
    pub bytes: u64,
}

impl TopicSummary {
    /// Mean rate `(n - 1) / (last - first)`, Hz, if there are two messages
    /// at different times.
    pub fn rate_hz(&self) -> Option<f64> {
        (self.count > 1 && self.last_ns > self.first_ns)
            .then(|| (self.count - 1) as f64 / ((self.last_ns - self.first_ns) as f64 * 1e-9))
    }
}

/// Topics, types, counts and rates of a bag, and its metadata names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BagSummary {
    /// Per topic, by name.
    pub topics: BTreeMap<String, TopicSummary>,
    /// Metadata records, by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Size of the file, bytes.
    pub file_bytes: u64,
}

/// Summarize the bag at `path` (reads it through once).
///
/// # Errors
/// As [`read_bag`].
pub fn summarize(path: &Path) -> Result<BagSummary, RosError> {
    let mut topics: BTreeMap<String, TopicSummary> = BTreeMap::new();
    let metadata = read_bag(path, |m| {
        let t = m.log_time_ns;
        let e = topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| TopicSummary {
                channel: m.channel.clone(),
                count: 0,
                first_ns: t,
                last_ns: t,
                bytes: 0,
            });
        e.count += 1;
        e.first_ns = e.first_ns.min(t);
        e.last_ns = e.last_ns.max(t);
        e.bytes += m.data.len() as u64;
        Ok(())
    })?;
    let file_bytes = std::fs::metadata(path).map_err(|e| io_err(path, e))?.len();
    Ok(BagSummary {
        topics,
        metadata,
        file_bytes,
    })
}

impl std::fmt::Display for BagSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "MCAP bag, {:.1} MB, {} topics",
            self.file_bytes as f64 / 1e6,
            self.topics.len()
        )?;
        writeln!(
            f,
            "{:<28} {:<40} {:>8} {:>9} {:>10}",
            "topic", "type", "messages", "rate Hz", "MB"
        )?;
        for (topic, s) in &self.topics {
            let rate = s.rate_hz().map_or("-".to_owned(), |r| format!("{r:.2}"));
            let ty = if s.channel.schema_name.is_empty() {
                format!("(no schema, {})", s.channel.message_encoding)
            } else {
                s.channel.schema_name.clone()
            };
            writeln!(
                f,
                "{topic:<28} {ty:<40} {:>8} {rate:>9} {:>10.2}",
                s.count,
                s.bytes as f64 / 1e6
            )?;
        }
        if let (Some(first), Some(last)) = (
            self.topics.values().map(|s| s.first_ns).min(),
            self.topics.values().map(|s| s.last_ns).max(),
        ) {
            writeln!(f, "time span: {:.3} s", (last - first) as f64 * 1e-9)?;
        }
        for name in self.metadata.keys() {
            writeln!(f, "metadata: {name}")?;
        }
        Ok(())
    }
}
