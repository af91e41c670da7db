//! Nothing lost, nothing silently wrong: a damaged bag is refused by every reader path and
//! named; `bag recover` keeps every intact chunk, leaves the damage out, keeps the original,
//! and its result passes the mcap crate's own CRC checks (an independent reader).

use std::path::{Path, PathBuf};
use std::process::Command;
use t2grid::bag::reader::{self, Contents};
use t2grid::bag::scan::{Mode, ScanError};
use t2grid::bag::{BagError, BagWriter};

/// A closed bag of `n` std_msgs/Float64 messages on two topics: several chunks.
fn bag(dir: &Path, n: u64) -> PathBuf {
    let bag = dir.join("bag");
    let mut w = BagWriter::create(&bag).unwrap();
    let a = w.add_topic("/a", "std_msgs/msg/Float64").unwrap();
    let b = w.add_topic("/b", "std_msgs/msg/Float64").unwrap();
    for k in 0..n {
        let mut cdr = vec![0, 1, 0, 0];
        cdr.extend_from_slice(&(k as f64 * 0.5).to_le_bytes());
        w.write_cdr(if k % 3 == 0 { b } else { a }, k * 100_000, &cdr).unwrap();
    }
    w.finish().unwrap();
    bag
}

fn mcap_of(bag: &Path) -> PathBuf {
    reader::mcap_file(bag).unwrap()
}

fn patch(file: &Path, at: u64, f: impl FnOnce(&mut [u8])) {
    let mut bytes = std::fs::read(file).unwrap();
    f(&mut bytes[at as usize..]);
    std::fs::write(file, bytes).unwrap();
}

fn damaged_chunk(err: BagError) -> Option<usize> {
    match err {
        BagError::Scan(ScanError::Damaged { damage, .. }) => damage.chunk,
        other => panic!("not a damage error: {other}"),
    }
}

/// Messages the mcap crate reads with chunk CRCs validated.
fn mcap_crate_count(file: &Path) -> usize {
    let bytes = std::fs::read(file).unwrap();
    let options = mcap::read::Options::ValidateChunkCrcs.into();
    let stream = mcap::MessageStream::new_with_options(&bytes, options).unwrap();
    stream.inspect(|m| assert!(m.is_ok(), "the mcap crate: {m:?}")).count()
}

fn t2grid(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_t2grid")).args(args).output().unwrap()
}

fn whole(bag: &Path) -> Contents {
    reader::read(bag).unwrap()
}

#[test]
fn a_whole_bag_reads_with_every_crc_verified() {
    let dir = tempfile::tempdir().unwrap();
    let bag = bag(dir.path(), 120_000);
    let c = whole(&bag);
    assert_eq!(c.messages.len(), 120_000);
    assert!(c.chunks.len() >= 5, "{} chunks", c.chunks.len());
    assert_eq!(c.crcs_verified, (true, true));
    assert!(c.damage.is_empty() && c.truncated.is_none());
    assert_eq!(mcap_crate_count(&mcap_of(&bag)), 120_000);
    let o = t2grid(&["bag", "info", bag.to_str().unwrap(), "--check"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("every chunk CRC verified; data section CRC verified"));
    let again = t2grid(&["bag", "recover", bag.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("nothing to recover"));
    assert!(!mcap_of(&bag).with_extension("mcap.orig").exists());
}

#[test]
fn a_flipped_payload_byte_or_crc_is_refused_by_info_export_and_replay_and_named() {
    let dir = tempfile::tempdir().unwrap();
    for what in ["payload", "crc"] {
        let bag = bag(&dir.path().join(what), 120_000);
        let chunk = whole(&bag).chunks[2];
        // A chunk record: opcode, length, start, end, size, CRC (at 33), compression, records (at 49).
        let at = if what == "crc" { chunk.offset + 33 } else { chunk.offset + 49 + 1000 };
        patch(&mcap_of(&bag), at, |b| b[0] ^= 0x5a);
        assert_eq!(damaged_chunk(reader::read(&bag).unwrap_err()), Some(2), "{what}");
        for args in [vec!["bag", "info"], vec!["bag", "export", "--csv", "/nonexistent/x"], vec!["bag", "replay"]] {
            let mut args = args.clone();
            args.insert(2, bag.to_str().unwrap());
            let o = t2grid(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains("chunk 2 at byte") && err.contains("CRC mismatch"), "{args:?}: {err}");
        }
        let skipped = reader::read_with(&bag, Mode::SkipDamaged).unwrap();
        assert_eq!(skipped.messages.len(), 120_000 - chunk.messages, "{what}");
        assert_eq!(skipped.damage.len(), 1);
        let o = t2grid(&["bag", "info", bag.to_str().unwrap(), "--skip-damaged"]);
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stderr).contains("skipped damaged data: chunk 2"));
    }
}

#[test]
fn recover_keeps_every_intact_chunk_and_the_original_and_refreshes_no_crc_over_damage() {
    let dir = tempfile::tempdir().unwrap();
    let bag = bag(dir.path(), 120_000);
    let before = whole(&bag);
    let chunk = before.chunks[2];
    let file = mcap_of(&bag);
    // The length of the chunk's first inner record, made absurd: the chunk's records no longer parse.
    patch(&file, chunk.offset + 50, |b| b[..8].copy_from_slice(&(1u64 << 40).to_le_bytes()));
    let original = std::fs::read(&file).unwrap();
    let o = t2grid(&["bag", "recover", bag.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("left out, damaged: chunk 2"), "{out}");
    let kept = 120_000 - chunk.messages;
    assert!(out.contains(&format!("rebuilt with {kept} messages")), "{out}");
    assert_eq!(std::fs::read(file.with_extension("mcap.orig")).unwrap(), original, "the original is kept");
    assert!(bag.join("metadata.yaml.orig").exists());
    let recovered = whole(&bag);
    assert_eq!(recovered.messages.len(), kept);
    assert_eq!(mcap_crate_count(&file), kept, "the mcap crate, CRCs validated");
    // Every kept message is the original's.
    let lost: Vec<_> = before.messages.iter().filter(|m| !recovered.messages.contains(m)).collect();
    assert_eq!(lost.len(), chunk.messages);
    assert!(!bag.join(".recovering").exists());
    // A second recovery would overwrite the backup: refused.
    patch(&file, whole(&bag).chunks[1].offset + 49 + 500, |b| b[0] ^= 1);
    let o = t2grid(&["bag", "recover", bag.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("never overwritten"));
}

#[test]
fn a_broken_chunk_length_or_a_garbage_record_between_chunks_is_passed_to_the_next_chunk() {
    let dir = tempfile::tempdir().unwrap();
    for what in ["length", "opcode"] {
        let bag = bag(&dir.path().join(what), 120_000);
        let c = whole(&bag);
        let (chunk, next) = (c.chunks[2], c.chunks[3]);
        patch(&mcap_of(&bag), chunk.offset, |b| match what {
            "length" => b[1..9].copy_from_slice(&12_345u64.to_le_bytes()),
            _ => b[0] = 0x7f,
        });
        assert!(reader::read(&bag).is_err(), "{what}");
        let skipped = reader::read_with(&bag, Mode::SkipDamaged).unwrap();
        assert_eq!(skipped.damage[0].resumed_at, Some(next.offset), "{what}: {:?}", skipped.damage);
        assert_eq!(skipped.messages.len(), 120_000 - chunk.messages, "{what}");
    }
}

#[test]
fn damage_outside_the_chunks_fails_the_data_section_crc() {
    let dir = tempfile::tempdir().unwrap();
    let bag = bag(dir.path(), 120_000);
    let c = whole(&bag);
    // The message indexes follow each chunk: a byte of the first one.
    let chunk0_end = c.chunks[1].offset - 20;
    patch(&mcap_of(&bag), chunk0_end, |b| b[0] ^= 0xff);
    let err = reader::read(&bag).unwrap_err();
    assert!(err.to_string().contains("data section's CRC"), "{err}");
    assert_eq!(damaged_chunk(err), None);
}

#[test]
fn a_killed_recording_reads_to_its_last_chunk_and_recovers_beside_the_original() {
    let dir = tempfile::tempdir().unwrap();
    let bag = bag(dir.path(), 120_000);
    let c = whole(&bag);
    let last = *c.chunks.last().unwrap();
    let file = mcap_of(&bag);
    let mut bytes = std::fs::read(&file).unwrap();
    bytes.truncate(last.offset as usize + 5000);
    std::fs::write(&file, &bytes).unwrap();
    let cut = reader::read(&bag).unwrap();
    assert!(cut.truncated.is_some() && cut.damage.is_empty());
    assert_eq!(cut.messages.len(), 120_000 - last.messages);
    let r = reader::recover(&bag).unwrap().unwrap();
    assert_eq!(r.messages as usize, 120_000 - last.messages);
    assert_eq!(std::fs::read(file.with_extension("mcap.orig")).unwrap(), bytes);
    assert_eq!(whole(&bag).truncated, None);
}
