//! One damaged chunk costs `recover` that chunk's messages and nothing else — including the first
//! chunk, which holds the channel definitions every later chunk relies on — and one damaged
//! attachment costs only that attachment. Before, a single flipped bit in the first chunk (an
//! 18 MB log's byte 47 onwards) made `recover` keep nothing, and the metadata and attachments
//! just after any damaged chunk or attachment were lost with it.

mod common;

use common::layout::{records, MAGIC_LEN};
use common::synthetic;
use cornerbot_runlog::recover::{recover_bytes, RecoverError};
use cornerbot_runlog::LogReader;

const CHUNK: u8 = 0x06;
const CHANNEL: u8 = 0x04;
const MESSAGE: u8 = 0x05;

/// Where the summary starts (the footer's `summary_start`).
fn summary_start(b: &[u8]) -> usize {
    let footer = b.len() - MAGIC_LEN - 29;
    u64::from_le_bytes(b[footer + 9..footer + 17].try_into().unwrap()) as usize
}

/// The data section's chunks: offset, records range, messages and channel records inside.
struct Chunk {
    records: std::ops::Range<usize>,
    messages: u64,
    channels: u32,
}

fn chunks(b: &[u8]) -> Vec<Chunk> {
    records(b, MAGIC_LEN, summary_start(b))
        .into_iter()
        .filter(|r| r.1 == CHUNK)
        .map(|(_, _, body)| {
            // Uncompressed chunk: 8 + 8 + 8 + 4 bytes of fields, an empty compression name (4),
            // the records' length (8), then the records.
            let at = body.start + 40;
            let inner = records(b, at, body.end);
            Chunk {
                records: at..body.end,
                messages: inner.iter().filter(|r| r.1 == MESSAGE).count() as u64,
                channels: inner.iter().filter(|r| r.1 == CHANNEL).count() as u32,
            }
        })
        .collect()
}

fn flipped(log: &[u8], at: usize) -> Vec<u8> {
    let mut b = log.to_vec();
    b[at] ^= 0x10;
    b
}

#[test]
fn a_flipped_bit_in_any_one_chunk_costs_only_that_chunk() {
    let (log, _) = synthetic::run_bytes(11, 400);
    let whole = LogReader::from_bytes("whole.mcap", log.clone()).unwrap();
    let all = chunks(&log);
    assert!(all.len() > 5, "{} chunks", all.len());
    assert!(
        all[0].channels > 0,
        "the first chunk defines the channels (else this test tests nothing new)"
    );
    for (k, c) in all.iter().enumerate() {
        let mid = (c.records.start + c.records.end) / 2;
        let (out, report) = recover_bytes(&flipped(&log, mid))
            .unwrap_or_else(|e| panic!("chunk {k} flipped: recover failed: {e}"));
        assert_eq!(
            report.messages_recovered,
            whole.message_count() - c.messages,
            "chunk {k} flipped"
        );
        assert_eq!(
            report.chunks_recovered,
            whole.chunk_count() - 1,
            "chunk {k}"
        );
        // Its channel definitions came from the summary (only where it held any).
        assert_eq!(report.definitions_from_summary, c.channels, "chunk {k}");
        let back = LogReader::from_bytes("recovered.mcap", out).unwrap();
        assert_eq!(back.message_count(), report.messages_recovered);
        // Nothing outside the chunk is lost: every metadata record and attachment is kept.
        let names = |r: &LogReader| -> Vec<String> {
            r.metadata()
                .iter()
                .map(|m| m.name.clone())
                .filter(|n| n != cornerbot_runlog::recover::RECOVERY_RECORD)
                .collect()
        };
        assert_eq!(names(&back), names(&whole), "chunk {k}");
        assert_eq!(back.attachments(), whole.attachments(), "chunk {k}");
        // Every channel keeps its topic, and the messages kept are the original's bytes.
        let kept: Vec<(String, u64, Vec<u8>)> = back
            .messages()
            .map(|m| (m.topic.to_owned(), m.log_time_ns, m.data.to_vec()))
            .collect();
        let original: Vec<(String, u64, Vec<u8>)> = whole
            .messages()
            .map(|m| (m.topic.to_owned(), m.log_time_ns, m.data.to_vec()))
            .collect();
        assert!(
            kept.iter().all(|m| original.contains(m)),
            "chunk {k}: a kept message differs from the original's"
        );
        let recovery = back
            .metadata()
            .iter()
            .find(|m| m.name == cornerbot_runlog::recover::RECOVERY_RECORD)
            .unwrap();
        assert_eq!(
            recovery.entries["definitions_from_summary"],
            c.channels.to_string()
        );
    }
}

#[test]
fn a_summary_that_does_not_check_lends_no_definitions() {
    let (log, _) = synthetic::run_bytes(12, 200);
    let first = &chunks(&log)[0];
    let mut bad = flipped(&log, (first.records.start + first.records.end) / 2);
    // A flipped bit in the summary's first record: its CRC no longer matches.
    let at = summary_start(&log) + 12;
    bad[at] ^= 0x01;
    match recover_bytes(&bad) {
        Ok((_, report)) => assert_eq!(report.definitions_from_summary, 0),
        Err(RecoverError::NothingKept { .. }) => {}
        Err(e) => panic!("unexpected error: {e}"),
    }
}

#[test]
fn a_log_cut_short_has_no_summary_to_lend_definitions() {
    // A killed writer leaves no summary: with its first chunk damaged too, the channels are
    // unknown and nothing after can be read (the limit FORMAT.md states).
    let (log, _) = synthetic::run_bytes(13, 200);
    let first = &chunks(&log)[0];
    let mut cut = flipped(&log, (first.records.start + first.records.end) / 2);
    cut.truncate(summary_start(&log) - 3);
    match recover_bytes(&cut) {
        Ok((_, report)) => assert_eq!(report.definitions_from_summary, 0),
        Err(RecoverError::NothingKept { .. }) => {}
        Err(e) => panic!("unexpected error: {e}"),
    }
}

#[test]
fn a_flipped_bit_in_an_attachment_costs_only_that_attachment() {
    const ATTACHMENT: u8 = 0x09;
    let (log, _) = synthetic::run_bytes(14, 200);
    let whole = LogReader::from_bytes("whole.mcap", log.clone()).unwrap();
    let attachments: Vec<_> = records(&log, MAGIC_LEN, summary_start(&log))
        .into_iter()
        .filter(|r| r.1 == ATTACHMENT)
        .collect();
    assert_eq!(attachments.len(), whole.attachments().len());
    for (k, (_, _, body)) in attachments.iter().enumerate() {
        // Past log_time, create_time and the name's length: inside the name or data.
        let (out, report) = recover_bytes(&flipped(&log, body.start + 22))
            .unwrap_or_else(|e| panic!("attachment {k} flipped: {e}"));
        assert_eq!(report.messages_recovered, whole.message_count(), "{k}");
        let back = LogReader::from_bytes("recovered.mcap", out).unwrap();
        let mut expected = whole.attachments();
        expected.remove(k);
        let names = |a: &[cornerbot_runlog::FileAttachment]| -> Vec<String> {
            a.iter().map(|a| a.name.clone()).collect()
        };
        assert_eq!(
            names(&back.attachments()),
            names(&expected),
            "attachment {k}"
        );
        assert!(
            back.attachments() == expected,
            "attachment {k}: contents differ"
        );
        assert_eq!(
            back.metadata().len(),
            whole.metadata().len() + 1,
            "every metadata record and the recovery record"
        );
    }
}
