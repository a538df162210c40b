//! Message indexes are checked against the chunk before them: each entry must name a message of
//! its channel at that offset with that log time, and list each such message once. Indexed
//! readers (Foxglove's) find messages by these entries alone. Before, a wrong entry was seen
//! only as the data-section CRC's mismatch at the data end (far from the damage), and not at
//! all in a file whose CRC had been written to match it (a writer's bug).

mod common;

use common::layout::{records, MAGIC_LEN};
use common::synthetic;
use cornerbot_runlog::recover::recover_bytes;
use cornerbot_runlog::{LogReader, ReadError};

const MESSAGE_INDEX: u8 = 0x07;

/// The data end's CRC made to match the data section again (as a writer with a wrong index
/// would write it).
fn recrc(b: &mut [u8]) {
    let (at, _, body) = records(b, MAGIC_LEN, b.len()).pop().unwrap();
    let crc = crc32fast::hash(&b[..at]);
    b[body.start..body.start + 4].copy_from_slice(&crc.to_le_bytes());
}

/// The first message index with at least two entries: its offset and the offset of its first
/// entry's (log time, offset) pair.
fn an_index(b: &[u8]) -> (usize, usize) {
    records(b, MAGIC_LEN, b.len())
        .into_iter()
        .find(|(_, op, body)| {
            *op == MESSAGE_INDEX
                && u32::from_le_bytes(b[body.start + 2..body.start + 6].try_into().unwrap()) >= 32
        })
        .map(|(at, _, body)| (at, body.start + 6))
        .unwrap()
}

fn damage_of(bytes: Vec<u8>) -> (u64, String) {
    match LogReader::from_bytes("x.mcap", bytes) {
        Err(ReadError::Damaged { damage, .. }) => (damage.offset, damage.problem.to_string()),
        Err(e) => panic!("another error: {e}"),
        Ok(_) => panic!("read as complete"),
    }
}

#[test]
fn a_wrong_entry_is_reported_at_its_index_even_with_a_matching_crc() {
    let (log, _) = synthetic::run_bytes(3, 200);
    LogReader::from_bytes("whole.mcap", log.clone()).expect("the recorder's indexes check");
    let (index_at, entry) = an_index(&log);
    let whole = recover_bytes(&log).unwrap().1.messages_recovered;

    // An entry's offset one byte off, the log time kept, the CRC made to match: a writer's bug.
    let mut b = log.clone();
    b[entry + 8] ^= 0x01;
    recrc(&mut b);
    let (offset, problem) = damage_of(b.clone());
    assert_eq!(offset, index_at as u64, "{problem}");
    assert!(
        problem.contains("entry 0 (log time ") && problem.contains("names no message of channel"),
        "{problem}"
    );
    // `recover` keeps every message (the chunk is whole) and writes indexes of its own.
    let (out, report) = recover_bytes(&b).unwrap();
    assert_eq!(report.messages_recovered, whole);
    // Only the damaged index is not carried over: the walk steps past it to the next record.
    let index_len = u64::from_le_bytes(b[index_at + 1..index_at + 9].try_into().unwrap()) + 9;
    assert_eq!(report.bytes_lost, index_len);
    LogReader::from_bytes("out.mcap", out).expect("recover's output reads");

    // An entry's log time changed, without the CRC: reported at the index, not at the data end.
    let mut b = log.clone();
    b[entry] ^= 0x01;
    let (offset, problem) = damage_of(b);
    assert_eq!(offset, index_at as u64, "{problem}");

    // One entry the same as the one before it: a message listed twice (and another left out).
    let mut b = log.clone();
    b.copy_within(entry..entry + 16, entry + 16);
    recrc(&mut b);
    let (offset, problem) = damage_of(b);
    assert_eq!(offset, index_at as u64, "{problem}");
    assert!(
        problem.contains("entry 1 ") && problem.contains("an earlier entry named"),
        "{problem}"
    );
}

#[test]
fn an_index_that_leaves_messages_out_is_reported() {
    let (log, _) = synthetic::run_bytes(5, 200);
    let (index_at, entry) = an_index(&log);
    // The index's record count shortened by one entry, its length by 16 bytes, and the entry
    // dropped: every record after it moves, so the chunk index's offsets in the summary no
    // longer fit, but the data section is read first.
    let mut b = log[..entry - 4].to_vec();
    let n = u32::from_le_bytes(log[entry - 4..entry].try_into().unwrap()) - 16;
    b.extend_from_slice(&n.to_le_bytes());
    b.extend_from_slice(&log[entry + 16..]);
    let len = u64::from_le_bytes(log[index_at + 1..index_at + 9].try_into().unwrap()) - 16;
    b[index_at + 1..index_at + 9].copy_from_slice(&len.to_le_bytes());
    recrc(&mut b);
    let (offset, problem) = damage_of(b);
    assert_eq!(offset, index_at as u64, "{problem}");
    assert!(problem.contains("lists "), "{problem}");
    assert!(problem.contains(" messages of channel "), "{problem}");
}
