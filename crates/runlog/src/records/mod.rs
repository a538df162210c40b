//! A strict, panic-free walk over the records of an MCAP file held in memory.
//!
//! The reader and `recover` both start here. Every record is framed, parsed field by field and
//! checked (chunk, attachment, data-section and summary CRCs; statistics against what was read),
//! and the walk stops at the first problem, reporting its byte offset. What came before is kept:
//! whole chunks only, so a damaged chunk contributes nothing. Written against the MCAP
//! specification (mcap.dev/spec) rather than the `mcap` crate's readers so that offsets are
//! exact and no input can make it panic.
//!
//! For a finished file there is also an indexed read ([`index`], [`scan_indexed`]): the summary
//! says where the chunks holding some channels are, and only those (with the metadata and
//! attachment records) are walked, each checked as in the full walk.
//!
//! Chunks compressed with `zstd` (a Zstandard frame) or `lz4` (an LZ4 frame), as `mcap compress`
//! and other writers leave them, are decompressed ([`decompress`]) into buffers the [`Scan`]
//! owns ([`Scan::inflated`]); their messages' payload ranges point there. Damage inside such a
//! chunk is reported at the chunk record's file offset, the reason naming the offset inside the
//! decompressed records. Uncompressed chunks are walked in place, as before.
//!
//! The same walk can count instead of keep ([`count`]): every record is checked as by [`scan`],
//! but no [`MessageRef`] outlives its chunk — what `inspect` needs, in memory that does not grow
//! with the file; `recover` then walks the accepted chunks again ([`kept_messages`]) to write them.

use std::collections::BTreeMap;
use std::ops::Range;

use crate::metadata::MetadataRecord;

mod compressed;
mod damage;
mod fields;
mod index_check;
mod indexed;
mod resync;
mod walk;

pub(crate) use compressed::decompress;
pub use compressed::MAX_CHUNK_BYTES;
pub use damage::{Damage, Problem};
pub(crate) use indexed::{
    chunk_messages, index, indexed_header, indexed_record, scan_indexed, summary_start,
    ChunkMessage, Index, IndexedRecord, Piece, FOOTER_LEN,
};
pub(crate) use resync::resync;
pub(crate) use walk::{count, kept_messages, kept_source, scan, Rewalk};

pub(crate) const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

pub(crate) mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

fn record_name(opcode: u8) -> &'static str {
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        _ => "unknown",
    }
}

/// A schema record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct SchemaDef {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// A channel record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct ChannelDef {
    pub schema_id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

/// A message: header fields and where its payload lies in the file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct MessageRef {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    /// File offset of the message record.
    pub offset: u64,
    /// Payload bytes: in the file, or (`inflated`) in a decompressed chunk's records.
    pub data: Range<usize>,
    /// Index of the chunk holding it (`None`: outside any chunk).
    pub chunk: Option<u32>,
    /// `Some(i)`: `data` is in [`Scan::inflated`]`[i]` (the message is in a compressed chunk,
    /// and `offset` is that chunk record's).
    pub inflated: Option<u32>,
}

/// An attachment record.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct AttachmentRef {
    pub offset: u64,
    pub log_time: u64,
    pub create_time: u64,
    pub name: String,
    pub media_type: String,
    pub data: Range<usize>,
}

/// The header record.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub(crate) struct Header {
    pub profile: String,
    pub library: String,
}

/// What the messages of one channel add up to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Tally {
    pub count: u64,
    /// Earliest log time.
    pub first: u64,
    /// Latest log time.
    pub last: u64,
}

impl Tally {
    /// Count a message logged at `log_time` on `channel` in `tallies`.
    pub fn add(tallies: &mut BTreeMap<u16, Tally>, channel: u16, log_time: u64) {
        let t = tallies.entry(channel).or_insert(Tally {
            count: 0,
            first: log_time,
            last: log_time,
        });
        t.count += 1;
        t.first = t.first.min(log_time);
        t.last = t.last.max(log_time);
    }
}

/// Everything readable in a file, and where reading stopped if it did.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scan {
    pub len: u64,
    pub header: Header,
    pub schemas: BTreeMap<u16, SchemaDef>,
    pub channels: BTreeMap<u16, ChannelDef>,
    /// `true`: the walk counts messages ([`Self::tally`]) and notes where they are
    /// ([`Self::sources`]) but keeps no [`MessageRef`] — memory that does not grow with the file
    /// (`inspect`, `recover`). Every record is checked the same way either way.
    pub count_only: bool,
    /// In file order (empty when [`Self::count_only`]).
    pub messages: Vec<MessageRef>,
    /// Messages accepted, kept or not.
    pub message_count: u64,
    /// Messages accepted per channel id, kept or not.
    pub tally: BTreeMap<u16, Tally>,
    /// With [`Self::count_only`]: the file offset of every chunk and lone message record whose
    /// messages were accepted, in the order accepted (see [`kept_messages`]).
    pub sources: Vec<u64>,
    pub metadata: Vec<MetadataRecord>,
    pub attachments: Vec<AttachmentRef>,
    /// Number of whole chunks read.
    pub chunks: u32,
    /// Whole chunks read, by compression (`""`: uncompressed).
    pub compressions: BTreeMap<String, u32>,
    /// The decompressed records of the compressed chunks read (see [`MessageRef::inflated`]).
    pub inflated: Vec<Vec<u8>>,
    /// The data end record was reached (and its CRC matched): no message was lost.
    pub data_complete: bool,
    /// End of the last data-section record accepted.
    pub good_end: u64,
    pub damage: Option<Damage>,
}

impl Scan {
    /// The payload of `m`, whose uncompressed data lies in `bytes` (the bytes walked).
    #[inline]
    pub fn payload<'b>(&'b self, bytes: &'b [u8], m: &MessageRef) -> &'b [u8] {
        match m.inflated {
            None => &bytes[m.data.clone()],
            Some(i) => &self.inflated[i as usize][m.data.clone()],
        }
    }
}
