//! A verifying scan of an MCAP file's data section, record by record (MCAP specification,
//! "Records"), as a doctor reads it: every chunk's CRC, the data section's CRC at Data End and
//! the summary's CRC in the footer are checked where the writer set them (a CRC of 0 means "not
//! computed"). A damaged chunk is either an error that names it ([`Mode::Strict`], what every
//! reader does by default), or skipped with a record of what was lost, the scan resuming at the
//! next intact chunk ([`Mode::SkipDamaged`], what `bag recover` does). A file that ends in the
//! middle of a record - a recorder that was killed - is not damage: what precedes it is read.
//!
//! Chunks must be uncompressed (t2grid writes them so; so does rosbag2 by default).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

use super::mcap_file::{op, MAGIC};

/// Whether a damaged chunk stops the scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A damaged chunk or section is an error ([`ScanError::Damaged`]).
    Strict,
    /// A damaged chunk is skipped, the scan resumes at the next intact chunk, and the loss is
    /// recorded in [`Scan::damage`].
    SkipDamaged,
}

/// The file is not one this scan can read, or (strict) it is damaged.
#[derive(Debug, Error)]
pub enum ScanError {
    /// No MCAP magic at the start.
    #[error("{path}: not an MCAP file (no magic bytes)")]
    NotMcap {
        /// The file.
        path: PathBuf,
    },
    /// A chunk is compressed.
    #[error("{path}: the chunk at byte {offset} is compressed ({compression}); t2grid reads uncompressed chunks")]
    Compressed {
        /// The file.
        path: PathBuf,
        /// Where the chunk starts.
        offset: u64,
        /// Its compression.
        compression: String,
    },
    /// Something failed its check.
    #[error("{path}: {damage}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What, and where.
        damage: Damage,
    },
}

/// A damaged part of the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// Which chunk (0: the first of the file), when the damage is a chunk's; `None` for a part
    /// between chunks or a section.
    pub chunk: Option<usize>,
    /// Where the damaged part starts [byte].
    pub offset: u64,
    /// Where the scan resumed [byte] (`None`: at no later chunk).
    pub resumed_at: Option<u64>,
    /// The log-time range the damaged chunk's header gives [ns], when it is readable.
    pub time_range_ns: Option<(u64, u64)>,
    /// What failed.
    pub what: String,
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.chunk {
            Some(k) => write!(f, "chunk {k} at byte {}: {}", self.offset, self.what)?,
            None => write!(f, "at byte {}: {}", self.offset, self.what)?,
        }
        if let Some((a, b)) = self.time_range_ns {
            write!(f, " (messages logged {:.6}-{:.6} s)", a as f64 * 1e-9, b as f64 * 1e-9)?;
        }
        if let Some(at) = self.resumed_at {
            write!(f, "; read on from byte {at}")?;
        }
        Ok(())
    }
}

/// A message record as it is in the file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// Channel id.
    pub channel: u16,
    /// Log time [ns].
    pub log_time_ns: u64,
    /// The payload.
    pub data: Vec<u8>,
}

/// A channel record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// Its schema's name (`pkg/msg/Type`), empty without a schema.
    pub schema_name: String,
}

/// One chunk that was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkInfo {
    /// Where it starts [byte].
    pub offset: u64,
    /// Messages in it.
    pub messages: usize,
}

/// What a scan found.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Scan {
    /// Channels in the order their records came.
    pub channels: Vec<Channel>,
    /// Every message read, in file order.
    pub messages: Vec<Message>,
    /// The chunks read (intact ones).
    pub chunks: Vec<ChunkInfo>,
    /// What was damaged and skipped ([`Mode::SkipDamaged`]; empty in a strict scan that succeeded).
    pub damage: Vec<Damage>,
    /// `Some(reason)` when the file ends before its Data End record (or before its footer).
    pub truncated: Option<String>,
    /// The data section's CRC was set and checked against the file.
    pub data_crc_checked: bool,
    /// The summary section's CRC was set and checked.
    pub summary_crc_checked: bool,
}

/// Little-endian reads within a slice; `None` past its end.
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Cursor<'a> {
    fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len())?;
        let s = &self.b[self.at..end];
        self.at = end;
        Some(s)
    }
    fn u16(&mut self) -> Option<u16> {
        self.take(2).map(|s| u16::from_le_bytes([s[0], s[1]]))
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4).map(|s| u32::from_le_bytes(s.try_into().unwrap_or_default()))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8).map(|s| u64::from_le_bytes(s.try_into().unwrap_or_default()))
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).ok().map(str::to_string)
    }
    fn rest(&mut self) -> &'a [u8] {
        let s = &self.b[self.at..];
        self.at = self.b.len();
        s
    }
}

/// A top-level record: opcode, body, where the next one starts. `None` when the file ends
/// inside it.
fn record_at(bytes: &[u8], at: usize) -> Option<(u8, &[u8], usize)> {
    let mut c = Cursor::new(bytes.get(at..)?);
    let opcode = *c.take(1)?.first()?;
    let len = usize::try_from(c.u64()?).ok()?;
    let body = c.take(len)?;
    Some((opcode, body, at + 9 + len))
}

/// A chunk's header and records, its CRC checked. `Err` says what is wrong with it.
struct ChunkBody<'a> {
    start_ns: u64,
    end_ns: u64,
    records: &'a [u8],
}

fn chunk_body<'a>(body: &'a [u8], path: &Path, offset: usize) -> Result<Result<ChunkBody<'a>, String>, ScanError> {
    let mut c = Cursor::new(body);
    let parsed = (|| {
        let start_ns = c.u64()?;
        let end_ns = c.u64()?;
        let size = c.u64()?;
        let crc = c.u32()?;
        let compression = c.string()?;
        let len = c.u64()?;
        let records = c.take(usize::try_from(len).ok()?)?;
        Some((start_ns, end_ns, size, crc, compression, records))
    })();
    let Some((start_ns, end_ns, size, crc, compression, records)) = parsed else {
        return Ok(Err("its header does not parse".into()));
    };
    if !compression.is_empty() {
        return Err(ScanError::Compressed { path: path.to_path_buf(), offset: offset as u64, compression });
    }
    if size != records.len() as u64 {
        return Ok(Err(format!("uncompressed size {size} but {} bytes of records", records.len())));
    }
    if crc != 0 {
        let actual = crc32fast::hash(records);
        if actual != crc {
            return Ok(Err(format!("CRC mismatch: recorded {crc:#010x}, computed {actual:#010x}")));
        }
    }
    Ok(Ok(ChunkBody { start_ns, end_ns, records }))
}

/// The next offset after `from` where an intact chunk starts, if any.
fn next_intact_chunk(bytes: &[u8], from: usize, path: &Path) -> Option<usize> {
    (from..bytes.len())
        .filter(|&i| bytes[i] == op::CHUNK)
        .find(|&i| record_at(bytes, i).is_some_and(|(_, body, _)| chunk_body(body, path, i).is_ok_and(|r| r.is_ok())))
}

/// Read the schema, channel and message records of `records` into `scan`; `Err` says what failed.
fn read_records(records: &[u8], schemas: &mut BTreeMap<u16, String>, scan: &mut Scan) -> Result<usize, String> {
    let mut at = 0;
    let mut messages = 0;
    while at < records.len() {
        let (opcode, body, next) =
            record_at(records, at).ok_or_else(|| format!("a record at byte {at} of the records runs past them"))?;
        let mut c = Cursor::new(body);
        let bad = |what: &str| format!("a {what} record at byte {at} of the records does not parse");
        match opcode {
            op::SCHEMA => {
                let id = c.u16().ok_or_else(|| bad("schema"))?;
                let name = c.string().ok_or_else(|| bad("schema"))?;
                schemas.insert(id, name);
            }
            op::CHANNEL => {
                let (id, schema) = (c.u16().ok_or_else(|| bad("channel"))?, c.u16().ok_or_else(|| bad("channel"))?);
                let topic = c.string().ok_or_else(|| bad("channel"))?;
                if !scan.channels.iter().any(|ch| ch.id == id) {
                    let schema_name = schemas.get(&schema).cloned().unwrap_or_default();
                    scan.channels.push(Channel { id, topic, schema_name });
                }
            }
            op::MESSAGE => {
                let channel = c.u16().ok_or_else(|| bad("message"))?;
                let _sequence = c.u32().ok_or_else(|| bad("message"))?;
                let log_time_ns = c.u64().ok_or_else(|| bad("message"))?;
                let _publish_time = c.u64().ok_or_else(|| bad("message"))?;
                scan.messages.push(Message { channel, log_time_ns, data: c.rest().to_vec() });
                messages += 1;
            }
            _ => {}
        }
        at = next;
    }
    Ok(messages)
}

/// Scan `bytes`, the content of MCAP file `path`.
pub fn scan(bytes: &[u8], path: &Path, mode: Mode) -> Result<Scan, ScanError> {
    if !bytes.starts_with(MAGIC) {
        return Err(ScanError::NotMcap { path: path.to_path_buf() });
    }
    let mut scan = Scan::default();
    let mut schemas = BTreeMap::new();
    let damaged = |scan: &mut Scan, damage: Damage| report(scan, damage, path, mode);
    let mut at = MAGIC.len();
    let mut chunk_number = 0;
    loop {
        let Some((opcode, body, next)) = record_at(bytes, at) else {
            // A record that runs past the end: a killed recorder, unless an intact chunk follows.
            match next_intact_chunk(bytes, at + 1, path) {
                Some(resume) => {
                    let what = "a record's length runs past the end of the file".into();
                    let d = Damage {
                        chunk: None,
                        offset: at as u64,
                        resumed_at: Some(resume as u64),
                        time_range_ns: None,
                        what,
                    };
                    damaged(&mut scan, d)?;
                    at = resume;
                    continue;
                }
                None => {
                    let what = if at >= bytes.len() { "no Data End record" } else { "ended in the middle of a record" };
                    scan.truncated = Some(format!("the file {what} (byte {at} of {})", bytes.len()));
                    return Ok(scan);
                }
            }
        };
        match opcode {
            op::CHUNK => {
                let result = chunk_body(body, path, at)?;
                let outcome = result.and_then(|chunk| {
                    let (start, end) = (chunk.start_ns, chunk.end_ns);
                    let (channels, messages) = (scan.channels.len(), scan.messages.len());
                    read_records(chunk.records, &mut schemas, &mut scan).map_err(|what| {
                        scan.channels.truncate(channels);
                        scan.messages.truncate(messages);
                        format!("{what} (messages logged {:.6}-{:.6} s)", start as f64 * 1e-9, end as f64 * 1e-9)
                    })
                });
                match outcome {
                    Ok(messages) => scan.chunks.push(ChunkInfo { offset: at as u64, messages }),
                    Err(what) => {
                        let resume = next_intact_chunk(bytes, next.min(bytes.len()), path)
                            .or_else(|| next_intact_chunk(bytes, at + 1, path));
                        let time_range_ns = {
                            let mut c = Cursor::new(body);
                            c.u64().zip(c.u64())
                        };
                        let d = Damage {
                            chunk: Some(chunk_number),
                            offset: at as u64,
                            resumed_at: resume.map(|r| r as u64),
                            time_range_ns,
                            what,
                        };
                        damaged(&mut scan, d)?;
                        chunk_number += 1;
                        match resume_or_end(&mut scan, resume, at) {
                            Some(r) => {
                                at = r;
                                continue;
                            }
                            None => return Ok(scan),
                        }
                    }
                }
                chunk_number += 1;
            }
            op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                let whole = &bytes[at..next];
                if let Err(what) = read_records(whole, &mut schemas, &mut scan) {
                    let d = Damage { chunk: None, offset: at as u64, resumed_at: None, time_range_ns: None, what };
                    damaged(&mut scan, d)?;
                }
            }
            op::DATA_END => {
                let crc = Cursor::new(body).u32().unwrap_or(0);
                if crc != 0 && scan.damage.is_empty() {
                    let actual = crc32fast::hash(&bytes[..at]);
                    if actual != crc {
                        let what = format!(
                            "the data section's CRC does not match (recorded {crc:#010x}, computed {actual:#010x}): damage outside the chunks (an index or the header)"
                        );
                        let d = Damage { chunk: None, offset: 0, resumed_at: None, time_range_ns: None, what };
                        damaged(&mut scan, d)?;
                    }
                    scan.data_crc_checked = true;
                }
                check_summary(bytes, next, path, &mut scan, mode)?;
                return Ok(scan);
            }
            o if o > op::LAST || o == 0 => {
                // Not a record of the specification: damage between chunks; find the next chunk.
                let resume = next_intact_chunk(bytes, at + 1, path);
                let what = format!("opcode {o:#04x} is no MCAP record");
                let d = Damage {
                    chunk: None,
                    offset: at as u64,
                    resumed_at: resume.map(|r| r as u64),
                    time_range_ns: None,
                    what,
                };
                damaged(&mut scan, d)?;
                match resume_or_end(&mut scan, resume, at) {
                    Some(r) => {
                        at = r;
                        continue;
                    }
                    None => return Ok(scan),
                }
            }
            _ => {}
        }
        at = next;
    }
}

/// A damaged part: the scan's error ([`Mode::Strict`]) or a record of what it skipped.
fn report(scan: &mut Scan, damage: Damage, path: &Path, mode: Mode) -> Result<(), ScanError> {
    match mode {
        Mode::Strict => Err(ScanError::Damaged { path: path.to_path_buf(), damage }),
        Mode::SkipDamaged => {
            scan.damage.push(damage);
            Ok(())
        }
    }
}

/// Where a scan goes on after damage at byte `at`: the intact chunk at `resume`, or with none
/// the end, said in [`Scan::truncated`].
fn resume_or_end(scan: &mut Scan, resume: Option<usize>, at: usize) -> Option<usize> {
    if resume.is_none() {
        scan.truncated = Some(format!("nothing intact after the damage at byte {at}"));
    }
    resume
}

/// The footer's summary CRC, over the summary section and the footer up to the CRC.
fn check_summary(
    bytes: &[u8],
    summary_start: usize,
    path: &Path,
    scan: &mut Scan,
    mode: Mode,
) -> Result<(), ScanError> {
    // Footer: opcode, length 20, summary_start u64, summary_offset_start u64, summary_crc u32; then the magic.
    let Some(footer) = bytes.len().checked_sub(MAGIC.len() + 29) else {
        scan.truncated = Some("no footer".into());
        return Ok(());
    };
    if bytes[footer] != op::FOOTER || !bytes.ends_with(MAGIC) {
        scan.truncated = Some("no footer (the recorder did not close the bag)".into());
        return Ok(());
    }
    let mut c = Cursor::new(&bytes[footer + 9..]);
    let (Some(start), Some(_), Some(crc)) = (c.u64(), c.u64(), c.u32()) else { return Ok(()) };
    let from = if start == 0 { footer } else { usize::try_from(start).unwrap_or(usize::MAX) };
    if crc == 0 || from > footer || from < summary_start.min(footer) {
        return Ok(());
    }
    let actual = crc32fast::hash(&bytes[from..footer + 25]);
    if actual != crc {
        let what = format!("the summary section's CRC does not match (recorded {crc:#010x}, computed {actual:#010x})");
        let damage = Damage { chunk: None, offset: from as u64, resumed_at: None, time_range_ns: None, what };
        report(scan, damage, path, mode)?;
    }
    scan.summary_crc_checked = true;
    Ok(())
}
