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

use serde::Serialize;

use crate::metadata::MetadataRecord;

/// Where a log is damaged and how.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, thiserror::Error)]
#[error("byte {offset}: {problem}")]
pub struct Damage {
    /// Byte offset in the file of the record (or field) where reading stopped.
    pub offset: u64,
    /// What is wrong there.
    pub problem: Problem,
}

/// "a" or "an" before a record kind ("an end magic record").
fn article(record: &str) -> &'static str {
    if record.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// A hint for a "file ends inside a record" whose record claims more than any log holds: then
/// the length field itself is damaged (a flipped bit), not the file cut short.
fn length_hint(needed: u64) -> &'static str {
    if needed >= 1 << 40 {
        " (more than 1 TiB: the record's length field is probably corrupt)"
    } else {
        ""
    }
}

/// What is wrong with a damaged log.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, thiserror::Error)]
#[non_exhaustive]
pub enum Problem {
    /// The file does not start with the MCAP magic bytes.
    #[error("not an MCAP file (bad leading magic bytes)")]
    NotMcap,
    /// The file has no bytes at all (a run that was stopped before it wrote anything).
    #[error("the file is empty (0 bytes): nothing was recorded")]
    Empty,
    /// The file ends inside a record: it was cut short (e.g. the writer was killed).
    #[error(
        "file ends inside {} {record} record: {needed} bytes needed, {available} left{}",
        article(record),
        length_hint(*needed)
    )]
    Truncated {
        /// Kind of record.
        record: &'static str,
        /// Bytes the record needs from this offset.
        needed: u64,
        /// Bytes left in the file.
        available: u64,
    },
    /// The file ends between records before the end of the data section: the writer did not
    /// finish (killed, or crashed before `finish`).
    #[error("file ends before the data end record: the writer did not finish")]
    Unfinished,
    /// A record's contents do not parse or contradict the rest of the file.
    #[error("bad {record} record: {reason}")]
    Malformed {
        /// Kind of record.
        record: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A stored checksum does not match the bytes.
    #[error("{what} CRC mismatch: stored {stored:08x}, computed {computed:08x}")]
    BadCrc {
        /// What the checksum covers.
        what: &'static str,
        /// Checksum in the file.
        stored: u32,
        /// Checksum of the bytes read.
        computed: u32,
    },
    /// Valid MCAP this reader does not handle (e.g. a chunk compressed with neither `zstd` nor
    /// `lz4`).
    #[error("unsupported: {0}")]
    Unsupported(String),
}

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

/// Largest decompressed chunk read, bytes (256 MiB). Writers chunk far smaller (the recorder
/// ~1 MiB, the mcap tools a few MiB); a larger `uncompressed_size` is a corrupt length or a
/// decompression bomb, refused before anything is allocated for it.
pub const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// The compressions [`decompress`] reads, as named in a chunk record.
pub const COMPRESSIONS: [&str; 2] = ["zstd", "lz4"];

/// The records of a chunk compressed with `compression`, decompressed: exactly `size` bytes
/// (the chunk's `uncompressed_size`) or an error — never more than `size + 1` bytes are decoded.
pub(crate) fn decompress(compression: &str, data: &[u8], size: u64) -> Result<Vec<u8>, Problem> {
    use std::io::Read;
    let bad = |reason: String| Problem::Malformed {
        record: "chunk",
        reason,
    };
    if !COMPRESSIONS.contains(&compression) {
        return Err(Problem::Unsupported(format!(
            "chunk compressed with `{compression}`; this reader reads uncompressed chunks and \
             those compressed with `zstd` or `lz4`"
        )));
    }
    if size > MAX_CHUNK_BYTES {
        return Err(bad(format!(
            "uncompressed_size {size} of a {compression} chunk is above the {} MiB this reader \
             accepts (a corrupt length, or a decompression bomb)",
            MAX_CHUNK_BYTES >> 20
        )));
    }
    // Grown as decoded: a corrupt size alone allocates little.
    let mut out = Vec::with_capacity((size as usize).min(data.len().saturating_mul(16)));
    let limit = size + 1;
    let decoded = if compression == "lz4" {
        // Concatenated frames decode to the concatenation of their contents.
        lz4_flex::frame::FrameDecoder::new(data)
            .take(limit)
            .read_to_end(&mut out)
            .map(drop)
            .map_err(|e| e.to_string())
    } else {
        zstd_frames(data, limit, &mut out)
    };
    if let Err(e) = decoded {
        return Err(bad(format!("{compression} data does not decode: {e}")));
    }
    if out.len() as u64 != size {
        let got = if out.len() as u64 > size {
            "more".to_owned()
        } else {
            out.len().to_string()
        };
        return Err(bad(format!(
            "{compression} data decodes to {got} bytes, uncompressed_size says {size}"
        )));
    }
    Ok(out)
}

/// Decode the Zstandard frames of `data` one after the other into `out`, at most `limit`
/// bytes in all.
fn zstd_frames(mut data: &[u8], limit: u64, out: &mut Vec<u8>) -> Result<(), String> {
    use std::io::Read;
    while !data.is_empty() && (out.len() as u64) < limit {
        let left = limit - out.len() as u64;
        let decoder =
            ruzstd::decoding::StreamingDecoder::new(&mut data).map_err(|e| e.to_string())?;
        decoder
            .take(left)
            .read_to_end(out)
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// `problem`, found at byte `at` of the decompressed records of a chunk compressed with
/// `compression`: the damage itself is reported at the chunk record.
fn inside(problem: Problem, at: usize, compression: &str) -> Problem {
    match problem {
        Problem::Malformed { record, reason } => Problem::Malformed {
            record,
            reason: format!(
                "{reason} (at byte {at} of the chunk's {compression}-decompressed records)"
            ),
        },
        other => other,
    }
}

/// Reads little-endian fields of one record body.
struct Fields<'a> {
    body: &'a [u8],
    pos: usize,
    record: &'static str,
}

impl<'a> Fields<'a> {
    #[inline]
    fn new(body: &'a [u8], record: &'static str) -> Self {
        Self {
            body,
            pos: 0,
            record,
        }
    }

    fn bad(&self, reason: impl Into<String>) -> Problem {
        Problem::Malformed {
            record: self.record,
            reason: reason.into(),
        }
    }

    #[inline]
    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], Problem> {
        match self.pos.checked_add(n).filter(|&e| e <= self.body.len()) {
            Some(end) => {
                let s = &self.body[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(self.past_end(field)),
        }
    }

    #[cold]
    fn past_end(&self, field: &str) -> Problem {
        self.bad(format!("field `{field}` runs past the end of the record"))
    }

    #[inline]
    fn u16(&mut self, field: &str) -> Result<u16, Problem> {
        let b = self.take(2, field)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    #[inline]
    fn u32(&mut self, field: &str) -> Result<u32, Problem> {
        let b = self.take(4, field)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    #[inline]
    fn u64(&mut self, field: &str) -> Result<u64, Problem> {
        let b = self.take(8, field)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    fn len_u32(&mut self, field: &str) -> Result<usize, Problem> {
        Ok(self.u32(field)? as usize)
    }

    fn len_u64(&mut self, field: &str) -> Result<usize, Problem> {
        let n = self.u64(field)?;
        usize::try_from(n).map_err(|_| self.bad(format!("field `{field}` is too long ({n})")))
    }

    fn string(&mut self, field: &str) -> Result<String, Problem> {
        let n = self.len_u32(field)?;
        let b = self.take(n, field)?;
        std::str::from_utf8(b)
            .map(str::to_owned)
            .map_err(|_| self.bad(format!("field `{field}` is not UTF-8")))
    }

    /// A `Map<string, string>`: byte length, then key/value pairs.
    fn string_map(&mut self, field: &str) -> Result<BTreeMap<String, String>, Problem> {
        let n = self.len_u32(field)?;
        let body = self.take(n, field)?;
        let mut inner = Fields::new(body, self.record);
        let mut map = BTreeMap::new();
        while inner.pos < body.len() {
            let k = inner.string(field)?;
            let v = inner.string(field)?;
            if map.insert(k, v).is_some() {
                return Err(self.bad(format!("field `{field}` repeats a key")));
            }
        }
        Ok(map)
    }

    /// Byte range (within the body) of the next `n` bytes.
    fn range(&mut self, n: usize, field: &str) -> Result<Range<usize>, Problem> {
        let start = self.pos;
        self.take(n, field)?;
        Ok(start..self.pos)
    }

    fn end(&self) -> Result<(), Problem> {
        if self.pos == self.body.len() {
            Ok(())
        } else {
            Err(self.bad(format!(
                "{} unexpected bytes at the end of the record",
                self.body.len() - self.pos
            )))
        }
    }
}

/// One framed record: opcode, body range (in `bytes`), and the offset just past it.
struct Frame {
    opcode: u8,
    body: Range<usize>,
}

/// Frame the record at `pos` of `bytes` (which ends at `limit`).
#[inline]
fn frame(bytes: &[u8], pos: usize, limit: usize) -> Result<Frame, Problem> {
    let available = (limit - pos) as u64;
    if available < 9 {
        let record = bytes.get(pos).map_or("unknown", |&o| record_name(o));
        return Err(Problem::Truncated {
            record,
            needed: 9,
            available,
        });
    }
    let opcode = bytes[pos];
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[pos + 1..pos + 9]);
    let len = u64::from_le_bytes(len);
    let needed = len.saturating_add(9);
    if needed > available {
        return Err(Problem::Truncated {
            record: record_name(opcode),
            needed,
            available,
        });
    }
    let start = pos + 9;
    Ok(Frame {
        opcode,
        body: start..start + len as usize,
    })
}

/// Definitions and messages of one chunk, committed only when the whole chunk is good.
#[derive(Default)]
struct Staged {
    schemas: BTreeMap<u16, SchemaDef>,
    channels: BTreeMap<u16, ChannelDef>,
    messages: Vec<MessageRef>,
    /// The chunk's compression (`""`: none).
    compression: String,
    /// A compressed chunk's records, decompressed (its messages' data are ranges in it).
    inflated: Option<Vec<u8>>,
}

impl Staged {
    /// The chunk defines a schema or channel that `known` (the summary's) does not: a chunk may
    /// not contradict the summary.
    fn contradicts(&self, known: &Scan) -> bool {
        self.schemas.keys().any(|k| !known.schemas.contains_key(k))
            || self
                .channels
                .keys()
                .any(|k| !known.channels.contains_key(k))
    }
}

struct Walker<'a> {
    bytes: &'a [u8],
    out: Scan,
}

impl Walker<'_> {
    fn schema(&self, staged: &Staged, id: u16) -> bool {
        self.out.schemas.contains_key(&id) || staged.schemas.contains_key(&id)
    }

    fn define_schema(&self, staged: &mut Staged, body: &[u8]) -> Result<(), Problem> {
        let mut f = Fields::new(body, "schema");
        let id = f.u16("id")?;
        let name = f.string("name")?;
        let encoding = f.string("encoding")?;
        let n = f.len_u32("data")?;
        let data = f.take(n, "data")?.to_vec();
        f.end()?;
        if id == 0 {
            return Err(f.bad("schema id 0 is reserved"));
        }
        let def = SchemaDef {
            name,
            encoding,
            data,
        };
        match self.out.schemas.get(&id).or(staged.schemas.get(&id)) {
            Some(old) if *old != def => Err(f.bad(format!("schema {id} redefined differently"))),
            Some(_) => Ok(()),
            None => {
                staged.schemas.insert(id, def);
                Ok(())
            }
        }
    }

    fn define_channel(&self, staged: &mut Staged, body: &[u8]) -> Result<(), Problem> {
        let mut f = Fields::new(body, "channel");
        let id = f.u16("id")?;
        let schema_id = f.u16("schema_id")?;
        let topic = f.string("topic")?;
        let message_encoding = f.string("message_encoding")?;
        let metadata = f.string_map("metadata")?;
        f.end()?;
        if schema_id != 0 && !self.schema(staged, schema_id) {
            return Err(f.bad(format!(
                "channel {id} ({topic}) names unknown schema {schema_id}"
            )));
        }
        let def = ChannelDef {
            schema_id,
            topic,
            message_encoding,
            metadata,
        };
        match self.out.channels.get(&id).or(staged.channels.get(&id)) {
            Some(old) if *old != def => Err(f.bad(format!("channel {id} redefined differently"))),
            Some(_) => Ok(()),
            None => {
                staged.channels.insert(id, def);
                Ok(())
            }
        }
    }

    /// The message record whose body is `body` of `bytes` (the file, or a decompressed chunk's
    /// records: `inflated`).
    #[allow(clippy::too_many_arguments)]
    fn message(
        &self,
        staged: &mut Staged,
        bytes: &[u8],
        body: Range<usize>,
        offset: u64,
        chunk: Option<u32>,
        inflated: bool,
    ) -> Result<(), Problem> {
        let mut f = Fields::new(&bytes[body.clone()], "message");
        let channel_id = f.u16("channel_id")?;
        let sequence = f.u32("sequence")?;
        let log_time = f.u64("log_time")?;
        let publish_time = f.u64("publish_time")?;
        if !staged.channels.contains_key(&channel_id)
            && !self.out.channels.contains_key(&channel_id)
        {
            return Err(f.bad(format!("message on unknown channel {channel_id}")));
        }
        staged.messages.push(MessageRef {
            channel_id,
            sequence,
            log_time,
            publish_time,
            offset,
            data: body.start + f.pos..body.end,
            chunk,
            inflated: inflated.then_some(0),
        });
        Ok(())
    }

    /// Accept `staged`, read from the record at file offset `pos`.
    fn commit(&mut self, mut staged: Staged, pos: usize) {
        self.out.schemas.extend(staged.schemas);
        self.out.channels.extend(staged.channels);
        for m in &staged.messages {
            Tally::add(&mut self.out.tally, m.channel_id, m.log_time);
        }
        self.out.message_count += staged.messages.len() as u64;
        if self.out.count_only {
            if !staged.messages.is_empty() {
                self.out.sources.push(pos as u64);
            }
            // The messages (and a compressed chunk's records) end with the chunk.
            return;
        }
        if let Some(buf) = staged.inflated {
            let i = Some(self.out.inflated.len() as u32);
            for m in &mut staged.messages {
                m.inflated = i;
            }
            self.out.inflated.push(buf);
        }
        self.out.messages.extend(staged.messages);
    }

    /// Commit a whole chunk's contents, counting the chunk.
    fn commit_chunk(&mut self, mut staged: Staged, pos: usize) {
        let compression = std::mem::take(&mut staged.compression);
        self.commit(staged, pos);
        self.out.chunks += 1;
        *self.out.compressions.entry(compression).or_default() += 1;
    }

    /// Parse a chunk record and its contents; returns the staged contents.
    fn chunk(&self, pos: usize, body: Range<usize>) -> Result<Staged, Damage> {
        let at = |problem| Damage {
            offset: pos as u64,
            problem,
        };
        let mut f = Fields::new(&self.bytes[body.clone()], "chunk");
        let start_time = f.u64("message_start_time").map_err(at)?;
        let end_time = f.u64("message_end_time").map_err(at)?;
        let uncompressed_size = f.u64("uncompressed_size").map_err(at)?;
        let crc = f.u32("uncompressed_crc").map_err(at)?;
        let compression = f.string("compression").map_err(at)?;
        let n = f.len_u64("records").map_err(at)?;
        let records = f.range(n, "records").map_err(at)?;
        f.end().map_err(at)?;
        let records = body.start + records.start..body.start + records.end;
        let chunk = Some(self.out.chunks);
        let mut staged = Staged::default();
        if compression.is_empty() {
            if uncompressed_size != n as u64 {
                return Err(at(f.bad(format!(
                    "uncompressed_size {uncompressed_size} differs from the {n} bytes of records"
                ))));
            }
            if crc != 0 {
                let computed = crc32fast::hash(&self.bytes[records.clone()]);
                if computed != crc {
                    return Err(at(Problem::BadCrc {
                        what: "chunk",
                        stored: crc,
                        computed,
                    }));
                }
            }
            self.chunk_records(&mut staged, self.bytes, records, None, chunk)?;
        } else {
            let inflated =
                decompress(&compression, &self.bytes[records], uncompressed_size).map_err(at)?;
            if crc != 0 {
                let computed = crc32fast::hash(&inflated);
                if computed != crc {
                    return Err(at(Problem::BadCrc {
                        what: if compression == "lz4" {
                            "decompressed lz4 chunk"
                        } else {
                            "decompressed zstd chunk"
                        },
                        stored: crc,
                        computed,
                    }));
                }
            }
            let all = 0..inflated.len();
            let place = Some((pos, compression.as_str()));
            self.chunk_records(&mut staged, &inflated, all, place, chunk)?;
            staged.inflated = Some(inflated);
        }
        staged.compression = compression;
        if let Some(m) = staged
            .messages
            .iter()
            .find(|m| m.log_time < start_time || m.log_time > end_time)
        {
            return Err(Damage {
                offset: m.offset,
                problem: Problem::Malformed {
                    record: "message",
                    reason: format!(
                        "log time {} outside its chunk's range {start_time}..={end_time}",
                        m.log_time
                    ),
                },
            });
        }
        Ok(staged)
    }

    /// Walk the records of a chunk, `range` of `bytes`: the file (`compressed`: `None`), or the
    /// decompressed records of the compressed chunk record at file offset `compressed.0`.
    fn chunk_records(
        &self,
        staged: &mut Staged,
        bytes: &[u8],
        range: Range<usize>,
        compressed: Option<(usize, &str)>,
        chunk: Option<u32>,
    ) -> Result<(), Damage> {
        let mut p = range.start;
        while p < range.end {
            let inner_at = |problem| match compressed {
                None => Damage {
                    offset: p as u64,
                    problem,
                },
                Some((chunk_at, compression)) => Damage {
                    offset: chunk_at as u64,
                    problem: inside(problem, p, compression),
                },
            };
            let fr = frame(bytes, p, range.end).map_err(|problem| match problem {
                // Inside a chunk the length was already checked, so running out is corruption.
                Problem::Truncated { record, .. } => Problem::Malformed {
                    record,
                    reason: "runs past the end of its chunk".into(),
                },
                other => other,
            });
            let fr = fr.map_err(inner_at)?;
            let b = &bytes[fr.body.clone()];
            let offset = compressed.map_or(p, |c| c.0) as u64;
            let r = match fr.opcode {
                op::SCHEMA => self.define_schema(staged, b),
                op::CHANNEL => self.define_channel(staged, b),
                op::MESSAGE => self.message(
                    staged,
                    bytes,
                    fr.body.clone(),
                    offset,
                    chunk,
                    compressed.is_some(),
                ),
                o if o >= 0x80 => Ok(()),
                o => Err(Problem::Malformed {
                    record: record_name(o),
                    reason: format!("opcode {o:#04x} is not allowed inside a chunk"),
                }),
            };
            r.map_err(inner_at)?;
            p = fr.body.end;
        }
        Ok(())
    }

    fn metadata(&mut self, pos: usize, body: &[u8]) -> Result<(), Problem> {
        let mut f = Fields::new(body, "metadata");
        let name = f.string("name")?;
        let entries = f.string_map("metadata")?;
        f.end()?;
        self.out.metadata.push(MetadataRecord {
            name,
            entries,
            offset: pos as u64,
        });
        Ok(())
    }

    fn attachment(&mut self, pos: usize, body: Range<usize>) -> Result<(), Problem> {
        let b = &self.bytes[body.clone()];
        let mut f = Fields::new(b, "attachment");
        let log_time = f.u64("log_time")?;
        let create_time = f.u64("create_time")?;
        let name = f.string("name")?;
        let media_type = f.string("media_type")?;
        let n = f.len_u64("data")?;
        let data = f.range(n, "data")?;
        let crc_at = f.pos;
        let crc = f.u32("crc")?;
        f.end()?;
        if crc != 0 {
            let computed = crc32fast::hash(&b[..crc_at]);
            if computed != crc {
                return Err(Problem::BadCrc {
                    what: "attachment",
                    stored: crc,
                    computed,
                });
            }
        }
        self.out.attachments.push(AttachmentRef {
            offset: pos as u64,
            log_time,
            create_time,
            name,
            media_type,
            data: body.start + data.start..body.start + data.end,
        });
        Ok(())
    }

    /// The data section: from after the leading magic to the data end record.
    /// Returns the offset just past the data end record.
    fn data_section(&mut self) -> Result<usize, Damage> {
        self.data_section_from(MAGIC.len(), false)
    }

    /// The data section from `start`; `resumed`: after a damaged stretch (see [`resync`]), so
    /// there is no header to expect and the data-section CRC cannot match.
    fn data_section_from(&mut self, start: usize, resumed: bool) -> Result<usize, Damage> {
        let len = self.bytes.len();
        let mut pos = start;
        let mut first = !resumed;
        loop {
            let at = |problem| Damage {
                offset: pos as u64,
                problem,
            };
            if pos == len {
                return Err(at(Problem::Unfinished));
            }
            let fr = frame(self.bytes, pos, len).map_err(at)?;
            let body = &self.bytes[fr.body.clone()];
            if first && fr.opcode != op::HEADER {
                return Err(at(Problem::Malformed {
                    record: record_name(fr.opcode),
                    reason: "the first record must be the header".into(),
                }));
            }
            match fr.opcode {
                op::HEADER if first => {
                    let mut f = Fields::new(body, "header");
                    let profile = f.string("profile").map_err(at)?;
                    let library = f.string("library").map_err(at)?;
                    f.end().map_err(at)?;
                    self.out.header = Header { profile, library };
                }
                op::SCHEMA | op::CHANNEL | op::MESSAGE => {
                    let mut staged = Staged::default();
                    match fr.opcode {
                        op::SCHEMA => self.define_schema(&mut staged, body),
                        op::CHANNEL => self.define_channel(&mut staged, body),
                        _ => self.message(
                            &mut staged,
                            self.bytes,
                            fr.body.clone(),
                            pos as u64,
                            None,
                            false,
                        ),
                    }
                    .map_err(at)?;
                    self.commit(staged, pos);
                }
                op::CHUNK => {
                    let staged = self.chunk(pos, fr.body.clone())?;
                    self.commit_chunk(staged, pos);
                }
                op::MESSAGE_INDEX => {
                    let mut f = Fields::new(body, "message index");
                    f.u16("channel_id").map_err(at)?;
                    let n = f.len_u32("records").map_err(at)?;
                    f.take(n, "records").map_err(at)?;
                    f.end().map_err(at)?;
                    if n % 16 != 0 {
                        return Err(at(f.bad("records are not (u64, u64) pairs")));
                    }
                }
                op::ATTACHMENT => self.attachment(pos, fr.body.clone()).map_err(at)?,
                op::METADATA => self.metadata(pos, body).map_err(at)?,
                op::DATA_END => {
                    let mut f = Fields::new(body, "data end");
                    let crc = f.u32("data_section_crc").map_err(at)?;
                    f.end().map_err(at)?;
                    if crc != 0 && !resumed {
                        let computed = crc32fast::hash(&self.bytes[..pos]);
                        if computed != crc {
                            return Err(at(Problem::BadCrc {
                                what: "data section",
                                stored: crc,
                                computed,
                            }));
                        }
                    }
                    self.out.good_end = fr.body.end as u64;
                    return Ok(fr.body.end);
                }
                o if o >= 0x80 => {}
                o => {
                    return Err(at(Problem::Malformed {
                        record: record_name(o),
                        reason: format!("opcode {o:#04x} is not allowed in the data section"),
                    }))
                }
            }
            first = false;
            pos = fr.body.end;
            self.out.good_end = pos as u64;
        }
    }

    /// The summary section, footer and trailing magic, starting at `start`.
    fn summary_section(&mut self, start: usize) -> Result<(), Damage> {
        let len = self.bytes.len();
        let mut pos = start;
        // Definitions the summary alone holds (a writer may put a channel without messages only
        // there) count in the statistics, so the statistics are checked at the footer.
        let mut defs = Staged::default();
        let mut statistics = None;
        loop {
            let at = |problem| Damage {
                offset: pos as u64,
                problem,
            };
            if pos == len {
                return Err(at(Problem::Truncated {
                    record: "footer",
                    needed: 29,
                    available: 0,
                }));
            }
            let fr = frame(self.bytes, pos, len).map_err(at)?;
            let body = &self.bytes[fr.body.clone()];
            match fr.opcode {
                op::FOOTER => {
                    self.commit(std::mem::take(&mut defs), pos);
                    if let Some((stats_at, stats)) = statistics {
                        self.statistics(&self.bytes[stats])
                            .map_err(|problem| Damage {
                                offset: stats_at as u64,
                                problem,
                            })?;
                    }
                    let mut f = Fields::new(body, "footer");
                    let summary_start = f.u64("summary_start").map_err(at)?;
                    let summary_offset_start = f.u64("summary_offset_start").map_err(at)?;
                    let crc_at = fr.body.start + f.pos;
                    let crc = f.u32("summary_crc").map_err(at)?;
                    f.end().map_err(at)?;
                    let expected_start = if pos == start { 0 } else { start as u64 };
                    if summary_start != expected_start {
                        return Err(at(f.bad(format!(
                            "summary_start is {summary_start}, the summary starts at {expected_start}"
                        ))));
                    }
                    if summary_offset_start != 0
                        && !(start as u64..=pos as u64).contains(&summary_offset_start)
                    {
                        return Err(at(f.bad(format!(
                            "summary_offset_start {summary_offset_start} is outside the summary"
                        ))));
                    }
                    if crc != 0 {
                        let computed = crc32fast::hash(&self.bytes[start..crc_at]);
                        if computed != crc {
                            return Err(at(Problem::BadCrc {
                                what: "summary section",
                                stored: crc,
                                computed,
                            }));
                        }
                    }
                    let tail = &self.bytes[fr.body.end..];
                    let magic_at = Damage {
                        offset: fr.body.end as u64,
                        problem: Problem::NotMcap,
                    };
                    return if tail.len() < MAGIC.len() && MAGIC.starts_with(tail) {
                        Err(Damage {
                            problem: Problem::Truncated {
                                record: "end magic",
                                needed: MAGIC.len() as u64,
                                available: tail.len() as u64,
                            },
                            ..magic_at
                        })
                    } else if !tail.starts_with(MAGIC) {
                        Err(Damage {
                            problem: Problem::Malformed {
                                record: "end magic",
                                reason: "the file does not end with the MCAP magic bytes".into(),
                            },
                            ..magic_at
                        })
                    } else if tail.len() > MAGIC.len() {
                        Err(Damage {
                            offset: (fr.body.end + MAGIC.len()) as u64,
                            problem: Problem::Malformed {
                                record: "end magic",
                                reason: format!(
                                    "{} bytes after the end magic",
                                    tail.len() - MAGIC.len()
                                ),
                            },
                        })
                    } else {
                        Ok(())
                    };
                }
                op::STATISTICS => statistics = Some((pos, fr.body.clone())),
                op::SCHEMA => self.define_schema(&mut defs, body).map_err(at)?,
                op::CHANNEL => self.define_channel(&mut defs, body).map_err(at)?,
                op::CHUNK_INDEX
                | op::ATTACHMENT_INDEX
                | op::METADATA_INDEX
                | op::SUMMARY_OFFSET => {}
                o if o >= 0x80 => {}
                o => {
                    return Err(at(Problem::Malformed {
                        record: record_name(o),
                        reason: format!("opcode {o:#04x} is not allowed in the summary section"),
                    }))
                }
            }
            pos = fr.body.end;
        }
    }

    /// Check the statistics record against what the data section held.
    fn statistics(&self, body: &[u8]) -> Result<(), Problem> {
        let mut f = Fields::new(body, "statistics");
        let message_count = f.u64("message_count")?;
        let schema_count = f.u16("schema_count")?;
        let channel_count = f.u32("channel_count")?;
        let attachment_count = f.u32("attachment_count")?;
        let metadata_count = f.u32("metadata_count")?;
        let chunk_count = f.u32("chunk_count")?;
        f.u64("message_start_time")?;
        f.u64("message_end_time")?;
        let n = f.len_u32("channel_message_counts")?;
        let counts = f.take(n, "channel_message_counts")?;
        f.end()?;
        if n % 10 != 0 {
            return Err(f.bad("channel_message_counts are not (u16, u64) pairs"));
        }
        let o = &self.out;
        let checks = [
            ("messages", message_count, o.message_count),
            ("schemas", schema_count.into(), o.schemas.len() as u64),
            ("channels", channel_count.into(), o.channels.len() as u64),
            (
                "attachments",
                attachment_count.into(),
                o.attachments.len() as u64,
            ),
            (
                "metadata records",
                metadata_count.into(),
                o.metadata.len() as u64,
            ),
            ("chunks", chunk_count.into(), o.chunks.into()),
        ];
        for (what, said, found) in checks {
            if said != found {
                return Err(f.bad(format!(
                    "says {said} {what}, the data section holds {found}"
                )));
            }
        }
        let mut found: BTreeMap<u16, u64> = o.tally.iter().map(|(&id, t)| (id, t.count)).collect();
        for pair in counts.chunks_exact(10) {
            let id = u16::from_le_bytes([pair[0], pair[1]]);
            let mut c = [0u8; 8];
            c.copy_from_slice(&pair[2..]);
            let said = u64::from_le_bytes(c);
            let got = found.remove(&id).unwrap_or(0);
            if said != got {
                return Err(f.bad(format!(
                    "says {said} messages on channel {id}, the data section holds {got}"
                )));
            }
        }
        if let Some((id, got)) = found.into_iter().find(|&(_, c)| c > 0) {
            return Err(f.bad(format!("omits channel {id}, which holds {got} messages")));
        }
        Ok(())
    }
}

/// After damage in the data section, the whole chunks beyond it: from just past the last record
/// accepted, the next offset where a chunk record frames and checks (a stored CRC that matches,
/// its records against the definitions read so far), and every record the walk accepts from
/// there on, again and again to the end of the data section. `scan`'s messages and chunks are
/// extended (its damage stays the first). For `recover`: one flipped
/// length field or torn write mid-file need not lose the rest of the run. The summary is not
/// read (`recover` writes its own).
pub(crate) fn resync(bytes: &[u8], scan: &mut Scan) -> Resynced {
    let mut done = Resynced::default();
    let mut w = Walker {
        bytes,
        out: std::mem::take(scan),
    };
    let first_damage = w.out.damage.clone();
    while !w.out.data_complete && w.out.damage.is_some() {
        let from = w.out.good_end as usize;
        let Some(next) = next_chunk(&w, from + 1) else {
            break;
        };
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
}

/// The first offset from `from` where a chunk record frames, has a stored CRC, and checks.
fn next_chunk(w: &Walker<'_>, from: usize) -> Option<usize> {
    let len = w.bytes.len();
    (from..len).find(|&p| {
        w.bytes[p] == op::CHUNK
            && frame(w.bytes, p, len).is_ok_and(|fr| {
                // A stored CRC of 0 means "not computed": nothing to tell a chunk from noise.
                let crc_at = fr.body.start + 24;
                w.bytes.get(crc_at..crc_at + 4).is_some_and(|c| c != [0; 4])
                    && w.chunk(p, fr.body).is_ok()
            })
    })
}

/// Walk `bytes` as an MCAP file, keeping a [`MessageRef`] per message.
pub(crate) fn scan(bytes: &[u8]) -> Scan {
    walk(bytes, false)
}

/// Walk `bytes` as [`scan`] does, checking every record the same way, but only counting the
/// messages (see [`Scan::count_only`]).
pub(crate) fn count(bytes: &[u8]) -> Scan {
    walk(bytes, true)
}

fn walk(bytes: &[u8], count_only: bool) -> Scan {
    let mut w = Walker {
        bytes,
        out: Scan {
            len: bytes.len() as u64,
            count_only,
            ..Scan::default()
        },
    };
    if !bytes.starts_with(MAGIC) {
        let problem = if bytes.is_empty() {
            Problem::Empty
        } else if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            Problem::Truncated {
                record: "leading magic",
                needed: MAGIC.len() as u64,
                available: bytes.len() as u64,
            }
        } else {
            Problem::NotMcap
        };
        w.out.damage = Some(Damage { offset: 0, problem });
        return w.out;
    }
    w.out.good_end = MAGIC.len() as u64;
    match w.data_section() {
        Ok(summary_start) => {
            w.out.data_complete = true;
            if let Err(d) = w.summary_section(summary_start) {
                w.out.damage = Some(d);
            }
        }
        Err(d) => w.out.damage = Some(d),
    }
    w.out
}

/// The messages a counting walk ([`count`], then perhaps [`resync`]) of `bytes` accepted, in
/// the order it accepted them, each given to `each` with its payload: the records of
/// [`Scan::sources`] are walked again, one at a time, with the same code. A message's `chunk` is
/// the index of its source when that is a chunk (`None`: a message outside any chunk), so
/// consecutive messages share it exactly when they share a chunk.
pub(crate) fn kept_messages<E>(
    bytes: &[u8],
    scan: &mut Scan,
    mut each: impl FnMut(&MessageRef, &[u8]) -> Result<(), E>,
) -> Result<(), Rewalk<E>> {
    for i in 0..scan.sources.len() {
        kept_source(bytes, scan, i, &mut each)?;
    }
    Ok(())
}

/// The messages of source `i` (of [`Scan::sources`]) of a counting walk of `bytes`, as
/// [`kept_messages`] gives them: one chunk (or lone message) at a time, for a reader that
/// pulls.
pub(crate) fn kept_source<E>(
    bytes: &[u8],
    scan: &mut Scan,
    i: usize,
    mut each: impl FnMut(&MessageRef, &[u8]) -> Result<(), E>,
) -> Result<(), Rewalk<E>> {
    let Some(&pos) = scan.sources.get(i) else {
        return Ok(());
    };
    let w = Walker {
        bytes,
        out: std::mem::take(scan),
    };
    let result = (|| {
        let changed = Err(Rewalk::Changed(pos));
        let Ok(p) = usize::try_from(pos) else {
            return changed;
        };
        let Ok(fr) = frame(bytes, p, bytes.len()) else {
            return changed;
        };
        let (staged, chunk) = match fr.opcode {
            op::CHUNK => match w.chunk(p, fr.body) {
                Ok(staged) => (staged, u32::try_from(i).ok()),
                Err(_) => return changed,
            },
            op::MESSAGE => {
                let mut staged = Staged::default();
                if w.message(&mut staged, bytes, fr.body, pos, None, false)
                    .is_err()
                {
                    return changed;
                }
                (staged, None)
            }
            _ => return changed,
        };
        for m in &staged.messages {
            let data = match &staged.inflated {
                None => bytes.get(m.data.clone()),
                Some(buf) => buf.get(m.data.clone()),
            };
            let Some(data) = data else {
                return changed;
            };
            let m = MessageRef { chunk, ..m.clone() };
            each(&m, data).map_err(Rewalk::Stopped)?;
        }
        Ok(())
    })();
    *scan = w.out;
    result
}

/// Why [`kept_messages`] stopped.
#[derive(Debug)]
pub(crate) enum Rewalk<E> {
    /// The record at this file offset no longer reads as it did (the bytes changed between the
    /// walks).
    Changed(u64),
    /// `each` failed.
    Stopped(E),
}

// ---------------------------------------------------------------------------------------------
// Indexed reading: only the parts of a finished file a reader wants, found through its summary.

/// Bytes of the footer record and the closing magic.
pub(crate) const FOOTER_LEN: usize = 9 + 20 + MAGIC.len();
/// Bytes of the data end record.
const DATA_END_LEN: usize = 9 + 4;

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
    defs: Staged,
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
    let w = Walker {
        bytes: tail,
        out: Scan::default(),
    };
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
    let mut w = Walker {
        bytes,
        out: std::mem::take(known),
    };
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
    let mut w = Walker {
        bytes,
        out: Scan {
            len: len as u64,
            ..Scan::default()
        },
    };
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
    use proptest::prelude::*;

    /// A recorder log of `frames` 20 ms frames with commands and poses, a chunk per 100 ms
    /// (compressed logs: tests/big_logs.rs).
    fn recorded(frames: u32) -> Vec<u8> {
        use crate::recorder::{Recorder, RecorderConfig};
        let config = RecorderConfig {
            chunk_policy: crate::ChunkPolicy {
                flush_period_ns: 100_000_000,
                ..crate::ChunkPolicy::default()
            },
            ..RecorderConfig::default()
        };
        let mut rec = Recorder::new(std::io::Cursor::new(Vec::new()), config).unwrap();
        for i in 0..frames {
            let t = u64::from(i) * 20_000_000;
            let frame = hal::SensorFrame {
                seq: i,
                board_time_us: t / 1000,
                ranges: [i as u16; 5],
                encoders: [i as i32, 0],
            };
            rec.record_frame(t, &frame).unwrap();
            let cmd = hal::MotorCommand {
                seq: i,
                wheels: [0.1, -0.1],
            };
            rec.record_command(t, &cmd).unwrap();
            rec.record_odometry(t, &hal::Pose2::new(f64::from(i), 0.0, 0.0))
                .unwrap();
        }
        rec.finish().unwrap().into_inner()
    }

    #[test]
    fn the_counting_walk_keeps_no_message_and_counts_what_the_full_walk_keeps() {
        let bytes = recorded(500);
        let full = scan(&bytes);
        let mut counted = count(&bytes);
        assert!(full.damage.is_none() && counted.damage.is_none());
        // What `inspect` needs, and no per-message storage: at most one source per chunk.
        assert!(counted.messages.is_empty() && counted.inflated.is_empty());
        assert!(counted.sources.len() as u32 <= counted.chunks);
        assert!(counted.message_count >= 1500);
        assert_eq!(counted.message_count, full.messages.len() as u64);
        assert_eq!(counted.tally, full.tally);
        let mut tally: BTreeMap<u16, Tally> = BTreeMap::new();
        for m in &full.messages {
            Tally::add(&mut tally, m.channel_id, m.log_time);
        }
        assert_eq!(counted.tally, tally);
        // Walked again from the sources: the messages the full walk kept, in its order.
        let mut again = Vec::new();
        kept_messages(&bytes, &mut counted, |m, data| {
            again.push((
                m.channel_id,
                m.sequence,
                m.log_time,
                m.offset,
                data.to_vec(),
            ));
            Ok::<(), ()>(())
        })
        .expect("the bytes did not change");
        let want: Vec<_> = full
            .messages
            .iter()
            .map(|m| {
                let data = full.payload(&bytes, m).to_vec();
                (m.channel_id, m.sequence, m.log_time, m.offset, data)
            })
            .collect();
        assert_eq!(again, want);
        // Damage is found at the same place either way.
        for cut in [bytes.len() / 3, bytes.len() - 20] {
            let (a, b) = (scan(&bytes[..cut]), count(&bytes[..cut]));
            assert_eq!(a.damage, b.damage);
            assert_eq!(a.chunks, b.chunks);
            assert_eq!(a.messages.len() as u64, b.message_count);
        }
    }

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

    #[test]
    fn an_absurd_record_length_is_called_corrupt_not_cut() {
        let cut = Problem::Truncated {
            record: "chunk",
            needed: 20_000,
            available: 5_000,
        };
        assert!(!cut.to_string().contains("corrupt"), "{cut}");
        let flipped = Problem::Truncated {
            record: "chunk",
            needed: u64::MAX,
            available: 5_000,
        };
        assert!(
            flipped
                .to_string()
                .contains("length field is probably corrupt"),
            "{flipped}"
        );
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
