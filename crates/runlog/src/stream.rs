//! Reading a finished log's wanted channels one chunk at a time, through its summary: what a
//! replay that runs beside its reader needs (the first chunks are in use while the later ones
//! are still being read).
//!
//! [`ChunkStream`] reads what [`LogReader::open_channels`](crate::LogReader::open_channels)
//! reads and checks it the same way — framing, chunk and attachment CRCs, references, metadata
//! names against the index, the statistics' counts of the wanted channels — but hands each
//! chunk over as soon as it is checked, instead of holding the whole file. It is fail-fast: any
//! problem at all is `None` (no offset, no reason), and the caller then reads the file with
//! `LogReader`, which says what and where the problem is. It also checks, as it goes, that on
//! every wanted channel the log times never decrease in file order — so file order is
//! `LogReader`'s log-time order — and reports `None` otherwise. Compressed chunks (`zstd`,
//! `lz4`) are decompressed and checked by the full chunk check; uncompressed ones take the
//! allocation-free fast check.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::metadata::MetadataRecord;
use crate::records::{self, ChunkMessage, Index, IndexedRecord, Scan};
use crate::schema::MESSAGE_ENCODING;

/// One message of a streamed chunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamMessage<'a> {
    /// Channel id.
    pub channel_id: u16,
    /// Log time, nanoseconds.
    pub log_time_ns: u64,
    /// Byte offset of the message record in the file.
    pub offset: u64,
    /// Payload.
    pub data: &'a [u8],
}

/// The wanted chunks of a finished log, read and checked one at a time (see the module docs).
#[derive(Debug)]
pub struct ChunkStream {
    path: PathBuf,
    file: File,
    index: Index,
    /// The summary's definitions (what chunks are checked against).
    known: Scan,
    /// Per channel id: defined by the summary?
    known_ids: Vec<bool>,
    /// Wanted chunks and attachment records, file offset and length, in file order.
    chunks: Vec<(usize, usize)>,
    attachments: Vec<(usize, usize)>,
    metadata: Vec<MetadataRecord>,
    /// Per channel id (below `wanted.len()`): wanted?
    wanted: Vec<bool>,
    /// Per channel id: messages read, and the last log time, in the sequential pass.
    counted: Vec<u64>,
    last_time: Vec<u64>,
    /// The next chunk of the sequential pass.
    next: usize,
    buf: Vec<u8>,
    /// The messages of the chunk last read (reused).
    messages: Vec<ChunkMessage>,
    /// The decompressed records of the chunk last read, if it was compressed.
    inflated: Vec<u8>,
    /// Whether the pass requires log times in order (module docs); off for [`Self::readable`].
    ordered: bool,
}

impl std::fmt::Debug for Index {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Index")
            .field("summary_start", &self.summary_start)
            .field("chunks", &self.chunks.len())
            .finish_non_exhaustive()
    }
}

/// Read `len` bytes at file offset `at` into the start of `buf` (grown as needed).
fn read_at(file: &mut File, at: usize, len: usize, buf: &mut Vec<u8>) -> Option<()> {
    if buf.len() < len {
        buf.resize(len, 0);
    }
    #[cfg(unix)]
    {
        // One system call (`pread`) instead of a seek and a read.
        use std::os::unix::fs::FileExt;
        file.read_exact_at(&mut buf[..len], at as u64).ok()
    }
    #[cfg(not(unix))]
    {
        file.seek(SeekFrom::Start(at as u64)).ok()?;
        file.read_exact(&mut buf[..len]).ok()
    }
}

impl ChunkStream {
    /// Open the log at `path` for the channels whose topic `wanted` accepts: the footer, the
    /// summary (its CRC checked), the header and the metadata records are read and checked.
    /// `None`: the file cannot be read this way (read it with `LogReader`).
    pub fn open(path: impl AsRef<Path>, wanted: impl Fn(&str) -> bool) -> Option<Self> {
        let path = path.as_ref();
        let mut file = File::open(path).ok()?;
        let len = usize::try_from(file.metadata().ok()?.len()).ok()?;
        let magic = records::MAGIC.len();
        if len < magic + records::FOOTER_LEN {
            return None;
        }
        let mut buf = Vec::new();
        read_at(
            &mut file,
            len - records::FOOTER_LEN,
            records::FOOTER_LEN,
            &mut buf,
        )?;
        let start = records::summary_start(&buf[..records::FOOTER_LEN], len)?;
        // The data end record, the summary, the footer and the magic.
        read_at(&mut file, start - 13, len - (start - 13), &mut buf)?;
        let index = records::index(&buf[..len - (start - 13)], start, len)?;

        let ids = index.channels(&wanted);
        let n_ids = ids.iter().map(|&i| usize::from(i) + 1).max().unwrap_or(0);
        let mut wanted_ids = vec![false; n_ids];
        for &i in &ids {
            wanted_ids[usize::from(i)] = true;
        }
        let chunks: Vec<(usize, usize)> = index
            .chunks
            .iter()
            .filter(|(_, _, has)| {
                has.is_empty()
                    || has
                        .iter()
                        .any(|&c| wanted_ids.get(usize::from(c)) == Some(&true))
            })
            .map(|&(offset, length, _)| (offset, length))
            .collect();
        let mut parts: Vec<(usize, usize)> = chunks
            .iter()
            .copied()
            .chain(index.records.iter().copied())
            .collect();
        parts.sort_unstable();
        // Parts must not overlap (a corrupt index could say so), nor run into the header.
        if parts.windows(2).any(|w| w[0].0 + w[0].1 > w[1].0) {
            return None;
        }
        let mut chunks = chunks;
        chunks.sort_unstable();

        // Magic and header: 9 bytes of the header record tell its length.
        let head = (magic + 9).min(start);
        read_at(&mut file, 0, head, &mut buf)?;
        let mut n = [0u8; 8];
        n.copy_from_slice(&buf[head - 8..head]);
        let head_end = usize::try_from(u64::from_le_bytes(n))
            .ok()
            .and_then(|n| head.checked_add(n))
            .filter(|&e| e <= start)?;
        read_at(&mut file, 0, head_end, &mut buf)?;
        records::indexed_header(&buf[..head_end])?;
        if parts.first().is_some_and(|p| p.0 < head_end) {
            return None;
        }

        let mut known = index.known();
        let n_known = known.channels.keys().map(|&i| usize::from(i) + 1).max();
        let mut known_ids = vec![false; n_known.unwrap_or(0)];
        for &i in known.channels.keys() {
            known_ids[usize::from(i)] = true;
        }
        let mut metadata = Vec::new();
        let mut attachments = Vec::new();
        for &(offset, length) in &index.records {
            if index.metadata_name(offset).is_none() {
                attachments.push((offset, length));
                continue;
            }
            read_at(&mut file, offset, length, &mut buf)?;
            match records::indexed_record(&buf[..length], &mut known)? {
                IndexedRecord::Metadata(mut m) => {
                    m.offset += offset as u64;
                    if Some(m.name.as_str()) != index.metadata_name(offset) {
                        return None;
                    }
                    metadata.push(m);
                }
                _ => return None,
            }
        }
        metadata.sort_by_key(|m| m.offset);
        attachments.sort_unstable();
        Some(Self {
            path: path.to_owned(),
            file,
            index,
            known,
            known_ids,
            chunks,
            attachments,
            metadata,
            counted: vec![0; n_ids],
            last_time: vec![0; n_ids],
            wanted: wanted_ids,
            next: 0,
            buf,
            messages: Vec::new(),
            inflated: Vec::new(),
            ordered: true,
        })
    }

    /// Whether [`LogReader::open_channels`](crate::LogReader::open_channels) reads the log at
    /// `path` through its summary (the same `wanted`), without holding what it reads: every
    /// part it would read is read and checked as it checks it, one at a time, in any log-time
    /// order. `false` also when the file cannot be read.
    pub fn readable(path: impl AsRef<Path>, wanted: impl Fn(&str) -> bool) -> bool {
        let Some(mut stream) = Self::open(path, wanted) else {
            return false;
        };
        stream.ordered = false;
        (0..stream.chunk_count()).all(|i| stream.chunk(i, |_| {}).is_some()) && stream.finish()
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The metadata records, in file order.
    pub fn metadata(&self) -> &[MetadataRecord] {
        &self.metadata
    }

    /// The wanted channels on `topic`, each carrying JSON (with schema `schema_name`, if
    /// given); `None` if one of them does not.
    pub fn channel_ids(&self, topic: &str, schema_name: Option<&str>) -> Option<Vec<u16>> {
        let mut ids = Vec::new();
        for (&id, c) in &self.known.channels {
            if c.topic != topic || self.wanted.get(usize::from(id)) != Some(&true) {
                continue;
            }
            let schema = self
                .known
                .schemas
                .get(&c.schema_id)
                .map(|s| s.name.as_str());
            if c.message_encoding != MESSAGE_ENCODING
                || schema_name.is_some_and(|want| schema != Some(want))
            {
                return None;
            }
            ids.push(id);
        }
        Some(ids)
    }

    /// Number of chunks to read.
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// The chunks (in file order) that may hold a message on one of `ids`: those the index
    /// lists them in, and those whose channels it does not list.
    pub fn chunks_with(&self, ids: &[u16]) -> Vec<usize> {
        // The index's channels of each chunk, by offset (the first entry of an offset, should
        // a damaged index list one twice).
        let mut listed = std::collections::BTreeMap::new();
        for c in &self.index.chunks {
            listed.entry(c.0).or_insert(&c.2);
        }
        self.chunks
            .iter()
            .enumerate()
            .filter(|(_, (offset, _))| {
                listed
                    .get(offset)
                    .is_none_or(|has| has.is_empty() || has.iter().any(|id| ids.contains(id)))
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// Read and check chunk `i` and give its messages on the wanted channels, in file order, to
    /// `each`. Reading the chunks in order 0, 1, … is the pass [`Self::finish`] checks; a chunk
    /// may also be read out of turn (e.g. to find a message needed first), which the pass does
    /// not count. `None`: the chunk is damaged, or breaks the log-time order (module docs).
    pub fn chunk(&mut self, i: usize, mut each: impl FnMut(StreamMessage<'_>)) -> Option<()> {
        let (offset, length) = *self.chunks.get(i)?;
        read_at(&mut self.file, offset, length, &mut self.buf)?;
        let mut bytes = &self.buf[..length];
        if records::chunk_messages(bytes, &self.known_ids, &mut self.messages).is_none() {
            // Not the common case (or damaged, or compressed): the full check decides.
            let IndexedRecord::Chunk(messages, inflated) =
                records::indexed_record(bytes, &mut self.known)?
            else {
                return None;
            };
            if let Some(inflated) = inflated {
                // A compressed chunk: the payloads are in its decompressed records.
                self.inflated = inflated;
                bytes = &self.inflated;
            }
            self.messages.clear();
            self.messages.extend(messages.iter().map(|m| ChunkMessage {
                channel_id: m.channel_id,
                log_time: m.log_time,
                offset: m.offset as usize,
                data: (m.data.start, m.data.end),
            }));
        }
        let sequential = i == self.next;
        for m in &self.messages {
            let id = usize::from(m.channel_id);
            if self.wanted.get(id) != Some(&true) {
                continue;
            }
            if sequential {
                if self.ordered && m.log_time < self.last_time[id] {
                    return None;
                }
                self.last_time[id] = m.log_time;
                self.counted[id] += 1;
            }
            each(StreamMessage {
                channel_id: m.channel_id,
                log_time_ns: m.log_time,
                offset: (m.offset + offset) as u64,
                data: &bytes[m.data.0..m.data.1],
            });
        }
        if sequential {
            self.next += 1;
        }
        Some(())
    }

    /// After the sequential pass over every chunk: check the attachment records, and the
    /// statistics' message counts of the wanted channels against what the pass read. `true`:
    /// everything read is as `LogReader::open_channels` would have found it.
    pub fn finish(mut self) -> bool {
        if self.next != self.chunks.len() {
            return false;
        }
        for &(offset, length) in &self.attachments {
            if read_at(&mut self.file, offset, length, &mut self.buf).is_none() {
                return false;
            }
            match records::indexed_record(&self.buf[..length], &mut self.known) {
                Some(IndexedRecord::Attachment) => {}
                _ => return false,
            }
        }
        let Some(counts) = self.index.counts() else {
            return false;
        };
        self.wanted.iter().enumerate().all(|(id, &w)| {
            !w || counts.get(&(id as u16)).copied().unwrap_or(0) == self.counted[id]
        })
    }
}
