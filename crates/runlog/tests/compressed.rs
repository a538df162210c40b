//! Logs whose chunks are compressed (`zstd`, `lz4`), as `mcap compress` leaves them: every read
//! path (the strict walk, the indexed read, `ChunkStream`, `recover`) gives what it gives for the
//! uncompressed original, and a damaged compressed chunk — bit flips in its payload, a lying
//! `uncompressed_size`, an unknown compression — is a clean error at the chunk's byte offset.

mod common;
#[path = "common/compress.rs"]
mod compress;

use common::read_back::{messages, project, streamed};
use common::synthetic::{self, FRAMES_PER_S};
use compress::{chunks, compressed_copy};
use cornerbot_runlog::{recover, ChunkStream, LogReader, Problem, ReadError};

const COMPRESSIONS: [&str; 2] = ["zstd", "lz4"];

/// A 4 s synthetic recorder log (frames, commands, views, corners, metadata, attachment).
fn original() -> Vec<u8> {
    synthetic::run_bytes(11, 4 * FRAMES_PER_S).0
}

fn metadata(log: &LogReader) -> Vec<(String, Vec<(String, String)>)> {
    log.metadata()
        .iter()
        .map(|m| (m.name.clone(), m.entries.clone().into_iter().collect()))
        .collect()
}

#[test]
fn compressed_copies_read_exactly_as_the_original() {
    let bytes = original();
    let orig = LogReader::from_bytes("orig.mcap", bytes.clone()).unwrap();
    let orig_path = common::temp_path("compressed-orig.mcap");
    std::fs::write(&orig_path, &bytes).unwrap();
    for c in COMPRESSIONS {
        let copy = compressed_copy(&bytes, c);
        assert!(
            copy.len() * 3 < bytes.len(),
            "{c}: {} of {}",
            copy.len(),
            bytes.len()
        );
        let log =
            LogReader::from_bytes("copy.mcap", copy.clone()).unwrap_or_else(|e| panic!("{c}: {e}"));
        assert_eq!(messages(&log, |_| true), messages(&orig, |_| true), "{c}");
        assert_eq!(metadata(&log), metadata(&orig), "{c}");
        assert_eq!(log.attachments(), orig.attachments(), "{c}");
        assert_eq!(log.channels(), orig.channels(), "{c}");
        assert_eq!(log.chunk_count(), orig.chunk_count(), "{c}");
        assert_eq!(
            log.chunk_compressions().get(c).copied(),
            Some(orig.chunk_count()),
            "{c}"
        );
        assert_eq!(log.frames().count(), orig.frames().count());
        let summary = log.summary();
        assert_eq!(summary.chunk_compressions.len(), 1);
        assert!(
            summary.to_string().contains(&format!("chunks, {c})")),
            "{summary}"
        );
        assert!(orig.summary().to_string().contains("chunks, uncompressed)"));

        // The indexed read and the stream: the same messages as from the original.
        let path = common::temp_path(&format!("compressed-{c}.mcap"));
        std::fs::write(&path, &copy).unwrap();
        let indexed = LogReader::open_channels(&path, project).unwrap();
        assert!(indexed.error.is_none(), "{c}: {:?}", indexed.error);
        assert!(
            indexed.log.chunk_count() < orig.chunk_count(),
            "read through the index"
        );
        assert_eq!(messages(&indexed.log, project), messages(&orig, project));
        let (got, finished) = streamed(&path);
        assert!(finished, "{c}: stream's pass accepted");
        assert_eq!(got, streamed(&orig_path).0, "{c}");
    }
}

#[test]
fn a_truncated_compressed_log_is_recovered_with_every_complete_chunk() {
    let bytes = original();
    for c in COMPRESSIONS {
        let copy = compressed_copy(&bytes, c);
        let at = chunks(&copy);
        // Cut in the middle of a chunk past the first few.
        let k = at.len() / 2;
        let (p, n) = at[k].payload;
        let cut = &copy[..p + n / 2];
        let report = cornerbot_runlog::recover::recover_bytes(cut).unwrap().1;
        assert_eq!(report.chunks_recovered as usize, k, "{c}");
        // The original cut right after its chunk k − 1 holds the same messages.
        let orig_at = chunks(&bytes)[k - 1];
        let end = orig_at.payload.0 + orig_at.payload.1;
        let expect = LogReader::from_bytes_partial("o.mcap", bytes[..end].to_vec()).unwrap();
        let input = common::temp_path(&format!("cut-{c}.mcap"));
        let output = common::temp_path(&format!("cut-{c}.recovered.mcap"));
        std::fs::write(&input, cut).unwrap();
        let report = recover(&input, &output).unwrap();
        assert_eq!(report.messages_recovered, expect.log.message_count());
        let got = LogReader::open(&output).unwrap();
        assert_eq!(messages(&got, |_| true), messages(&expect.log, |_| true));
        // The recovered file is written uncompressed.
        assert_eq!(got.chunk_compressions().keys().collect::<Vec<_>>(), [""]);
    }
}

/// Every read path on `bad`: no panic; the strict read's error, if any.
fn every_path(bad: &[u8], name: &str) -> Option<ReadError> {
    let path = common::temp_path(name);
    std::fs::write(&path, bad).unwrap();
    let _ = LogReader::open_channels(&path, project);
    if let Some(mut s) = ChunkStream::open(&path, project) {
        for i in 0..s.chunk_count() {
            let _ = s.chunk(i, |_| {});
        }
        let _ = s.finish();
    }
    let _ = cornerbot_runlog::recover::recover_bytes(bad);
    LogReader::from_bytes(name, bad.to_vec()).err()
}

fn damage(e: &ReadError) -> (u64, String) {
    match e {
        ReadError::Damaged { damage, .. } => (damage.offset, damage.problem.to_string()),
        other => panic!("not damage: {other}"),
    }
}

#[test]
fn bit_flips_in_a_compressed_payload_are_damage_at_the_chunk() {
    let bytes = original();
    let orig = LogReader::from_bytes("orig.mcap", bytes.clone()).unwrap();
    for c in COMPRESSIONS {
        let copy = compressed_copy(&bytes, c);
        let all = chunks(&copy);
        let chunk = all[all.len() / 2];
        let (p, n) = chunk.payload;
        let mut seen = 0;
        for i in (p..p + n).step_by((n / 150).max(1)) {
            let mut bad = copy.clone();
            bad[i] ^= 1 << (i % 8);
            match every_path(&bad, &format!("flip-{c}.mcap")) {
                None => {
                    // A flip the format does not see must change nothing read.
                    let log = LogReader::from_bytes("f.mcap", bad).unwrap();
                    assert_eq!(messages(&log, |_| true), messages(&orig, |_| true));
                }
                Some(e) => {
                    let (offset, problem) = damage(&e);
                    assert_eq!(offset, chunk.offset as u64, "{c} flip at {i}: {problem}");
                    assert!(problem.contains(c), "{c} flip at {i}: {problem}");
                    seen += 1;
                }
            }
        }
        assert!(seen > 100, "{c}: {seen} flips seen");
        // `recover` loses only the damaged chunk.
        let mut bad = copy.clone();
        bad[p + n / 2] ^= 0x10;
        let (_, report) = cornerbot_runlog::recover::recover_bytes(&bad).unwrap();
        assert_eq!(report.chunks_recovered as usize, all.len() - 1, "{c}");
    }
}

#[test]
fn a_lying_uncompressed_size_is_a_clean_error() {
    let bytes = original();
    for c in COMPRESSIONS {
        let copy = compressed_copy(&bytes, c);
        let chunk = chunks(&copy)[1];
        let at = chunk.uncompressed_size;
        let size = u64::from_le_bytes(copy[at..at + 8].try_into().unwrap());
        for (lie, says) in [
            (u64::MAX, "above the 256 MiB"),
            (1 << 40, "above the 256 MiB"),
            (
                size + 1,
                &format!(
                    "decodes to {size} bytes, uncompressed_size says {}",
                    size + 1
                ),
            ),
            (
                size - 1,
                &format!("decodes to more bytes, uncompressed_size says {}", size - 1),
            ),
        ] {
            let mut bad = copy.clone();
            bad[at..at + 8].copy_from_slice(&lie.to_le_bytes());
            let e = every_path(&bad, &format!("size-{c}.mcap")).expect("an error");
            let (offset, problem) = damage(&e);
            assert_eq!(offset, chunk.offset as u64, "{c} {lie}");
            assert!(
                problem.contains(says) && problem.contains(c),
                "{c} {lie}: {problem}"
            );
        }
    }
}

#[test]
fn an_unknown_compression_lists_what_is_read() {
    let bytes = original();
    for c in COMPRESSIONS {
        let copy = compressed_copy(&bytes, c);
        let chunk = chunks(&copy)[0];
        let mut bad = copy.clone();
        // Same length: `zstd` → `zstx`, `lz4` → `lz5`.
        bad[chunk.compression + c.len() - 1] += 1;
        let e = every_path(&bad, &format!("name-{c}.mcap")).expect("an error");
        let ReadError::Damaged { damage, .. } = &e else {
            panic!("{e}");
        };
        assert_eq!(damage.offset, chunk.offset as u64);
        assert!(matches!(damage.problem, Problem::Unsupported(_)), "{e}");
        let text = e.to_string();
        assert!(text.contains("`zstd` or `lz4`"), "{text}");
    }
}

#[test]
fn damage_inside_the_decompressed_records_names_both_offsets() {
    // A chunk whose compressed records decode, CRC 0 (unchecked), but end inside a record.
    let bytes = original();
    let copy = compressed_copy(&bytes, "zstd");
    let chunk = chunks(&copy)[0];
    let body = chunk.offset + 9;
    let size = u64::from_le_bytes(copy[body + 16..body + 24].try_into().unwrap()) as usize;
    let records = {
        let (p, n) = chunk.payload;
        let mut out = Vec::new();
        let mut d = ruzstd::decoding::StreamingDecoder::new(&copy[p..p + n]).unwrap();
        std::io::Read::read_to_end(&mut d, &mut out).unwrap();
        out
    };
    assert_eq!(records.len(), size);
    let short = &records[..size - 3];
    let packed = compress::compress("zstd", short);
    let mut b = copy[body..body + 16].to_vec();
    b.extend_from_slice(&(short.len() as u64).to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    b.extend_from_slice(&4u32.to_le_bytes());
    b.extend_from_slice(b"zstd");
    b.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    b.extend_from_slice(&packed);
    let mut bad = copy[..chunk.offset].to_vec();
    bad.push(0x06);
    bad.extend_from_slice(&(b.len() as u64).to_le_bytes());
    bad.extend_from_slice(&b);
    let e = every_path(&bad, "inner.mcap").expect("an error");
    let (offset, problem) = damage(&e);
    assert_eq!(offset, chunk.offset as u64);
    assert!(
        problem.contains("runs past the end of its chunk")
            && problem.contains("of the chunk's zstd-decompressed records"),
        "{problem}"
    );
}
