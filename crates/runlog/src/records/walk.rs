//! The strict walk itself ([`Walker`]): the data section record by record, each chunk staged and
//! committed only when whole, then the summary section, footer and end magic, checked against
//! what was read. Its entry points: [`scan`] (keeping a [`MessageRef`] per message), [`count`]
//! (counting only), and [`kept_messages`] / [`kept_source`] (walking again what a counting walk
//! accepted). Stepping past damage for `recover` is [`resync`](super::resync::resync); the
//! message indexes after each chunk are checked by [`check_message_index`].

use std::collections::BTreeMap;
use std::ops::Range;

use super::compressed::inside;
use super::fields::{frame, Fields};
use super::index_check::{check_message_index, ChunkMessages};
use super::{
    decompress, op, record_name, AttachmentRef, ChannelDef, Damage, Header, MessageRef, Problem,
    Scan, SchemaDef, Tally, MAGIC,
};
use crate::metadata::MetadataRecord;

/// Definitions and messages of one chunk, committed only when the whole chunk is good.
#[derive(Default)]
pub(super) struct Staged {
    pub(super) schemas: BTreeMap<u16, SchemaDef>,
    pub(super) channels: BTreeMap<u16, ChannelDef>,
    pub(super) messages: Vec<MessageRef>,
    /// The chunk's compression (`""`: none).
    pub(super) compression: String,
    /// A compressed chunk's records, decompressed (its messages' data are ranges in it).
    pub(super) inflated: Option<Vec<u8>>,
    /// Each message of a chunk as its message index names it: (channel, offset in the chunk's
    /// uncompressed records, log time), in record order.
    pub(super) indexed: Vec<(u16, u64, u64)>,
    /// Channels the chunk defines again, as already known: for [`Walker::adopted`].
    pub(super) redefined: Vec<u16>,
}

impl Staged {
    /// The chunk defines a schema or channel that `known` (the summary's) does not: a chunk may
    /// not contradict the summary.
    pub(super) fn contradicts(&self, known: &Scan) -> bool {
        self.schemas.keys().any(|k| !known.schemas.contains_key(k))
            || self
                .channels
                .keys()
                .any(|k| !known.channels.contains_key(k))
    }
}

pub(super) struct Walker<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) out: Scan,
    /// The chunk the message indexes being read belong to (`None` once another record came).
    after_chunk: Option<ChunkMessages>,
    /// Channels whose definitions were taken from the summary and that no record accepted since
    /// has defined (`resync`): the definitions the damage took.
    pub(super) adopted: std::collections::BTreeSet<u16>,
}

impl<'a> Walker<'a> {
    pub(super) fn new(bytes: &'a [u8], out: Scan) -> Self {
        Walker {
            bytes,
            out,
            after_chunk: None,
            adopted: std::collections::BTreeSet::new(),
        }
    }
    fn schema(&self, staged: &Staged, id: u16) -> bool {
        self.out.schemas.contains_key(&id) || staged.schemas.contains_key(&id)
    }

    pub(super) fn define_schema(&self, staged: &mut Staged, body: &[u8]) -> Result<(), Problem> {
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

    pub(super) fn define_channel(&self, staged: &mut Staged, body: &[u8]) -> Result<(), Problem> {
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
            Some(_) => {
                if self.adopted.contains(&id) {
                    staged.redefined.push(id);
                }
                Ok(())
            }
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
        for id in &staged.redefined {
            self.adopted.remove(id);
        }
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
    pub(super) fn commit_chunk(&mut self, mut staged: Staged, pos: usize) {
        let compression = std::mem::take(&mut staged.compression);
        self.commit(staged, pos);
        self.out.chunks += 1;
        *self.out.compressions.entry(compression).or_default() += 1;
    }

    /// Parse a chunk record and its contents; returns the staged contents.
    pub(super) fn chunk(&self, pos: usize, body: Range<usize>) -> Result<Staged, Damage> {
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
                op::MESSAGE => self
                    .message(
                        staged,
                        bytes,
                        fr.body.clone(),
                        offset,
                        chunk,
                        compressed.is_some(),
                    )
                    .map(|()| {
                        if let Some(m) = staged.messages.last() {
                            let at = (p - range.start) as u64;
                            staged.indexed.push((m.channel_id, at, m.log_time));
                        }
                    }),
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

    pub(super) fn metadata(&mut self, pos: usize, body: &[u8]) -> Result<(), Problem> {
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

    pub(super) fn attachment(&mut self, pos: usize, body: Range<usize>) -> Result<(), Problem> {
        let a = self.parse_attachment(pos, body)?;
        self.out.attachments.push(a);
        Ok(())
    }

    pub(super) fn parse_attachment(
        &self,
        pos: usize,
        body: Range<usize>,
    ) -> Result<AttachmentRef, Problem> {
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
        Ok(AttachmentRef {
            offset: pos as u64,
            log_time,
            create_time,
            name,
            media_type,
            data: body.start + data.start..body.start + data.end,
        })
    }

    /// The data section: from after the leading magic to the data end record.
    /// Returns the offset just past the data end record.
    fn data_section(&mut self) -> Result<usize, Damage> {
        self.data_section_from(MAGIC.len(), false)
    }

    /// The data section from `start`; `resumed`: after a damaged stretch (see
    /// [`resync`](super::resync::resync)), so there is no header to expect and the data-section
    /// CRC cannot match.
    pub(super) fn data_section_from(
        &mut self,
        start: usize,
        resumed: bool,
    ) -> Result<usize, Damage> {
        let len = self.bytes.len();
        let mut pos = start;
        let mut first = !resumed;
        self.after_chunk = None;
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
            if fr.opcode != op::MESSAGE_INDEX {
                self.after_chunk = None;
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
                    let mut staged = self.chunk(pos, fr.body.clone())?;
                    let mut messages = std::mem::take(&mut staged.indexed);
                    messages.sort_unstable();
                    self.commit_chunk(staged, pos);
                    self.after_chunk = Some(ChunkMessages {
                        at: pos,
                        messages,
                        seen: Vec::new(),
                    });
                }
                op::MESSAGE_INDEX => {
                    let mut f = Fields::new(body, "message index");
                    let channel = f.u16("channel_id").map_err(at)?;
                    let n = f.len_u32("records").map_err(at)?;
                    let records = f.take(n, "records").map_err(at)?;
                    f.end().map_err(at)?;
                    if n % 16 != 0 {
                        return Err(at(f.bad("records are not (u64, u64) pairs")));
                    }
                    if let Some(chunk) = &mut self.after_chunk {
                        check_message_index(chunk, channel, records).map_err(at)?;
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
                | op::SUMMARY_OFFSET => {
                    super::index_check::check(self.bytes, fr.opcode, body, start).map_err(at)?
                }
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
        let start_time = f.u64("message_start_time")?;
        let end_time = f.u64("message_end_time")?;
        let n = f.len_u32("channel_message_counts")?;
        let counts = f.take(n, "channel_message_counts")?;
        f.end()?;
        if n % 10 != 0 {
            return Err(f.bad("channel_message_counts are not (u16, u64) pairs"));
        }
        let o = &self.out;
        let first = o.tally.values().map(|t| t.first).min();
        let last = o.tally.values().map(|t| t.last).max();
        if first.is_some_and(|t| t != start_time) || last.is_some_and(|t| t != end_time) {
            return Err(f.bad(format!(
                "says messages from {start_time} to {end_time} ns, the data section holds {} to {}",
                first.unwrap_or(0),
                last.unwrap_or(0)
            )));
        }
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
    let mut w = Walker::new(
        bytes,
        Scan {
            len: bytes.len() as u64,
            count_only,
            ..Scan::default()
        },
    );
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

/// The messages a counting walk ([`count`], then perhaps [`resync`](super::resync::resync)) of
/// `bytes` accepted, in the order it accepted them, each given to `each` with its payload: the
/// records of [`Scan::sources`] are walked again, one at a time, with the same code. A message's
/// `chunk` is the index of its source when that is a chunk (`None`: a message outside any
/// chunk), so consecutive messages share it exactly when they share a chunk.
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
    let w = Walker::new(bytes, std::mem::take(scan));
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
