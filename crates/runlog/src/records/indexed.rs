//! Indexed reading: only the parts of a finished file a reader wants, found through its summary
//! ([`summary_start`], [`index`]), each walked and checked as in the full walk
//! ([`scan_indexed`]); and the same checks one record at a time for the streamed reader
//! (`stream`: [`indexed_header`], [`indexed_record`], [`chunk_messages`]).

use std::collections::BTreeMap;

use super::fields::{frame, Fields};
use super::walk::{Staged, Walker};
use super::{op, Header, MessageRef, Scan, MAGIC};
use crate::metadata::MetadataRecord;

/// Bytes of the footer record and the closing magic.
pub(crate) const FOOTER_LEN: usize = 9 + 20 + MAGIC.len();
/// Bytes of the data end record.
pub(crate) const DATA_END_LEN: usize = 9 + 4;

/// What the summary of a finished file says: definitions, where the chunks and the metadata and
/// attachment records are, and the statistics' message counts.
pub(crate) struct Index {
    /// Start of the summary section (end of the data section).
    pub summary_start: usize,
    /// Chunks in file order: offset, length, and the channels with a message index there
    /// (empty: not known).
    pub chunks: Vec<(usize, usize, Vec<u16>)>,
    /// Metadata and attachment records: offset, length.
    pub records: Vec<(usize, usize)>,
    /// Names of the metadata records, by offset (MCAP gives metadata no CRC: the index is
    /// the one thing to check a record against without reading the whole data section).
    metadata_names: BTreeMap<usize, String>,
    /// The schemas and channels the summary defines.
    pub(super) defs: Staged,
    /// Messages per channel, from the statistics record.
    counts: Option<BTreeMap<u16, u64>>,
}

impl Index {
    /// The channel ids whose topic `wanted` accepts.
    pub fn channels(&self, wanted: &dyn Fn(&str) -> bool) -> Vec<u16> {
        self.defs
            .channels
            .iter()
            .filter(|(_, c)| wanted(&c.topic))
            .map(|(&id, _)| id)
            .collect()
    }
}

/// The summary start a file of `len` bytes gives in its footer, `tail` being its last
/// [`FOOTER_LEN`] bytes; `None` if it has no usable footer.
pub(crate) fn summary_start(tail: &[u8], len: usize) -> Option<usize> {
    if tail.len() != FOOTER_LEN || !tail.ends_with(MAGIC) || tail[0] != op::FOOTER {
        return None;
    }
    let mut f = Fields::new(&tail[1..29], "footer");
    let body_len = f.u64("length").ok()?;
    let start = usize::try_from(f.u64("summary_start").ok()?).ok()?;
    let ok = body_len == 20
        && start >= MAGIC.len() + DATA_END_LEN
        && start <= len.checked_sub(FOOTER_LEN)?;
    ok.then_some(start)
}

/// Read the summary of a file of `len` bytes from `tail`, its bytes from `summary_start − 13`
/// (the data end record, the summary, the footer, the magic): framing, the summary CRC,
/// definitions, indexes. `None` on anything unexpected — the caller then reads the file whole.
pub(crate) fn index(tail: &[u8], summary_start: usize, len: usize) -> Option<Index> {
    let tail_start = summary_start.checked_sub(DATA_END_LEN)?;
    if tail_start + tail.len() != len || tail.len() < DATA_END_LEN + FOOTER_LEN {
        return None;
    }
    if tail[0] != op::DATA_END || tail[1..9] != 4u64.to_le_bytes() {
        return None;
    }
    let w = Walker::new(tail, Scan::default());
    let mut index = Index {
        summary_start,
        chunks: Vec::new(),
        records: Vec::new(),
        metadata_names: BTreeMap::new(),
        defs: Staged::default(),
        counts: None,
    };
    let in_data = |offset: u64, length: u64| {
        let o = usize::try_from(offset).ok()?;
        let l = usize::try_from(length).ok()?;
        (o >= MAGIC.len() && o.checked_add(l)? <= tail_start).then_some((o, l))
    };
    // Positions below are in `tail`.
    let mut pos = DATA_END_LEN;
    loop {
        let fr = frame(tail, pos, tail.len() - MAGIC.len()).ok()?;
        let body = &tail[fr.body.clone()];
        let mut f = Fields::new(body, "summary");
        match fr.opcode {
            op::SCHEMA => w.define_schema(&mut index.defs, body).ok()?,
            op::CHANNEL => w.define_channel(&mut index.defs, body).ok()?,
            op::CHUNK_INDEX => {
                f.u64("message_start_time").ok()?;
                f.u64("message_end_time").ok()?;
                let offset = f.u64("chunk_start_offset").ok()?;
                let length = f.u64("chunk_length").ok()?;
                let n = f.len_u32("message_index_offsets").ok()?;
                let pairs = f.take(n, "message_index_offsets").ok()?;
                if n % 10 != 0 {
                    return None;
                }
                let ids = pairs
                    .chunks_exact(10)
                    .map(|p| u16::from_le_bytes([p[0], p[1]]))
                    .collect();
                let (offset, length) = in_data(offset, length)?;
                index.chunks.push((offset, length, ids));
            }
            op::METADATA_INDEX => {
                let offset = f.u64("offset").ok()?;
                let length = f.u64("length").ok()?;
                let name = f.string("name").ok()?;
                f.end().ok()?;
                let at = in_data(offset, length)?;
                index.records.push(at);
                index.metadata_names.insert(at.0, name);
            }
            op::ATTACHMENT_INDEX => {
                let offset = f.u64("offset").ok()?;
                let length = f.u64("length").ok()?;
                index.records.push(in_data(offset, length)?);
            }
            op::STATISTICS => {
                f.u64("message_count").ok()?;
                f.u16("schema_count").ok()?;
                for field in ["channels", "attachments", "metadata", "chunks"] {
                    f.u32(field).ok()?;
                }
                f.u64("message_start_time").ok()?;
                f.u64("message_end_time").ok()?;
                let n = f.len_u32("channel_message_counts").ok()?;
                let pairs = f.take(n, "channel_message_counts").ok()?;
                f.end().ok()?;
                if n % 10 != 0 {
                    return None;
                }
                let counts = pairs.chunks_exact(10).map(|p| {
                    let mut c = [0u8; 8];
                    c.copy_from_slice(&p[2..]);
                    (u16::from_le_bytes([p[0], p[1]]), u64::from_le_bytes(c))
                });
                index.counts = Some(counts.collect());
            }
            op::FOOTER => {
                let crc_at = fr.body.start + 16;
                let mut f = Fields::new(body, "footer");
                let start = f.u64("summary_start").ok()?;
                f.u64("summary_offset_start").ok()?;
                let crc = f.u32("summary_crc").ok()?;
                let ok = start == summary_start as u64
                    && fr.body.end + MAGIC.len() == tail.len()
                    && (crc == 0 || crc == crc32fast::hash(&tail[DATA_END_LEN..crc_at]));
                return ok.then_some(index);
            }
            op::SUMMARY_OFFSET => {}
            o if o >= 0x80 => {}
            _ => return None,
        }
        pos = fr.body.end;
    }
}

// ---------------------------------------------------------------------------------------------
// Streamed indexed reading (`stream`): the same checks as `scan_indexed`, one record at a time.

impl Index {
    /// The summary's definitions, as the walk of a streamed record starts from.
    pub(crate) fn known(&self) -> Scan {
        Scan {
            schemas: self.defs.schemas.clone(),
            channels: self.defs.channels.clone(),
            ..Scan::default()
        }
    }

    /// Messages per channel, from the statistics record (`None`: the summary has none).
    pub(crate) fn counts(&self) -> Option<&BTreeMap<u16, u64>> {
        self.counts.as_ref()
    }

    /// The name the metadata index gives the record at file offset `at`.
    pub(crate) fn metadata_name(&self, at: usize) -> Option<&str> {
        self.metadata_names.get(&at).map(String::as_str)
    }
}

/// The magic and header record held in `bytes` (exactly), as [`scan_indexed`] checks them.
pub(crate) fn indexed_header(bytes: &[u8]) -> Option<Header> {
    if !bytes.starts_with(MAGIC) {
        return None;
    }
    let fr = frame(bytes, MAGIC.len(), bytes.len()).ok()?;
    if fr.opcode != op::HEADER || fr.body.end != bytes.len() {
        return None;
    }
    let mut f = Fields::new(&bytes[fr.body.clone()], "header");
    let header = Header {
        profile: f.string("profile").ok()?,
        library: f.string("library").ok()?,
    };
    f.end().ok()?;
    Some(header)
}

/// One record of a data section held alone in `bytes` (exactly, from its opcode), checked as
/// [`scan_indexed`] checks it against the summary's definitions in `known`.
pub(crate) enum IndexedRecord {
    /// A chunk: its messages (offsets relative to `bytes`; data ranges relative to `bytes`, or
    /// for a compressed chunk to its decompressed records, the second field).
    Chunk(Vec<MessageRef>, Option<Vec<u8>>),
    /// A metadata record (offset relative to `bytes`).
    Metadata(MetadataRecord),
    /// An attachment record.
    Attachment,
}

/// Check the record held in `bytes` (see [`IndexedRecord`]); `None` on any problem. `known`
/// is given back as it came.
pub(crate) fn indexed_record(bytes: &[u8], known: &mut Scan) -> Option<IndexedRecord> {
    let fr = frame(bytes, 0, bytes.len()).ok()?;
    if fr.body.end != bytes.len() {
        return None;
    }
    let mut w = Walker::new(bytes, std::mem::take(known));
    let out = match fr.opcode {
        op::CHUNK => w.chunk(0, fr.body.clone()).ok().and_then(|staged| {
            // The summary defines every channel and schema.
            (!staged.contradicts(&w.out))
                .then_some(IndexedRecord::Chunk(staged.messages, staged.inflated))
        }),
        op::METADATA => w
            .metadata(0, &bytes[fr.body.clone()])
            .ok()
            .and_then(|()| w.out.metadata.pop())
            .map(IndexedRecord::Metadata),
        op::ATTACHMENT => {
            let ok = w.attachment(0, fr.body.clone()).is_ok();
            w.out.attachments.clear();
            ok.then_some(IndexedRecord::Attachment)
        }
        _ => None,
    };
    *known = w.out;
    out
}

/// A part of a file loaded for [`scan_indexed`]: `len` bytes from file offset `file`, at
/// `at` in the buffer of loaded parts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Piece {
    pub file: usize,
    pub at: usize,
    pub len: usize,
}

/// Walk the loaded `pieces` of a file as the full walk does, checking each: the first is the
/// magic and header, the others (in file order) chunk, metadata and attachment records of
/// `index`; `bytes` holds them one after the other. The channels `wanted` must then hold as many
/// messages as the statistics say. Offsets in the result are file offsets; data ranges are in
/// `bytes`. `None` on any problem.
pub(crate) fn scan_indexed(
    bytes: &[u8],
    len: usize,
    index: &Index,
    pieces: &[Piece],
    wanted: &[u16],
) -> Option<Scan> {
    let mut w = Walker::new(
        bytes,
        Scan {
            len: len as u64,
            ..Scan::default()
        },
    );
    let (head, rest) = pieces.split_first()?;
    if head.file != 0 || head.at != 0 || !bytes[..head.len].starts_with(MAGIC) {
        return None;
    }
    let fr = frame(bytes, MAGIC.len(), head.len).ok()?;
    if fr.opcode != op::HEADER || fr.body.end != head.len {
        return None;
    }
    let mut f = Fields::new(&bytes[fr.body.clone()], "header");
    w.out.header = Header {
        profile: f.string("profile").ok()?,
        library: f.string("library").ok()?,
    };
    f.end().ok()?;
    w.out.schemas = index.defs.schemas.clone();
    w.out.channels = index.defs.channels.clone();
    for p in rest {
        let fr = frame(bytes, p.at, p.at + p.len).ok()?;
        if fr.body.end - p.at != p.len {
            return None;
        }
        // File offset = buffer position + shift (pieces are packed in file order).
        let shift = (p.file - p.at) as u64;
        match fr.opcode {
            op::CHUNK => {
                let mut staged = w.chunk(p.at, fr.body.clone()).ok()?;
                // The summary defines every channel and schema.
                if staged.contradicts(&w.out) {
                    return None;
                }
                for m in &mut staged.messages {
                    m.offset += shift;
                }
                w.commit_chunk(staged, p.at);
            }
            op::METADATA => {
                w.metadata(p.at, &bytes[fr.body.clone()]).ok()?;
                let m = w.out.metadata.last_mut()?;
                m.offset += shift;
                if Some(&m.name) != index.metadata_names.get(&p.file) {
                    return None;
                }
            }
            op::ATTACHMENT => {
                w.attachment(p.at, fr.body.clone()).ok()?;
                w.out.attachments.last_mut()?.offset += shift;
            }
            _ => return None,
        }
    }
    let counts = index.counts.as_ref()?;
    let mut read = vec![0u64; usize::from(u16::MAX) + 1];
    for m in &w.out.messages {
        read[usize::from(m.channel_id)] += 1;
    }
    if wanted
        .iter()
        .any(|id| counts.get(id).copied().unwrap_or(0) != read[usize::from(*id)])
    {
        return None;
    }
    w.out.data_complete = true;
    w.out.good_end = (index.summary_start - DATA_END_LEN) as u64;
    Some(w.out)
}

/// A message of a chunk read by [`chunk_messages`]; positions are relative to the chunk
/// record's first byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChunkMessage {
    pub channel_id: u16,
    pub log_time: u64,
    /// Offset of the message record.
    pub offset: usize,
    /// Payload: start and end.
    pub data: (usize, usize),
}

/// The common case of [`indexed_record`] for a chunk, without its allocations: a chunk record
/// held alone in `bytes` whose contents are message records only (and records of opcodes from
/// 0x80, which are skipped), on channels `known` marks (by id: the summary's channels).
/// `Some(())`: [`indexed_record`] accepts the chunk, and `out` holds its messages in file
/// order (what `IndexedRecord::Chunk` lists). `None`: the chunk is damaged, or holds something
/// else (e.g. schema or channel records); [`indexed_record`] then says which.
///
/// The checks are those of `Walker::chunk` for such a chunk, field by field: framing, the
/// chunk's fields and their lengths, no compression, `uncompressed_size`, the CRC (computed
/// once, over the records in place), each record's framing inside the chunk, each message's
/// header and channel, and each log time inside the chunk's range.
pub(crate) fn chunk_messages(
    bytes: &[u8],
    known: &[bool],
    out: &mut Vec<ChunkMessage>,
) -> Option<()> {
    out.clear();
    let fr = frame(bytes, 0, bytes.len()).ok()?;
    if fr.opcode != op::CHUNK || fr.body.end != bytes.len() {
        return None;
    }
    let mut f = Fields::new(&bytes[fr.body.clone()], "chunk");
    let start_time = f.u64("message_start_time").ok()?;
    let end_time = f.u64("message_end_time").ok()?;
    let uncompressed_size = f.u64("uncompressed_size").ok()?;
    let crc = f.u32("uncompressed_crc").ok()?;
    // No compression: an empty string.
    if f.len_u32("compression").ok()? != 0 {
        return None;
    }
    let n = f.len_u64("records").ok()?;
    let records = f.range(n, "records").ok()?;
    f.end().ok()?;
    if uncompressed_size != n as u64 {
        return None;
    }
    let records = fr.body.start + records.start..fr.body.start + records.end;
    if crc != 0 && crc32fast::hash(&bytes[records.clone()]) != crc {
        return None;
    }
    // Message header: channel id, sequence, log time, publish time.
    const MESSAGE_HEADER: usize = 2 + 4 + 8 + 8;
    let mut p = records.start;
    while p < records.end {
        let fr = frame(bytes, p, records.end).ok()?;
        match fr.opcode {
            op::MESSAGE => {
                if fr.body.len() < MESSAGE_HEADER {
                    return None;
                }
                let b = &bytes[fr.body.start..fr.body.start + MESSAGE_HEADER];
                let channel_id = u16::from_le_bytes([b[0], b[1]]);
                let mut t = [0u8; 8];
                t.copy_from_slice(&b[6..14]);
                let log_time = u64::from_le_bytes(t);
                if known.get(usize::from(channel_id)) != Some(&true)
                    || log_time < start_time
                    || log_time > end_time
                {
                    return None;
                }
                out.push(ChunkMessage {
                    channel_id,
                    log_time,
                    offset: p,
                    data: (fr.body.start + MESSAGE_HEADER, fr.body.end),
                });
            }
            o if o >= 0x80 => {}
            _ => return None,
        }
        p = fr.body.end;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::ChannelDef;
    use proptest::prelude::*;

    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut r = vec![opcode];
        r.extend((body.len() as u64).to_le_bytes());
        r.extend(body);
        r
    }

    fn message(channel: u16, log_time: u64, data: &[u8]) -> Vec<u8> {
        let mut b = channel.to_le_bytes().to_vec();
        b.extend(7u32.to_le_bytes());
        b.extend(log_time.to_le_bytes());
        b.extend(log_time.to_le_bytes());
        b.extend(data);
        record(op::MESSAGE, &b)
    }

    fn string(s: &str) -> Vec<u8> {
        let mut b = (s.len() as u32).to_le_bytes().to_vec();
        b.extend(s.as_bytes());
        b
    }

    /// A channel record exactly as the summary (`known`) defines channel `id`.
    fn channel(id: u16) -> Vec<u8> {
        let mut b = id.to_le_bytes().to_vec();
        b.extend(0u16.to_le_bytes());
        b.extend(string(&format!("/t{id}")));
        b.extend(string("json"));
        b.extend(0u32.to_le_bytes());
        record(op::CHANNEL, &b)
    }

    fn chunk(start: u64, end: u64, records: &[u8], crc: bool) -> Vec<u8> {
        let mut b = start.to_le_bytes().to_vec();
        b.extend(end.to_le_bytes());
        b.extend((records.len() as u64).to_le_bytes());
        let crc = if crc { crc32fast::hash(records) } else { 0 };
        b.extend(crc.to_le_bytes());
        b.extend(string(""));
        b.extend((records.len() as u64).to_le_bytes());
        b.extend(records);
        record(op::CHUNK, &b)
    }

    /// The summary's channels 1 and 2.
    fn known() -> Scan {
        let mut s = Scan::default();
        for id in [1u16, 2] {
            let def = ChannelDef {
                schema_id: 0,
                topic: format!("/t{id}"),
                message_encoding: "json".into(),
                metadata: BTreeMap::new(),
            };
            s.channels.insert(id, def);
        }
        s
    }

    /// What the fast and the full check give for `bytes`.
    type Read = Option<Vec<ChunkMessage>>;

    fn both(bytes: &[u8]) -> (Read, Read) {
        let mut out = Vec::new();
        let fast = chunk_messages(bytes, &[false, true, true], &mut out).map(|()| out);
        let full = match indexed_record(bytes, &mut known()) {
            Some(IndexedRecord::Chunk(m, None)) => Some(
                m.iter()
                    .map(|m| ChunkMessage {
                        channel_id: m.channel_id,
                        log_time: m.log_time,
                        offset: m.offset as usize,
                        data: (m.data.start, m.data.end),
                    })
                    .collect(),
            ),
            _ => None,
        };
        (fast, full)
    }

    #[test]
    fn chunks_with_definitions_are_left_to_the_full_check() {
        let mut records = channel(1);
        records.extend(message(1, 5, b"{}"));
        let (fast, full) = both(&chunk(5, 5, &records, true));
        assert_eq!(fast, None);
        assert_eq!(full.map(|m| m.len()), Some(1));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        // Invariant: the fast check of a chunk accepts only what the full check accepts, with
        // the same messages; it accepts every good chunk of messages.
        #[test]
        fn the_fast_chunk_check_agrees_with_the_full_one(
            messages in proptest::collection::vec((1u16..=3, 0u64..20, "[a-z{}:,]{0,12}"), 0..8),
            range in (0u64..10, 10u64..20), crc in any::<bool>(), skip_record in any::<bool>(),
            at in any::<usize>(), byte in any::<u8>(), how in 0u8..4,
        ) {
            let mut records = Vec::new();
            for (c, t, d) in &messages {
                records.extend(message(*c, *t, d.as_bytes()));
            }
            if skip_record {
                records.extend(record(0x80, b"private"));
            }
            let good = chunk(range.0, range.1, &records, crc);
            let (fast, full) = both(&good);
            if let Some(f) = &fast {
                prop_assert_eq!(Some(f), full.as_ref());
            }
            let fine = messages.iter().all(|&(c, t, _)| c < 3 && (range.0..=range.1).contains(&t));
            prop_assert_eq!(fast.is_some(), fine);
            // Damaged: a byte changed, inserted or removed, or the record cut short.
            let mut bad = good.clone();
            let at = at % bad.len();
            match how {
                0 => bad[at] ^= byte.max(1),
                1 => bad.insert(at, byte),
                2 => { bad.remove(at); }
                _ => bad.truncate(at),
            }
            let (fast, full) = both(&bad);
            if let Some(f) = &fast {
                prop_assert_eq!(Some(f), full.as_ref());
            }
        }
    }
}
