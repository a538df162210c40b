//! `recover`'s count of channel definitions taken from the summary counts only those the damage
//! took: a channel first defined in a later, intact chunk is defined by that chunk, not taken.
//! Before, every summary channel the walk had not yet read when the damage came was counted:
//! the L-room log with its first chunk flipped reported 16 where that chunk defined 15, and a
//! flipped message-index entry (no chunk damaged) reported "1 channel definition taken from the
//! input's summary (the chunk that defined them was damaged)".

mod common;

use common::layout::{records, MAGIC_LEN};
use common::synthetic;
use cornerbot_runlog::recover::recover_bytes;
use cornerbot_runlog::Recorder;

const CHANNEL: u8 = 0x04;
const CHUNK: u8 = 0x06;
const MESSAGE_INDEX: u8 = 0x07;

/// Channel records inside an uncompressed chunk's body.
fn channels_in(b: &[u8], body: &std::ops::Range<usize>) -> usize {
    // 8 + 8 + 8 + 4 bytes of fields, an empty compression name (4), the records' length (8).
    records(b, body.start + 40, body.end)
        .iter()
        .filter(|r| r.1 == CHANNEL)
        .count()
}

/// The synthetic run, then one message on a channel first used at its end, so that a chunk
/// after the first defines a channel.
fn log_with_a_late_channel() -> Vec<u8> {
    let mut rec = Recorder::new(std::io::Cursor::new(Vec::new()), synthetic::config(5)).unwrap();
    synthetic::record(&mut rec, 5, 300, |_| {}).unwrap();
    rec.record_json(
        "/cornerbot/late",
        "cornerbot.Late",
        r#"{"type":"object"}"#,
        300 * 20_000_000,
        &serde_json::json!({"late": true}),
    )
    .unwrap();
    rec.finish().unwrap().into_inner()
}

#[test]
fn a_damaged_first_chunk_takes_only_its_own_definitions() {
    let log = log_with_a_late_channel();
    let all = records(&log, MAGIC_LEN, log.len());
    let chunks: Vec<_> = all.iter().filter(|r| r.1 == CHUNK).collect();
    let first = chunks[0];
    let in_first = channels_in(&log, &first.2);
    let later: usize = chunks[1..].iter().map(|c| channels_in(&log, &c.2)).sum();
    assert!(
        in_first > 0 && later > 0,
        "{in_first} and {later} definitions"
    );
    let mut bad = log.clone();
    bad[(first.2.start + 40 + first.2.end) / 2] ^= 0x10;
    let (_, report) = recover_bytes(&bad).unwrap();
    assert_eq!(report.definitions_from_summary as usize, in_first);
}

#[test]
fn a_wrong_message_index_takes_no_definition() {
    let log = log_with_a_late_channel();
    let (_, whole) = recover_bytes(&log).unwrap();
    let index = records(&log, MAGIC_LEN, log.len())
        .into_iter()
        .find(|(_, op, body)| {
            *op == MESSAGE_INDEX
                && u32::from_le_bytes(log[body.start + 2..body.start + 6].try_into().unwrap()) >= 16
        })
        .unwrap();
    let mut bad = log.clone();
    // The first entry's offset one byte off.
    bad[index.2.start + 6 + 8] ^= 0x01;
    let (_, report) = recover_bytes(&bad).unwrap();
    assert_eq!(report.messages_recovered, whole.messages_recovered);
    assert_eq!(report.definitions_from_summary, 0);
}
