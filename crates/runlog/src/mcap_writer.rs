//! Writing an MCAP file as the recorder lays it out (`FORMAT.md`), straight from the
//! specification (mcap.dev/spec), as `records` reads it.
//!
//! Why not the `mcap` crate's writer: it costs about 0.35 µs per message (many small checksummed
//! writes per record), as much as the whole simulation step of a frame. Here a message record is
//! appended to its chunk's buffer in place — the payload encoded straight into it — and each
//! chunk's CRC is computed once over the finished buffer and combined into the data-section CRC.
//!
//! # Layout
//! Messages go to one of two *lanes*, each with its own open chunk: [`Lane::Project`] (the
//! `/cornerbot/*` channels a replay needs) and [`Lane::Views`] (the Foxglove views). At every
//! [`McapWriter::finish_chunks`] the project chunk is written first, then the views chunk, so a
//! replay reads only the project chunks (found through the summary's chunk indexes) and skips
//! the ~80 % of the file that only Foxglove looks at. A lane's chunk is also finished once it
//! holds more than `max_chunk_bytes`. Chunks are CRC'd (over the uncompressed records, as the
//! spec says), compressed if asked ([`Compression`]; a chunk larger than the readers accept
//! decompressed stays uncompressed), written whole, each followed by its message indexes (one per
//! channel, by channel id). A channel's definition
//! goes into its own lane before its first message (its schema too, unless already written), so
//! every chunk reads on its own given the chunks before it.
//!
//! Everything is determined by the calls made: the same calls give the same bytes.

use std::collections::BTreeMap;
use std::io::{self, Write};

use crate::compression::Compression;
use crate::records::{op, MAGIC};

/// Which chunk sequence a channel's messages go to (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Lane {
    /// The channels a replay needs.
    Project = 0,
    /// Everything else (Foxglove views, log lines).
    Views = 1,
}

/// Append an MCAP record: opcode, length, body.
#[inline]
fn record(
    buf: &mut Vec<u8>,
    opcode: u8,
    body: impl FnOnce(&mut Vec<u8>) -> io::Result<()>,
) -> io::Result<()> {
    buf.push(opcode);
    let len_at = buf.len();
    buf.extend_from_slice(&[0; 8]);
    body(buf)?;
    let len = (buf.len() - len_at - 8) as u64;
    buf[len_at..len_at + 8].copy_from_slice(&len.to_le_bytes());
    Ok(())
}

#[inline]
fn u16(buf: &mut Vec<u8>, v: u16) {
    buf.extend_from_slice(&v.to_le_bytes());
}

#[inline]
fn u32(buf: &mut Vec<u8>, v: u32) {
    buf.extend_from_slice(&v.to_le_bytes());
}

#[inline]
fn u64(buf: &mut Vec<u8>, v: u64) {
    buf.extend_from_slice(&v.to_le_bytes());
}

/// A length-prefixed field (`u32` length); longer than 4 GiB cannot be written.
fn bytes32(buf: &mut Vec<u8>, b: &[u8]) -> io::Result<()> {
    let n = u32::try_from(b.len()).map_err(|_| too_long(b.len()))?;
    u32(buf, n);
    buf.extend_from_slice(b);
    Ok(())
}

fn too_long(n: usize) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("a field of {n} bytes is too long for MCAP"),
    )
}

/// A `Map<string, string>`: `u32` byte length, then the pairs.
fn string_map(buf: &mut Vec<u8>, map: &BTreeMap<String, String>) -> io::Result<()> {
    let mut inner = Vec::new();
    for (k, v) in map {
        bytes32(&mut inner, k.as_bytes())?;
        bytes32(&mut inner, v.as_bytes())?;
    }
    bytes32(buf, &inner)
}

struct Schema {
    name: String,
    encoding: String,
    data: Vec<u8>,
    /// Its record is in a chunk already written to the file.
    written: bool,
}

struct Channel {
    schema_id: u16,
    topic: String,
    encoding: String,
    lane: Lane,
    sequence: u32,
    messages: u64,
}

/// One lane's open chunk.
#[derive(Default)]
struct OpenChunk {
    records: Vec<u8>,
    bounds: Option<(u64, u64)>,
    /// Per channel (index = id − 1): `(log_time, offset in records)` of its messages here.
    index: Vec<Vec<(u64, u64)>>,
    /// Schemas whose record is in `records`.
    schemas: Vec<u16>,
}

struct ChunkIndex {
    start: u64,
    end: u64,
    offset: u64,
    length: u64,
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    /// Uncompressed size of the records.
    records: u64,
    compression: Compression,
    /// Size of the records as written (= `records` when uncompressed).
    compressed: u64,
}

struct AttachmentIndex {
    offset: u64,
    length: u64,
    log_time: u64,
    create_time: u64,
    data_size: u64,
    name: String,
    media_type: String,
}

struct MetadataIndex {
    offset: u64,
    length: u64,
    name: String,
}

/// An MCAP file being written to `W` (see the module docs).
pub(crate) struct McapWriter<W: Write> {
    out: W,
    /// Bytes written so far.
    position: u64,
    /// CRC of everything written so far (the data section, until `finish`).
    data_crc: crc32fast::Hasher,
    max_chunk_bytes: usize,
    compression: Compression,
    /// The compressed records of the chunk being finished (kept for its capacity).
    packed: Vec<u8>,
    schemas: Vec<Schema>,
    channels: Vec<Channel>,
    lanes: [OpenChunk; 2],
    chunk_indexes: Vec<ChunkIndex>,
    attachment_indexes: Vec<AttachmentIndex>,
    metadata_indexes: Vec<MetadataIndex>,
    bounds: Option<(u64, u64)>,
    scratch: Vec<u8>,
}

impl<W: Write> McapWriter<W> {
    /// Start a file: magic and header (empty profile, `library`); chunks compressed with
    /// `compression`.
    pub(crate) fn new(
        out: W,
        library: &str,
        max_chunk_bytes: u64,
        compression: Compression,
    ) -> io::Result<Self> {
        let mut w = Self {
            out,
            position: 0,
            data_crc: crc32fast::Hasher::new(),
            max_chunk_bytes: usize::try_from(max_chunk_bytes).unwrap_or(usize::MAX),
            compression,
            packed: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            lanes: Default::default(),
            chunk_indexes: Vec::new(),
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            bounds: None,
            scratch: Vec::new(),
        };
        let mut head = MAGIC.to_vec();
        record(&mut head, op::HEADER, |b| {
            bytes32(b, b"")?;
            bytes32(b, library.as_bytes())
        })?;
        w.put(&head)?;
        Ok(w)
    }

    /// Write `bytes` to the file (data section).
    fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Register a channel on `topic` with its schema (identical schemas share one id) and
    /// message encoding, its messages going to `lane`. Returns the channel id: 1, 2, … in call
    /// order. The definition records go into the open chunk of `definitions` (`lane`, unless
    /// all definitions are put in one chunk).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn add_channel(
        &mut self,
        definitions: Lane,
        lane: Lane,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: &[u8],
        message_encoding: &str,
    ) -> io::Result<u16> {
        let too_many = || io::Error::new(io::ErrorKind::InvalidInput, "too many channels");
        let schema_id = match self.schemas.iter().position(|s| {
            s.name == schema_name && s.encoding == schema_encoding && s.data == schema_data
        }) {
            Some(i) => i + 1,
            None => {
                self.schemas.push(Schema {
                    name: schema_name.to_owned(),
                    encoding: schema_encoding.to_owned(),
                    data: schema_data.to_vec(),
                    written: false,
                });
                self.schemas.len()
            }
        };
        let schema_id = u16::try_from(schema_id).map_err(|_| too_many())?;
        let id = u16::try_from(self.channels.len() + 1).map_err(|_| too_many())?;
        let chunk = &mut self.lanes[definitions as usize];
        let s = &mut self.schemas[usize::from(schema_id) - 1];
        if !s.written && !chunk.schemas.contains(&schema_id) {
            record(&mut chunk.records, op::SCHEMA, |b| {
                u16(b, schema_id);
                bytes32(b, s.name.as_bytes())?;
                bytes32(b, s.encoding.as_bytes())?;
                bytes32(b, &s.data)
            })?;
            chunk.schemas.push(schema_id);
        }
        record(&mut chunk.records, op::CHANNEL, |b| {
            u16(b, id);
            u16(b, schema_id);
            bytes32(b, topic.as_bytes())?;
            bytes32(b, message_encoding.as_bytes())?;
            string_map(b, &BTreeMap::new())
        })?;
        self.channels.push(Channel {
            schema_id,
            topic: topic.to_owned(),
            encoding: message_encoding.to_owned(),
            lane,
            sequence: 0,
            messages: 0,
        });
        for l in &mut self.lanes {
            l.index.push(Vec::new());
        }
        Ok(id)
    }

    /// Write the next message of channel `id` at `log_time` (publish time = log time; sequence
    /// numbers count per channel from 0); `payload` appends the message data to the buffer it is
    /// given. An unknown channel id is an error.
    pub(crate) fn message(
        &mut self,
        id: u16,
        log_time: u64,
        payload: impl FnOnce(&mut Vec<u8>),
    ) -> io::Result<()> {
        let Some(c) = usize::from(id)
            .checked_sub(1)
            .and_then(|i| self.channels.get_mut(i))
        else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("message on unknown channel {id}"),
            ));
        };
        let lane = c.lane;
        let sequence = c.sequence;
        c.sequence = c.sequence.wrapping_add(1);
        c.messages += 1;
        if self.lanes[lane as usize].records.len() > self.max_chunk_bytes {
            self.finish_chunk(lane)?;
        }
        self.bounds = Some(match self.bounds {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        let chunk = &mut self.lanes[lane as usize];
        chunk.bounds = Some(match chunk.bounds {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
        let offset = chunk.records.len() as u64;
        chunk.index[usize::from(id) - 1].push((log_time, offset));
        record(&mut chunk.records, op::MESSAGE, |b| {
            u16(b, id);
            u32(b, sequence);
            u64(b, log_time);
            u64(b, log_time);
            payload(b);
            Ok(())
        })
    }

    /// Finish both lanes' open chunks (project first), if they hold anything.
    pub(crate) fn finish_chunks(&mut self) -> io::Result<()> {
        self.finish_chunk(Lane::Project)?;
        self.finish_chunk(Lane::Views)
    }

    /// Finish the open chunks and hand everything to the OS.
    pub(crate) fn flush(&mut self) -> io::Result<()> {
        self.finish_chunks()?;
        self.out.flush()
    }

    fn finish_chunk(&mut self, lane: Lane) -> io::Result<()> {
        let mut chunk = std::mem::take(&mut self.lanes[lane as usize]);
        if chunk.records.is_empty() {
            self.lanes[lane as usize] = chunk;
            return Ok(());
        }
        let records = chunk.records.len() as u64;
        let mut crc = crc32fast::Hasher::new();
        crc.update(&chunk.records);
        let (start, end) = chunk.bounds.unwrap_or((0, 0));
        let offset = self.position;
        let mut packed = std::mem::take(&mut self.packed);
        packed.clear();
        let compression = self.compression.compress(&chunk.records, &mut packed);
        let name = compression.mcap_name();
        let body: &[u8] = if compression == Compression::None {
            &chunk.records
        } else {
            &packed
        };
        let stored = body.len() as u64;

        let mut head = std::mem::take(&mut self.scratch);
        head.clear();
        head.push(op::CHUNK);
        // Body: 8 + 8 + 8 + 4 + (4 + name) + 8 bytes of fields, then the (compressed) records.
        u64(&mut head, 40 + name.len() as u64 + stored);
        u64(&mut head, start);
        u64(&mut head, end);
        u64(&mut head, records);
        // The CRC of the uncompressed records.
        u32(&mut head, crc.clone().finalize());
        bytes32(&mut head, name.as_bytes())?;
        u64(&mut head, stored);
        let head_len = head.len() as u64;
        let written = self
            .out
            .write_all(&head)
            .and_then(|()| self.out.write_all(body));
        self.data_crc.update(&head);
        if compression == Compression::None {
            self.data_crc.combine(&crc);
        } else {
            self.data_crc.update(body);
        }
        self.position += head_len + stored;
        self.scratch = head;
        self.packed = packed;
        written?;

        // Message indexes, by channel id.
        let mut indexes = Vec::new();
        let mut message_index_offsets = Vec::new();
        for (i, entries) in chunk.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            // `i + 1` is a channel id, which fits in u16 (`add_channel` checks).
            message_index_offsets.push(((i + 1) as u16, self.position + indexes.len() as u64));
            record(&mut indexes, op::MESSAGE_INDEX, |b| {
                u16(b, (i + 1) as u16);
                let n = entries.len() * 16;
                u32(b, u32::try_from(n).map_err(|_| too_long(n))?);
                for &(t, o) in entries.iter() {
                    u64(b, t);
                    u64(b, o);
                }
                Ok(())
            })?;
            entries.clear();
        }
        self.put(&indexes)?;
        self.chunk_indexes.push(ChunkIndex {
            start,
            end,
            offset,
            length: head_len + stored,
            message_index_offsets,
            message_index_length: indexes.len() as u64,
            records,
            compression,
            compressed: stored,
        });
        for &s in &chunk.schemas {
            self.schemas[usize::from(s) - 1].written = true;
        }
        // Keep the buffers' capacity for the next chunk.
        chunk.records.clear();
        chunk.bounds = None;
        chunk.schemas.clear();
        self.lanes[lane as usize] = chunk;
        Ok(())
    }

    /// Write a metadata record (after finishing the open chunks: metadata sits between chunks).
    pub(crate) fn metadata(
        &mut self,
        name: &str,
        map: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.finish_chunks()?;
        let mut buf = Vec::new();
        record(&mut buf, op::METADATA, |b| {
            bytes32(b, name.as_bytes())?;
            string_map(b, map)
        })?;
        let offset = self.position;
        self.put(&buf)?;
        self.metadata_indexes.push(MetadataIndex {
            offset,
            length: buf.len() as u64,
            name: name.to_owned(),
        });
        Ok(())
    }

    /// Write an attachment record (after finishing the open chunks).
    pub(crate) fn attachment(
        &mut self,
        log_time: u64,
        create_time: u64,
        name: &str,
        media_type: &str,
        data: &[u8],
    ) -> io::Result<()> {
        self.finish_chunks()?;
        let mut buf = Vec::with_capacity(data.len() + name.len() + media_type.len() + 64);
        record(&mut buf, op::ATTACHMENT, |b| {
            let body_start = b.len();
            u64(b, log_time);
            u64(b, create_time);
            bytes32(b, name.as_bytes())?;
            bytes32(b, media_type.as_bytes())?;
            u64(b, data.len() as u64);
            b.extend_from_slice(data);
            let crc = crc32fast::hash(&b[body_start..]);
            u32(b, crc);
            Ok(())
        })?;
        let offset = self.position;
        self.put(&buf)?;
        self.attachment_indexes.push(AttachmentIndex {
            offset,
            length: buf.len() as u64,
            log_time,
            create_time,
            data_size: data.len() as u64,
            name: name.to_owned(),
            media_type: media_type.to_owned(),
        });
        Ok(())
    }

    /// Finish the open chunks, write the data end record, the summary (schemas, channels,
    /// statistics, chunk, attachment and metadata indexes, summary offsets), the footer and the
    /// closing magic; flush and return the writer.
    pub(crate) fn finish(mut self) -> io::Result<W> {
        self.finish_chunks()?;
        let mut end = Vec::new();
        let crc = self.data_crc.clone().finalize();
        record(&mut end, op::DATA_END, |b| {
            u32(b, crc);
            Ok(())
        })?;
        self.put(&end)?;

        let summary_start = self.position;
        let mut s = Vec::new();
        // (opcode, start, length) of each non-empty group of summary records.
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let group = |groups: &mut Vec<(u8, u64, u64)>, s: &[u8], opcode: u8, start: usize| {
            if s.len() > start {
                let length = (s.len() - start) as u64;
                groups.push((opcode, summary_start + start as u64, length));
            }
        };

        let at = s.len();
        for (i, sc) in self.schemas.iter().enumerate() {
            record(&mut s, op::SCHEMA, |b| {
                // Schema ids fit in u16 (`add_channel` checks).
                u16(b, (i + 1) as u16);
                bytes32(b, sc.name.as_bytes())?;
                bytes32(b, sc.encoding.as_bytes())?;
                bytes32(b, &sc.data)
            })?;
        }
        group(&mut groups, &s, op::SCHEMA, at);

        let at = s.len();
        for (i, c) in self.channels.iter().enumerate() {
            record(&mut s, op::CHANNEL, |b| {
                u16(b, (i + 1) as u16);
                u16(b, c.schema_id);
                bytes32(b, c.topic.as_bytes())?;
                bytes32(b, c.encoding.as_bytes())?;
                string_map(b, &BTreeMap::new())
            })?;
        }
        group(&mut groups, &s, op::CHANNEL, at);

        let at = s.len();
        let counts: Vec<(u16, u64)> = self
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.messages > 0)
            .map(|(i, c)| ((i + 1) as u16, c.messages))
            .collect();
        let (start, end) = self.bounds.unwrap_or((0, 0));
        let count = |n: usize| u32::try_from(n).map_err(|_| too_long(n));
        let (schemas, channels) = (self.schemas.len(), self.channels.len());
        let (attachments, metadata) = (self.attachment_indexes.len(), self.metadata_indexes.len());
        let chunks = self.chunk_indexes.len();
        record(&mut s, op::STATISTICS, |b| {
            u64(b, counts.iter().map(|c| c.1).sum());
            // There are no more schemas than channels, whose ids fit in u16.
            u16(b, schemas as u16);
            for n in [channels, attachments, metadata, chunks] {
                u32(b, count(n)?);
            }
            u64(b, start);
            u64(b, end);
            u32(b, count(counts.len() * 10)?);
            for &(id, n) in &counts {
                u16(b, id);
                u64(b, n);
            }
            Ok(())
        })?;
        group(&mut groups, &s, op::STATISTICS, at);

        let at = s.len();
        for c in &self.chunk_indexes {
            record(&mut s, op::CHUNK_INDEX, |b| {
                u64(b, c.start);
                u64(b, c.end);
                u64(b, c.offset);
                u64(b, c.length);
                u32(b, count(c.message_index_offsets.len() * 10)?);
                for &(id, o) in &c.message_index_offsets {
                    u16(b, id);
                    u64(b, o);
                }
                u64(b, c.message_index_length);
                bytes32(b, c.compression.mcap_name().as_bytes())?;
                u64(b, c.compressed);
                u64(b, c.records);
                Ok(())
            })?;
        }
        group(&mut groups, &s, op::CHUNK_INDEX, at);

        let at = s.len();
        for a in &self.attachment_indexes {
            record(&mut s, op::ATTACHMENT_INDEX, |b| {
                u64(b, a.offset);
                u64(b, a.length);
                u64(b, a.log_time);
                u64(b, a.create_time);
                u64(b, a.data_size);
                bytes32(b, a.name.as_bytes())?;
                bytes32(b, a.media_type.as_bytes())
            })?;
        }
        group(&mut groups, &s, op::ATTACHMENT_INDEX, at);

        let at = s.len();
        for m in &self.metadata_indexes {
            record(&mut s, op::METADATA_INDEX, |b| {
                u64(b, m.offset);
                u64(b, m.length);
                bytes32(b, m.name.as_bytes())
            })?;
        }
        group(&mut groups, &s, op::METADATA_INDEX, at);

        let summary_offset_start = summary_start + s.len() as u64;
        for (opcode, start, length) in groups {
            record(&mut s, op::SUMMARY_OFFSET, |b| {
                b.push(opcode);
                u64(b, start);
                u64(b, length);
                Ok(())
            })?;
        }
        s.push(op::FOOTER);
        u64(&mut s, 20);
        u64(&mut s, summary_start);
        u64(&mut s, summary_offset_start);
        let crc = crc32fast::hash(&s);
        u32(&mut s, crc);
        s.extend_from_slice(MAGIC);
        self.put(&s)?;
        self.out.flush()?;
        Ok(self.out)
    }
}
