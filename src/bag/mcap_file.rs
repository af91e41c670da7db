//! The MCAP file of a bag, written record by record (the MCAP specification, mcap.dev/spec):
//! magic and header; schema, channel and message records straight into an uncompressed chunk
//! buffer, one copy per message; each full chunk with its message indexes; the summary
//! (schemas, channels, statistics, chunk and metadata indexes, summary offsets), footer and
//! magic at the end. Every CRC the format has is filled in.
//!
//! Why not the mcap crate's writer: it costs about 2000 instructions per small message (binrw
//! headers, a map per index entry), more than the simulation step the message comes from. The
//! crate still reads bags ([`super::reader`]), and the tests check what this writes with the
//! mcap, rosbags and pymcap-cli readers.

use std::fs::File;
use std::io::Write;

/// The MCAP magic, at both ends of a file.
pub(super) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Record opcodes (MCAP specification, "Records").
pub(super) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
    /// The highest opcode of the specification.
    pub const LAST: u8 = 0x0F;
}

/// Little-endian MCAP fields appended to a byte buffer.
trait Put {
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    /// A `uint32` length and the bytes (MCAP strings and schema data).
    fn prefixed(&mut self, bytes: &[u8]);
    /// A record: opcode, `uint64` length, then what `body` appends.
    fn record(&mut self, opcode: u8, body: impl FnOnce(&mut Vec<u8>));
}

impl Put for Vec<u8> {
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn prefixed(&mut self, bytes: &[u8]) {
        self.u32(bytes.len() as u32);
        self.extend_from_slice(bytes);
    }
    fn record(&mut self, opcode: u8, body: impl FnOnce(&mut Vec<u8>)) {
        self.push(opcode);
        byte_length::<8>(self, body);
    }
}

/// What `put` appends, after its byte length as an `N`-byte little-endian integer.
fn byte_length<const N: usize>(out: &mut Vec<u8>, put: impl FnOnce(&mut Vec<u8>)) {
    let length_at = out.len();
    out.extend_from_slice(&[0; N]);
    put(out);
    let length = (out.len() - length_at - N) as u64;
    out[length_at..length_at + N].copy_from_slice(&length.to_le_bytes()[..N]);
}

/// A `Map<K, V>` field: its `uint32` byte length, then the entries `put` appends.
fn map(out: &mut Vec<u8>, put: impl FnOnce(&mut Vec<u8>)) {
    byte_length::<4>(out, put);
}

/// A `Map<string, string>` field.
fn string_map(out: &mut Vec<u8>, entries: &[(&str, &str)]) {
    map(out, |b| {
        for (k, v) in entries {
            b.prefixed(k.as_bytes());
            b.prefixed(v.as_bytes());
        }
    });
}

/// `bounds` widened to take in `[start, end]`.
fn widen(bounds: Option<(u64, u64)>, (start, end): (u64, u64)) -> (u64, u64) {
    bounds.map_or((start, end), |(a, b)| (a.min(start), b.max(end)))
}

/// Where a chunk is and what it holds, for its chunk index record.
struct ChunkIndex {
    start_ns: u64,
    end_ns: u64,
    offset: u64,
    length: u64,
    /// Message index record offsets, per channel that has messages in the chunk.
    message_indexes: Vec<(u16, u64)>,
    message_index_length: u64,
    records_size: u64,
}

/// An MCAP file being written. Schema ids and channel ids are 1, 2, ... in the order added.
pub struct McapFile {
    file: File,
    /// Bytes written to the file so far.
    position: u64,
    /// CRC of the data section so far (from the magic on).
    data_crc: crc32fast::Hasher,
    /// The records of the chunk in progress.
    chunk: Vec<u8>,
    chunk_bounds_ns: Option<(u64, u64)>,
    /// Per channel (index = id - 1): (log time, offset in the chunk) of its messages in the chunk.
    chunk_messages: Vec<Vec<(u64, u64)>>,
    /// Schema and channel records as written, repeated in the summary.
    schema_records: Vec<u8>,
    channel_records: Vec<u8>,
    schemas: u16,
    channel_counts: Vec<u64>,
    bounds_ns: Option<(u64, u64)>,
    chunk_indexes: Vec<ChunkIndex>,
    metadata_indexes: Vec<(u64, u64, String)>,
    /// Scratch for records outside chunks.
    out: Vec<u8>,
    chunk_bytes: usize,
}

impl McapFile {
    /// Start an MCAP file with `profile` and `library` in its header; chunks close at
    /// `chunk_bytes`.
    pub fn create(file: File, profile: &str, library: &str, chunk_bytes: usize) -> std::io::Result<Self> {
        let mut f = Self {
            file,
            position: 0,
            data_crc: crc32fast::Hasher::new(),
            chunk: Vec::with_capacity(chunk_bytes + 64 * 1024),
            chunk_bounds_ns: None,
            chunk_messages: Vec::new(),
            schema_records: Vec::new(),
            channel_records: Vec::new(),
            schemas: 0,
            channel_counts: Vec::new(),
            bounds_ns: None,
            chunk_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            out: Vec::with_capacity(4096),
            chunk_bytes,
        };
        f.out.extend_from_slice(MAGIC);
        f.out.record(op::HEADER, |b| {
            b.prefixed(profile.as_bytes());
            b.prefixed(library.as_bytes());
        });
        f.write_out()?;
        Ok(f)
    }

    /// Write the scratch records to the file (part of the data section).
    fn write_out(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.out)?;
        self.data_crc.update(&self.out);
        self.position += self.out.len() as u64;
        self.out.clear();
        Ok(())
    }

    /// Add a schema; returns its id.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> u16 {
        self.schemas += 1;
        let id = self.schemas;
        let start = self.schema_records.len();
        self.schema_records.record(op::SCHEMA, |b| {
            b.u16(id);
            b.prefixed(name.as_bytes());
            b.prefixed(encoding.as_bytes());
            b.prefixed(data);
        });
        self.chunk.extend_from_slice(&self.schema_records[start..]);
        id
    }

    /// Add a channel on `topic` with schema `schema_id`; returns its id.
    pub fn add_channel(&mut self, schema_id: u16, topic: &str, encoding: &str, metadata: &[(&str, &str)]) -> u16 {
        self.channel_counts.push(0);
        self.chunk_messages.push(Vec::new());
        let id = self.channel_counts.len() as u16;
        let start = self.channel_records.len();
        self.channel_records.record(op::CHANNEL, |b| {
            b.u16(id);
            b.u16(schema_id);
            b.prefixed(topic.as_bytes());
            b.prefixed(encoding.as_bytes());
            string_map(b, metadata);
        });
        self.chunk.extend_from_slice(&self.channel_records[start..]);
        id
    }

    /// The earliest and latest log time of the messages so far.
    pub fn bounds_ns(&self) -> Option<(u64, u64)> {
        self.chunk_bounds_ns.map(|chunk| widen(self.bounds_ns, chunk)).or(self.bounds_ns)
    }

    /// Messages of each channel so far (index = channel id - 1).
    pub fn channel_counts(&self) -> &[u64] {
        &self.channel_counts
    }

    /// Append a message of channel `channel` (an id from [`McapFile::add_channel`]); the chunk
    /// goes to the file when full. Its sequence number is its count on the channel.
    pub fn write_message(&mut self, channel: u16, log_time_ns: u64, data: &[u8]) -> std::io::Result<()> {
        let i = usize::from(channel) - 1;
        self.channel_counts[i] += 1;
        let sequence = self.channel_counts[i] as u32;
        self.chunk_messages[i].push((log_time_ns, self.chunk.len() as u64));
        let c = &mut self.chunk;
        c.push(op::MESSAGE);
        c.u64(22 + data.len() as u64);
        c.u16(channel);
        c.u32(sequence);
        c.u64(log_time_ns);
        c.u64(log_time_ns);
        c.extend_from_slice(data);
        self.chunk_bounds_ns = Some(widen(self.chunk_bounds_ns, (log_time_ns, log_time_ns)));
        if self.chunk.len() >= self.chunk_bytes {
            self.finish_chunk()?;
        }
        Ok(())
    }

    /// Write the chunk in progress (if it holds anything) and its message indexes, so that a
    /// reader of a killed recording finds everything up to here.
    pub fn finish_chunk(&mut self) -> std::io::Result<()> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let bounds = self.chunk_bounds_ns.take();
        if let Some(chunk) = bounds {
            self.bounds_ns = Some(widen(self.bounds_ns, chunk));
        }
        let (start_ns, end_ns) = bounds.unwrap_or((0, 0));
        let mut records_crc = crc32fast::Hasher::new();
        records_crc.update(&self.chunk);
        let size = self.chunk.len() as u64;
        let offset = self.position;
        let o = &mut self.out;
        o.push(op::CHUNK);
        o.u64(8 + 8 + 8 + 4 + 4 + 8 + size);
        o.u64(start_ns);
        o.u64(end_ns);
        o.u64(size);
        o.u32(records_crc.clone().finalize());
        o.prefixed(b"");
        o.u64(size);
        let header = o.len() as u64;
        self.file.write_all(o)?;
        self.file.write_all(&self.chunk)?;
        self.data_crc.update(o);
        self.data_crc.combine(&records_crc);
        o.clear();
        self.position += header + size;
        let length = self.position - offset;
        let mut message_indexes = Vec::new();
        for (i, entries) in self.chunk_messages.iter_mut().enumerate().filter(|(_, e)| !e.is_empty()) {
            let channel = (i + 1) as u16;
            message_indexes.push((channel, self.position + self.out.len() as u64));
            self.out.record(op::MESSAGE_INDEX, |b| {
                b.u16(channel);
                b.u32((entries.len() * 16) as u32);
                for &(t, at) in entries.iter() {
                    b.u64(t);
                    b.u64(at);
                }
            });
            entries.clear();
        }
        let message_index_length = self.out.len() as u64;
        self.write_out()?;
        self.chunk_indexes.push(ChunkIndex {
            start_ns,
            end_ns,
            offset,
            length,
            message_indexes,
            message_index_length,
            records_size: size,
        });
        self.chunk.clear();
        Ok(())
    }

    /// A metadata record (outside chunks, as the spec has it), indexed in the summary.
    pub fn write_metadata(&mut self, name: &str, entries: &[(&str, &str)]) -> std::io::Result<()> {
        self.finish_chunk()?;
        let offset = self.position;
        self.out.record(op::METADATA, |b| {
            b.prefixed(name.as_bytes());
            string_map(b, entries);
        });
        let length = self.out.len() as u64;
        self.write_out()?;
        self.metadata_indexes.push((offset, length, name.to_string()));
        Ok(())
    }

    /// Close the data section and write the summary, footer and closing magic.
    pub fn finish(mut self) -> std::io::Result<()> {
        self.finish_chunk()?;
        let data_crc = std::mem::take(&mut self.data_crc).finalize();
        self.out.record(op::DATA_END, |b| b.u32(data_crc));
        self.write_out()?;
        let summary_start = self.position;
        let s = &mut self.out;
        let mut groups = Vec::new();
        let mut group = |s: &Vec<u8>, opcode: u8, at: usize| {
            if s.len() > at {
                groups.push((opcode, summary_start + at as u64, (s.len() - at) as u64));
            }
        };
        s.extend_from_slice(&self.schema_records);
        group(s, op::SCHEMA, 0);
        let at = s.len();
        s.extend_from_slice(&self.channel_records);
        group(s, op::CHANNEL, at);
        let at = s.len();
        let (start_ns, end_ns) = self.bounds_ns.unwrap_or((0, 0));
        let counts = &self.channel_counts;
        s.record(op::STATISTICS, |b| {
            b.u64(counts.iter().sum());
            b.u16(self.schemas);
            b.u32(counts.len() as u32);
            b.u32(0); // attachments
            b.u32(self.metadata_indexes.len() as u32);
            b.u32(self.chunk_indexes.len() as u32);
            b.u64(start_ns);
            b.u64(end_ns);
            map(b, |b| {
                for (i, &n) in counts.iter().enumerate().filter(|(_, n)| **n > 0) {
                    b.u16((i + 1) as u16);
                    b.u64(n);
                }
            });
        });
        group(s, op::STATISTICS, at);
        let at = s.len();
        for c in &self.chunk_indexes {
            s.record(op::CHUNK_INDEX, |b| {
                b.u64(c.start_ns);
                b.u64(c.end_ns);
                b.u64(c.offset);
                b.u64(c.length);
                map(b, |b| {
                    for &(channel, offset) in &c.message_indexes {
                        b.u16(channel);
                        b.u64(offset);
                    }
                });
                b.u64(c.message_index_length);
                b.prefixed(b"");
                b.u64(c.records_size);
                b.u64(c.records_size);
            });
        }
        group(s, op::CHUNK_INDEX, at);
        let at = s.len();
        for (offset, length, name) in &self.metadata_indexes {
            s.record(op::METADATA_INDEX, |b| {
                b.u64(*offset);
                b.u64(*length);
                b.prefixed(name.as_bytes());
            });
        }
        group(s, op::METADATA_INDEX, at);
        let summary_offset_start = summary_start + s.len() as u64;
        for (opcode, start, length) in groups {
            s.record(op::SUMMARY_OFFSET, |b| {
                b.push(opcode);
                b.u64(start);
                b.u64(length);
            });
        }
        // The footer's CRC covers the summary and the footer up to the CRC itself.
        s.push(op::FOOTER);
        s.u64(20);
        s.u64(summary_start);
        s.u64(summary_offset_start);
        let summary_crc = crc32fast::hash(s);
        s.u32(summary_crc);
        s.extend_from_slice(MAGIC);
        self.file.write_all(s)?;
        self.file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Write `n` messages on two channels with `chunk_bytes` chunks; return the file's bytes.
    fn written(n: u64, chunk_bytes: usize) -> Vec<u8> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.mcap");
        let mut f = McapFile::create(File::create(&path).unwrap(), "ros2", "test", chunk_bytes).unwrap();
        let s = f.add_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data");
        let a = f.add_channel(s, "/a", "cdr", &[("k", "v")]);
        let b = f.add_channel(s, "/b", "cdr", &[]);
        for i in 0..n {
            let data = i.to_le_bytes();
            f.write_message(if i.is_multiple_of(3) { b } else { a }, 1_000 + 10 * i, &data[..1 + (i % 8) as usize])
                .unwrap();
        }
        f.write_metadata("rosbag2", &[("serialized_metadata", "x: 1")]).unwrap();
        f.finish().unwrap();
        std::fs::read(&path).unwrap()
    }

    /// The mcap crate's reader (nobody here wrote it) reads the file both ways: streamed record
    /// by record, and through the summary's chunk indexes and message indexes.
    #[test]
    fn the_mcap_crate_reads_what_is_written_linearly_and_by_index() {
        let n = 2000;
        let bytes = written(n, 4096);
        let streamed: Vec<_> = mcap::MessageStream::new(&bytes).unwrap().map(|m| m.unwrap()).collect();
        assert_eq!(streamed.len(), n as usize);
        for (i, m) in streamed.iter().enumerate() {
            let i = i as u64;
            assert_eq!(m.log_time, 1_000 + 10 * i);
            assert_eq!(m.channel.topic, if i.is_multiple_of(3) { "/b" } else { "/a" });
            assert_eq!(&*m.data, &i.to_le_bytes()[..1 + (i % 8) as usize]);
        }
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!((stats.message_count, stats.channel_count, stats.schema_count), (n, 2, 1));
        assert_eq!((stats.message_start_time, stats.message_end_time), (1_000, 1_000 + 10 * (n - 1)));
        assert_eq!(stats.channel_message_counts.values().sum::<u64>(), n);
        assert!(summary.chunk_indexes.len() > 5, "{} chunks", summary.chunk_indexes.len());
        let mut by_index = 0;
        for chunk in &summary.chunk_indexes {
            for (channel, entries) in summary.read_message_indexes(&bytes, chunk).unwrap() {
                for e in entries {
                    let m = summary.seek_message(&bytes, chunk, &e).unwrap();
                    assert_eq!((m.log_time, &m.channel.topic), (e.log_time, &channel.topic));
                    by_index += 1;
                }
            }
        }
        assert_eq!(by_index, n);
    }

    /// Every CRC, recomputed over the byte ranges the MCAP specification gives, at the offsets
    /// the mcap crate parsed from the summary (pymcap-cli `doctor` checks the same from Python).
    #[test]
    fn every_crc_covers_what_the_specification_says() {
        let bytes = written(500, 2048);
        let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
        let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        for c in &summary.chunk_indexes {
            // opcode, length, start, end, uncompressed size | CRC | compression "" | records length, records
            let at = c.chunk_start_offset as usize;
            let records = at + 1 + 8 + 8 + 8 + 8 + 4 + 4 + 8;
            assert_eq!(u64_at(records - 8), c.uncompressed_size);
            let crc = crc32fast::hash(&bytes[records..records + c.uncompressed_size as usize]);
            assert_eq!(u32_at(at + 33), crc, "chunk at {at}");
        }
        // Footer: opcode, length, summary start, summary offset start, summary CRC; then the magic.
        let footer = bytes.len() - 8 - (1 + 8 + 20);
        let summary_start = u64_at(footer + 9) as usize;
        assert_eq!(u32_at(footer + 25), crc32fast::hash(&bytes[summary_start..footer + 25]));
        // Data end, just before the summary: the CRC of everything from the magic on.
        let data_end = summary_start - (1 + 8 + 4);
        assert_eq!(bytes[data_end], op::DATA_END);
        assert_eq!(u32_at(data_end + 9), crc32fast::hash(&bytes[..data_end]));
    }

    #[test]
    fn a_file_without_messages_is_whole() {
        let bytes = written(0, 4096);
        assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count(), 0);
        let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
        assert_eq!(summary.stats.unwrap().message_count, 0);
        assert_eq!(summary.channels.len(), 2);
    }
}
