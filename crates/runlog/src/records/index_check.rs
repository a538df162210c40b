//! The index records checked against the records they index, so that damage in one of them is
//! reported at that record.
//!
//! The summary's ([`check`]): the summary CRC, checked at the footer, says only that something
//! in the summary changed. A chunk index must point at a chunk record of its length whose fields
//! it repeats, and at message index records of its channels after it; an attachment or metadata
//! index at such a record with its length and the fields it repeats; a summary offset at a group
//! of records of its opcode that ends where it says.
//!
//! The data section's ([`check_message_index`]): each message index after a chunk against the
//! chunk's messages ([`ChunkMessages`]), as the walk reads them.

use super::fields::{frame, Fields};
use super::{op, Problem};

/// The body of the record of `opcode` at file offset `offset` whose whole record (opcode and
/// length included) is `length` bytes and lies before `limit`; `None` if there is none.
fn record_at(
    bytes: &[u8],
    offset: u64,
    length: u64,
    opcode: u8,
    limit: usize,
) -> Option<std::ops::Range<usize>> {
    let at = usize::try_from(offset).ok()?;
    if at >= limit || bytes[at] != opcode {
        return None;
    }
    let fr = frame(bytes, at, limit).ok()?;
    (fr.body.end - at == usize::try_from(length).ok()?).then_some(fr.body)
}

/// Check the chunk, attachment or metadata index or summary offset record `body` (of `opcode`)
/// of the summary of `bytes` against the data section, which ends at `data_end`.
pub(super) fn check(bytes: &[u8], opcode: u8, body: &[u8], data_end: usize) -> Result<(), Problem> {
    match opcode {
        op::CHUNK_INDEX => chunk_index(bytes, body, data_end),
        op::ATTACHMENT_INDEX => attachment_index(bytes, body, data_end),
        op::METADATA_INDEX => metadata_index(bytes, body, data_end),
        op::SUMMARY_OFFSET => summary_offset(bytes, body, data_end),
        _ => Ok(()),
    }
}

fn chunk_index(bytes: &[u8], body: &[u8], data_end: usize) -> Result<(), Problem> {
    let mut f = Fields::new(body, "chunk index");
    let start_time = f.u64("message_start_time")?;
    let end_time = f.u64("message_end_time")?;
    let offset = f.u64("chunk_start_offset")?;
    let length = f.u64("chunk_length")?;
    let n = f.len_u32("message_index_offsets")?;
    let pairs = f.take(n, "message_index_offsets")?;
    let indexes_len = f.u64("message_index_length")?;
    let compression = f.string("compression")?;
    let compressed = f.u64("compressed_size")?;
    let uncompressed = f.u64("uncompressed_size")?;
    f.end()?;
    if n % 10 != 0 {
        return Err(f.bad("message_index_offsets are not (u16, u64) pairs"));
    }
    let Some(chunk) = record_at(bytes, offset, length, op::CHUNK, data_end) else {
        return Err(f.bad(format!(
            "no chunk record of {length} bytes at its chunk_start_offset {offset}"
        )));
    };
    let mut c = Fields::new(&bytes[chunk], "chunk");
    let same = c.u64("").is_ok_and(|v| v == start_time)
        && c.u64("").is_ok_and(|v| v == end_time)
        && c.u64("").is_ok_and(|v| v == uncompressed)
        && c.u32("").is_ok()
        && c.string("").is_ok_and(|v| v == compression)
        && c.u64("").is_ok_and(|v| v == compressed);
    if !same {
        return Err(f.bad(format!(
            "its times, sizes or compression differ from those of the chunk at byte {offset}"
        )));
    }
    let indexes = offset + length..(offset + length).saturating_add(indexes_len);
    for pair in pairs.chunks_exact(10) {
        let id = u16::from_le_bytes([pair[0], pair[1]]);
        let mut o = [0u8; 8];
        o.copy_from_slice(&pair[2..]);
        let at = u64::from_le_bytes(o);
        let names_it = indexes.contains(&at)
            && usize::try_from(at).is_ok_and(|p| {
                p < data_end
                    && bytes[p] == op::MESSAGE_INDEX
                    && frame(bytes, p, data_end).is_ok_and(|fr| {
                        bytes.get(fr.body.start..fr.body.start + 2) == Some(&id.to_le_bytes())
                    })
            });
        if !names_it {
            return Err(f.bad(format!(
                "no message index of channel {id} at byte {at}, after the chunk at byte {offset}"
            )));
        }
    }
    Ok(())
}

fn attachment_index(bytes: &[u8], body: &[u8], data_end: usize) -> Result<(), Problem> {
    let mut f = Fields::new(body, "attachment index");
    let offset = f.u64("offset")?;
    let length = f.u64("length")?;
    let log_time = f.u64("log_time")?;
    let create_time = f.u64("create_time")?;
    let data_size = f.u64("data_size")?;
    let name = f.string("name")?;
    let media_type = f.string("media_type")?;
    f.end()?;
    let Some(a) = record_at(bytes, offset, length, op::ATTACHMENT, data_end) else {
        return Err(f.bad(format!(
            "no attachment record of {length} bytes at its offset {offset}"
        )));
    };
    let mut r = Fields::new(&bytes[a], "attachment");
    let same = r.u64("").is_ok_and(|v| v == log_time)
        && r.u64("").is_ok_and(|v| v == create_time)
        && r.string("").is_ok_and(|v| v == name)
        && r.string("").is_ok_and(|v| v == media_type)
        && r.u64("").is_ok_and(|v| v == data_size);
    if !same {
        return Err(f.bad(format!(
            "its times, name, media type or size differ from those of the attachment at byte {offset}"
        )));
    }
    Ok(())
}

fn metadata_index(bytes: &[u8], body: &[u8], data_end: usize) -> Result<(), Problem> {
    let mut f = Fields::new(body, "metadata index");
    let offset = f.u64("offset")?;
    let length = f.u64("length")?;
    let name = f.string("name")?;
    f.end()?;
    let Some(m) = record_at(bytes, offset, length, op::METADATA, data_end) else {
        return Err(f.bad(format!(
            "no metadata record of {length} bytes at its offset {offset}"
        )));
    };
    if Fields::new(&bytes[m], "metadata").string("name").ok() != Some(name) {
        return Err(f.bad(format!(
            "its name differs from that of the metadata record at byte {offset}"
        )));
    }
    Ok(())
}

fn summary_offset(bytes: &[u8], body: &[u8], data_end: usize) -> Result<(), Problem> {
    let mut f = Fields::new(body, "summary offset");
    let opcode = f.take(1, "group_opcode")?[0];
    let start = f.u64("group_start")?;
    let length = f.u64("group_length")?;
    f.end()?;
    let group = usize::try_from(start)
        .ok()
        .zip(usize::try_from(length).ok())
        .and_then(|(s, l)| Some((s, s.checked_add(l)?)))
        .filter(|&(s, e)| s >= data_end && e <= bytes.len());
    let whole = group.is_some_and(|(mut p, end)| {
        while p < end {
            match frame(bytes, p, end) {
                Ok(fr) if bytes[p] == opcode => p = fr.body.end,
                _ => return false,
            }
        }
        true
    });
    if !whole {
        return Err(f.bad(format!(
            "bytes {start}..+{length} are not a group of records of opcode {opcode:#04x}"
        )));
    }
    Ok(())
}

/// A chunk's messages, for checking the message indexes after it.
pub(super) struct ChunkMessages {
    /// The chunk record's file offset.
    pub(super) at: usize,
    /// (channel, offset in the uncompressed records, log time), sorted.
    pub(super) messages: Vec<(u16, u64, u64)>,
    /// The message index of each channel seen so far.
    pub(super) seen: Vec<u16>,
}

/// A message index after the chunk `chunk` against it: every entry names a message of its
/// channel at that offset with that log time, each message of the channel once, and no channel
/// has two indexes. Indexed readers (Foxglove's) find messages by these entries alone, so a
/// wrong one is damage at this record, not only the data-section CRC's mismatch further on.
pub(super) fn check_message_index(
    chunk: &mut ChunkMessages,
    channel: u16,
    records: &[u8],
) -> Result<(), Problem> {
    let bad = |reason: String| Problem::Malformed {
        record: "message index",
        reason,
    };
    if chunk.seen.contains(&channel) {
        return Err(bad(format!(
            "a second message index of channel {channel} after the chunk at byte {}",
            chunk.at
        )));
    }
    chunk.seen.push(channel);
    let from = chunk.messages.partition_point(|m| m.0 < channel);
    let of_channel = &chunk.messages[from..chunk.messages.partition_point(|m| m.0 <= channel)];
    let mut found = vec![false; of_channel.len()];
    for (k, entry) in records.chunks_exact(16).enumerate() {
        let word = |i: usize| u64::from_le_bytes(entry[i..i + 8].try_into().unwrap_or([0; 8]));
        let (log_time, offset) = (word(0), word(8));
        let hit = of_channel
            .binary_search_by(|m| m.1.cmp(&offset))
            .ok()
            .filter(|&i| of_channel[i].2 == log_time);
        match hit {
            Some(i) if !found[i] => found[i] = true,
            Some(_) => {
                return Err(bad(format!(
                    "entry {k} (log time {log_time}, offset {offset}) names a message of \
                     channel {channel} an earlier entry named, in the chunk at byte {}",
                    chunk.at
                )))
            }
            None => {
                return Err(bad(format!(
                    "entry {k} (log time {log_time}, offset {offset}) names no message of \
                     channel {channel} in the chunk at byte {}",
                    chunk.at
                )))
            }
        }
    }
    let listed = records.len() / 16;
    if listed != of_channel.len() {
        return Err(bad(format!(
            "lists {listed} of the {} messages of channel {channel} in the chunk at byte {}",
            of_channel.len(),
            chunk.at
        )));
    }
    Ok(())
}
