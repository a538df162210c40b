//! Stepping past damage in the data section, for `recover` ([`resync`]): where the strict walk
//! stopped, the walk resumes at the next whole record (the record after a chunk or attachment
//! whose checksum alone failed or a message index that does not fit its chunk, else the next
//! record the summary indexes, else the next chunk or attachment that checks), again and again,
//! with the channel definitions the damage took read from the summary when it checks.

use super::fields::{frame, Fields};
use super::indexed::{index, summary_start, DATA_END_LEN, FOOTER_LEN};
use super::walk::Walker;
use super::{op, Problem, Scan};

/// After damage in the data section, the whole records beyond it: from just past the last
/// record accepted, the next record the summary indexes when it checks ([`indexed_offsets`]:
/// chunk, metadata, attachment, data end), else the next offset where a chunk or attachment
/// record frames and checks (a stored CRC that matches; a chunk's records against the
/// definitions read so far: [`next_chunk`]), and every record the walk accepts from there on,
/// again and again to the end of the data section. `scan`'s messages and chunks are extended
/// (its damage stays the first). A chunk or attachment whose checksum alone failed is stepped
/// over instead of searched past ([`past_damaged_record`]), and the channel definitions the
/// damage took are taken from the summary when it checks ([`adopt_summary_definitions`]). For
/// `recover`: one flipped bit, length field or torn write mid-file need not lose the rest of
/// the run. The summary's other records are not used (`recover` writes its own).
pub(crate) fn resync(bytes: &[u8], scan: &mut Scan) -> Resynced {
    let mut done = Resynced::default();
    let mut w = Walker::new(bytes, std::mem::take(scan));
    let summary = summary_index(bytes);
    let taken = summary
        .as_ref()
        .map_or(0, |index| adopt_summary_definitions(&mut w, index));
    let indexed = summary.as_ref().map(indexed_offsets).unwrap_or_default();
    let first_damage = w.out.damage.clone();
    // With definitions just taken from the summary, the record that failed for want of them is
    // tried again first; after that the search starts past both the last record accepted and
    // the last place tried.
    let mut retry = taken > 0;
    let mut tried = 0;
    while !w.out.data_complete && w.out.damage.is_some() {
        let from = w.out.good_end as usize;
        let floor = if std::mem::take(&mut retry) {
            from
        } else {
            tried.max(from + 1)
        };
        let Some(next) = past_damaged_record(&w, from)
            .or_else(|| indexed.range(floor..).next().copied())
            .or_else(|| next_chunk(&w, floor))
        else {
            break;
        };
        tried = next + 1;
        done.skipped += (next - from) as u64;
        w.out.damage = None;
        match w.data_section_from(next, true) {
            Ok(_) => done.reached_end = true,
            Err(d) => w.out.damage = Some(d),
        }
        if done.reached_end {
            break;
        }
    }
    // Only the definitions no record after the damage gave again were the damage's to take.
    done.definitions_from_summary = w.adopted.len() as u32;
    // Messages were lost all the same: the first damage is the one to report.
    w.out.damage = first_damage;
    *scan = w.out;
    done
}

/// What [`resync`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Resynced {
    /// Bytes of the damaged stretches skipped.
    pub skipped: u64,
    /// The data end record was reached after the last stretch.
    pub reached_end: bool,
    /// Channels whose definitions were taken from the summary section (see
    /// [`adopt_summary_definitions`]) and that no record read after the damage defines.
    pub definitions_from_summary: u32,
}

/// The record after the damaged one at `from`, when that is a chunk or attachment whose checksum
/// alone failed, or a message index whose entries do not fit its chunk: its fields (lengths
/// included) parsed and agreed with its record length, so its end is where the next record
/// starts, and the records between it and the next chunk are kept (searching for the next chunk
/// would skip them).
fn past_damaged_record(w: &Walker<'_>, from: usize) -> Option<usize> {
    let d = w.out.damage.as_ref()?;
    let here = d.offset == from as u64;
    let crc_only = here && matches!(d.problem, Problem::BadCrc { .. });
    // A message index whose entries do not fit its chunk: the chunk is whole, and `recover`
    // writes indexes of its own.
    let index = here
        && matches!(
            d.problem,
            Problem::Malformed {
                record: "message index",
                ..
            }
        );
    let kind = w.bytes.get(from).copied();
    let stepped = (crc_only && matches!(kind, Some(op::CHUNK | op::ATTACHMENT)))
        || (index && kind == Some(op::MESSAGE_INDEX));
    if !stepped {
        return None;
    }
    let body = frame(w.bytes, from, w.bytes.len()).ok()?.body;
    // Only an index whose fields fill its record exactly: with a damaged length (a field that
    // no longer parses), its end is no record's start.
    if index && !index_fields_fit(&w.bytes[body.clone()]) {
        return None;
    }
    (body.end < w.bytes.len()).then_some(body.end)
}

/// A message index body's fields parse and fill it: channel id, records length, whole pairs.
fn index_fields_fit(body: &[u8]) -> bool {
    let mut f = Fields::new(body, "message index");
    f.u16("channel_id").is_ok()
        && f.len_u32("records")
            .and_then(|n| f.take(n, "records").map(|r| r.len() % 16 == 0))
            .unwrap_or(false)
        && f.end().is_ok()
}

/// The file's summary ([`index`]: footer, end magic, the data end just before the summary,
/// its CRC, its records framing and parsing), read once for [`resync`]; `None` without one that
/// checks (a killed writer's log).
fn summary_index(bytes: &[u8]) -> Option<super::indexed::Index> {
    let len = bytes.len();
    let start = summary_start(&bytes[len.checked_sub(FOOTER_LEN)?..], len)?;
    index(&bytes[start.checked_sub(DATA_END_LEN)?..], start, len)
}

/// The offsets of the data-section records the summary `index` indexes (chunks, metadata and
/// attachment records, and the data end record): after damage that breaks the framing (a
/// length field), the walk resumes at the next of them, so the metadata and attachments between
/// the damage and the next chunk are kept too. Without a summary the next chunk is searched for.
fn indexed_offsets(index: &super::indexed::Index) -> std::collections::BTreeSet<usize> {
    let records = index.records.iter().map(|r| r.0);
    let chunks = index.chunks.iter().map(|c| c.0);
    let data_end = index.summary_start - DATA_END_LEN;
    chunks.chain(records).chain([data_end]).collect()
}

/// Take into `w` the schema and channel definitions of the summary `index` that the walk has
/// not read: the recorder defines each channel once, in the first chunk of its lane, so without
/// this a damaged first chunk would make every later chunk unreadable ("message on unknown
/// channel") although the summary, written at the end, repeats the definitions. Used only when
/// they agree with every definition already read; returns the number of channels taken.
fn adopt_summary_definitions(w: &mut Walker<'_>, index: &super::indexed::Index) -> u32 {
    let defs = &index.defs;
    let agrees = defs
        .schemas
        .iter()
        .all(|(id, d)| w.out.schemas.get(id).is_none_or(|o| o == d))
        && defs
            .channels
            .iter()
            .all(|(id, d)| w.out.channels.get(id).is_none_or(|o| o == d));
    if !agrees {
        return 0;
    }
    let mut taken = 0;
    for (id, d) in &defs.schemas {
        w.out.schemas.entry(*id).or_insert_with(|| d.clone());
    }
    for (id, d) in &defs.channels {
        if let std::collections::btree_map::Entry::Vacant(e) = w.out.channels.entry(*id) {
            e.insert(d.clone());
            w.adopted.insert(*id);
            taken += 1;
        }
    }
    taken
}

/// The first offset from `from` where a chunk or attachment record frames, has a stored CRC,
/// and checks (the records with a checksum: anything else could be noise).
fn next_chunk(w: &Walker<'_>, from: usize) -> Option<usize> {
    let len = w.bytes.len();
    (from..len).find(|&p| match w.bytes[p] {
        op::CHUNK => frame(w.bytes, p, len).is_ok_and(|fr| {
            // A stored CRC of 0 means "not computed": nothing to tell a chunk from noise.
            let crc_at = fr.body.start + 24;
            w.bytes.get(crc_at..crc_at + 4).is_some_and(|c| c != [0; 4])
                && w.chunk(p, fr.body).is_ok()
        }),
        op::ATTACHMENT => frame(w.bytes, p, len).is_ok_and(|fr| {
            let crc_at = fr.body.end.saturating_sub(4);
            fr.body.len() >= 4
                && w.bytes[crc_at..fr.body.end] != [0; 4]
                && w.parse_attachment(p, fr.body).is_ok()
        }),
        _ => false,
    })
}
