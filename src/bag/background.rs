//! A [`BagWriter`] on its own thread. The caller only serializes (into a batch buffer, no
//! allocation per message); the MCAP chunking, indexing and file writes - most of a message's
//! recording cost - run on the other core. Batches go over a bounded channel (back-pressure keeps
//! memory bounded when the disk is slower than the run) and come back empty for reuse.
//!
//! A batch leaves when it is full or, checked every few messages, when it is older than
//! [`BATCH_AGE`], so a slow stream still reaches the file (and its once-a-second flush) soon; a
//! killed process loses at most the batches in flight besides the unflushed chunk.

use super::metadata::Metadata;
use super::writer::{append_cdr, BagWriter, TopicId};
use super::BagError;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Bytes of CDR a batch collects before it is sent.
const BATCH_BYTES: usize = 256 * 1024;
/// The longest a message waits in a batch (checked every [`AGE_CHECK_EVERY`] messages).
pub const BATCH_AGE: Duration = Duration::from_millis(200);
const AGE_CHECK_EVERY: usize = 32;
/// Batches in flight before the caller waits for the writer.
const IN_FLIGHT: usize = 4;

/// Messages back to back: CDR bytes, and per message its topic, log time and end offset.
struct Batch {
    bytes: Vec<u8>,
    index: Vec<(TopicId, u64, usize)>,
}

impl Batch {
    /// Room for a full batch of small messages, so that filling it never reallocates.
    fn new() -> Self {
        Self { bytes: Vec::with_capacity(BATCH_BYTES + 4096), index: Vec::with_capacity(BATCH_BYTES / 32) }
    }
}

/// A bag written on a background thread. Topics are added before the thread starts
/// ([`BackgroundWriter::new`] takes a writer that has them). Dropping it without
/// [`BackgroundWriter::finish`] still closes the bag properly.
pub struct BackgroundWriter {
    dir: PathBuf,
    batch: Batch,
    /// When the batch in progress was begun (at the last send).
    batch_started: Instant,
    to_writer: Option<SyncSender<Batch>>,
    spare: Receiver<Batch>,
    thread: Option<JoinHandle<Result<Metadata, BagError>>>,
    /// Set by the thread at its first write error: the run can stop at once instead of
    /// finding out when it closes the bag.
    failed: Arc<AtomicBool>,
}

impl BackgroundWriter {
    /// Move `writer` onto its own thread.
    pub fn new(writer: BagWriter) -> Result<Self, BagError> {
        let dir = writer.dir().to_path_buf();
        let (to_writer, batches) = mpsc::sync_channel::<Batch>(IN_FLIGHT);
        let (give_back, spare) = mpsc::sync_channel::<Batch>(IN_FLIGHT + 1);
        for _ in 0..IN_FLIGHT {
            let _ = give_back.try_send(Batch::new());
        }
        let failed = Arc::new(AtomicBool::new(false));
        let failed_in_thread = failed.clone();
        let thread = std::thread::Builder::new()
            .name("bag writer".into())
            .spawn(move || write_batches(writer, batches, give_back, &failed_in_thread))
            .map_err(|e| BagError::io(&dir, e))?;
        Ok(Self {
            dir,
            batch: Batch::new(),
            batch_started: Instant::now(),
            to_writer: Some(to_writer),
            spare,
            thread: Some(thread),
            failed,
        })
    }

    /// Whether a write has failed (a full disk): what is written from then on is lost, and
    /// [`BackgroundWriter::finish`] returns the error.
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Serialize `msg` (little-endian CDR with its encapsulation header) as the next message
    /// of `topic`, logged at `log_time_ns`.
    pub fn write<M: Serialize>(&mut self, topic: TopicId, log_time_ns: u64, msg: &M) -> Result<(), BagError> {
        let bytes = &mut self.batch.bytes;
        append_cdr(msg, bytes)?;
        self.batch.index.push((topic, log_time_ns, bytes.len()));
        let n = self.batch.index.len();
        if bytes.len() >= BATCH_BYTES
            || (n.is_multiple_of(AGE_CHECK_EVERY) && self.batch_started.elapsed() >= BATCH_AGE)
        {
            self.send();
        }
        Ok(())
    }

    fn send(&mut self) {
        if self.batch.index.is_empty() {
            return;
        }
        let next = self.spare.try_recv().unwrap_or_else(|_| Batch::new());
        let full = std::mem::replace(&mut self.batch, next);
        if let Some(tx) = &self.to_writer {
            // A closed channel means the writer thread ended; `finish` reports why.
            let _ = tx.send(full);
        }
        self.batch_started = Instant::now();
    }

    /// Send what is left, let the thread close the bag, and return its metadata or the first
    /// error the thread met.
    pub fn finish(mut self) -> Result<Metadata, BagError> {
        self.close()
    }

    fn close(&mut self) -> Result<Metadata, BagError> {
        self.send();
        self.to_writer = None;
        let thread = self
            .thread
            .take()
            .ok_or_else(|| BagError::NotABag { path: self.dir.clone(), message: "closed twice".into() })?;
        thread.join().unwrap_or_else(|_| {
            Err(BagError::NotABag { path: self.dir.clone(), message: "the bag writer thread panicked".into() })
        })
    }
}

impl Drop for BackgroundWriter {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let _ = self.close();
        }
    }
}

/// The writer thread: every message of every batch into the bag, then close it. After an error
/// the rest is drained unwritten and the error is the result.
fn write_batches(
    mut writer: BagWriter,
    batches: Receiver<Batch>,
    give_back: SyncSender<Batch>,
    failed: &AtomicBool,
) -> Result<Metadata, BagError> {
    let mut error = None;
    for mut batch in batches {
        if error.is_none() {
            let mut start = 0;
            for &(topic, log_time_ns, end) in &batch.index {
                if let Err(e) = writer.write_cdr(topic, log_time_ns, &batch.bytes[start..end]) {
                    error = Some(e);
                    failed.store(true, Ordering::Relaxed);
                    break;
                }
                start = end;
            }
        }
        batch.bytes.clear();
        batch.index.clear();
        let _ = give_back.try_send(batch);
    }
    let metadata = writer.finish();
    match error {
        Some(e) => Err(e),
        None => metadata,
    }
}
