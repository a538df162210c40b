//! A finished MCAP file with its uncompressed chunks compressed: what `recover` does to write a
//! compressed output (the `mcap` crate's writer, which `recover` uses, compresses only through C
//! libraries).
//!
//! Every record is copied in order except: each uncompressed chunk is compressed (its CRC, over
//! the uncompressed records, is kept; one larger than the readers accept decompressed stays as it
//! is); the data end record gets the new data-section CRC; the summary's chunk, attachment and
//! metadata indexes and summary offsets are moved to the new offsets; the footer gets the new
//! offsets and summary CRC. Message indexes need no change: their offsets are into a chunk's
//! uncompressed records. Offsets only shift at chunks, so one entry per chunk is kept, not one
//! per record: memory grows with the number of chunks, as the summary itself does.

use std::collections::BTreeMap;
use std::io::{self, Write};

use crate::compression::Compression;
use crate::records::{op, MAGIC};

fn bad(at: u64, what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidData,
        format!("byte {at}: {what} (compressing the recovered file's chunks)"),
    )
}

/// `n` bytes of `b` from `at`, or an error naming `record_at`.
fn take(b: &[u8], at: usize, n: usize, record_at: u64) -> io::Result<&[u8]> {
    at.checked_add(n)
        .and_then(|end| b.get(at..end))
        .ok_or_else(|| bad(record_at, "a record ends early"))
}

fn u64_at(b: &[u8], at: usize, record_at: u64) -> io::Result<u64> {
    let s = take(b, at, 8, record_at)?;
    Ok(u64::from_le_bytes(s.try_into().expect("8 bytes")))
}

fn u32_at(b: &[u8], at: usize, record_at: u64) -> io::Result<u32> {
    let s = take(b, at, 4, record_at)?;
    Ok(u32::from_le_bytes(s.try_into().expect("4 bytes")))
}

/// The records of `bytes[from..to]`: (offset, opcode, body).
fn records(bytes: &[u8], from: u64, to: u64) -> impl Iterator<Item = io::Result<(u64, u8, &[u8])>> {
    let mut pos = from;
    std::iter::from_fn(move || {
        if pos >= to {
            return None;
        }
        let at = pos;
        let r = (|| {
            let p = usize::try_from(at).map_err(|_| bad(at, "offset too large"))?;
            let opcode = *take(bytes, p, 1, at)?.first().expect("1 byte");
            let len = u64_at(bytes, p + 1, at)?;
            let n = usize::try_from(len).map_err(|_| bad(at, "record too long"))?;
            let body = take(bytes, p + 9, n, at)?;
            Ok((opcode, body, 9 + len))
        })();
        match r {
            Ok((opcode, body, n)) => {
                pos = at + n;
                if pos > to {
                    pos = to;
                    return Some(Err(bad(at, "a record runs past its section")));
                }
                Some(Ok((at, opcode, body)))
            }
            Err(e) => {
                pos = to;
                Some(Err(e))
            }
        }
    })
}

/// Output position and running CRC.
struct Out<W> {
    w: W,
    pos: u64,
    crc: crc32fast::Hasher,
}

impl<W: Write> Out<W> {
    fn put(&mut self, b: &[u8]) -> io::Result<()> {
        self.w.write_all(b)?;
        self.crc.update(b);
        self.pos += b.len() as u64;
        Ok(())
    }

    fn record(&mut self, opcode: u8, body: &[u8]) -> io::Result<()> {
        let mut head = [0u8; 9];
        head[0] = opcode;
        head[1..].copy_from_slice(&(body.len() as u64).to_le_bytes());
        self.put(&head)?;
        self.put(body)
    }
}

/// What became of a chunk.
struct Moved {
    /// Offset just past the old chunk record.
    old_end: u64,
    /// New offset − old offset of everything after it (until the next chunk).
    shift: i128,
    new_offset: u64,
    new_length: u64,
    compression: Compression,
    stored: u64,
}

/// `input` (a whole MCAP file with a summary and a footer) with its uncompressed chunks compressed
/// with `compression`, written to `out`; returns `out` and the bytes written.
pub(crate) fn compress_chunks<W: Write>(
    input: &[u8],
    compression: Compression,
    out: W,
) -> io::Result<(W, u64)> {
    let len = input.len() as u64;
    let footer_at = len
        .checked_sub(MAGIC.len() as u64 + 29)
        .filter(|_| input.starts_with(MAGIC) && input.ends_with(MAGIC))
        .ok_or_else(|| bad(0, "not a finished MCAP file"))?;
    let f = usize::try_from(footer_at).map_err(|_| bad(footer_at, "too large"))?;
    if input[f] != op::FOOTER || u64_at(input, f + 1, footer_at)? != 20 {
        return Err(bad(footer_at, "no footer"));
    }
    let summary_start = u64_at(input, f + 9, footer_at)?;
    let summary_offset_start = u64_at(input, f + 17, footer_at)?;
    let data_end = if summary_start == 0 {
        footer_at
    } else {
        summary_start
    };
    if data_end > footer_at
        || summary_offset_start > footer_at
        || (summary_offset_start != 0 && summary_offset_start < summary_start)
    {
        return Err(bad(footer_at, "the footer's offsets are out of the file"));
    }

    let mut o = Out {
        w: out,
        pos: 0,
        crc: crc32fast::Hasher::new(),
    };
    o.put(MAGIC)?;
    let mut moved: Vec<(u64, Moved)> = Vec::new();
    let mut packed = Vec::new();
    for r in records(input, MAGIC.len() as u64, data_end) {
        let (at, opcode, body) = r?;
        match opcode {
            op::CHUNK => {
                let name_len = u32_at(body, 28, at)? as usize;
                let name = take(body, 32, name_len, at)?;
                let size_at = 32 + name_len;
                let stored = u64_at(body, size_at, at)?;
                let n = usize::try_from(stored).map_err(|_| bad(at, "chunk too long"))?;
                let data = take(body, size_at + 8, n, at)?;
                packed.clear();
                let used = if name.is_empty() {
                    compression.compress(data, &mut packed)
                } else {
                    Compression::None
                };
                let new_offset = o.pos;
                let (compression_name, stored): (&[u8], &[u8]) = if used == Compression::None {
                    (name, data)
                } else {
                    (used.mcap_name().as_bytes(), &packed)
                };
                let mut b = Vec::with_capacity(40 + compression_name.len());
                b.extend_from_slice(&body[..28]);
                b.extend_from_slice(&(compression_name.len() as u32).to_le_bytes());
                b.extend_from_slice(compression_name);
                b.extend_from_slice(&(stored.len() as u64).to_le_bytes());
                let new_length = 9 + b.len() as u64 + stored.len() as u64;
                let mut head = vec![op::CHUNK];
                head.extend_from_slice(&(new_length - 9).to_le_bytes());
                o.put(&head)?;
                o.put(&b)?;
                o.put(stored)?;
                let old_end = at + 9 + body.len() as u64;
                moved.push((
                    at,
                    Moved {
                        old_end,
                        shift: i128::from(o.pos) - i128::from(old_end),
                        new_offset,
                        new_length,
                        compression: Compression::from_mcap_name(
                            std::str::from_utf8(compression_name).unwrap_or("?"),
                        )
                        .unwrap_or(Compression::None),
                        stored: stored.len() as u64,
                    },
                ));
            }
            op::DATA_END => {
                let crc = o.crc.clone().finalize();
                o.record(op::DATA_END, &crc.to_le_bytes())?;
            }
            _ => o.record(opcode, body)?,
        }
    }
    // The new offset of a data-section record at `old` (not inside a chunk).
    let map = |old: u64, at: u64| -> io::Result<u64> {
        let i = moved.partition_point(|(_, m)| m.old_end <= old);
        let shift = i.checked_sub(1).map_or(0, |i| moved[i].1.shift);
        u64::try_from(i128::from(old) + shift).map_err(|_| bad(at, "an offset out of the file"))
    };
    let chunk = |old: u64, at: u64| -> io::Result<&Moved> {
        moved
            .binary_search_by_key(&old, |(o, _)| *o)
            .map(|i| &moved[i].1)
            .map_err(|_| bad(at, "a chunk index names no chunk"))
    };

    let new_summary_start = o.pos;
    o.crc = crc32fast::Hasher::new();
    // The group boundaries the summary offsets name: their new offsets are noted on the way.
    let mut groups: BTreeMap<u64, Option<u64>> = BTreeMap::new();
    if summary_offset_start != 0 {
        for r in records(input, summary_offset_start, footer_at) {
            let (at, opcode, body) = r?;
            if opcode == op::SUMMARY_OFFSET {
                let start = u64_at(body, 1, at)?;
                let length = u64_at(body, 9, at)?;
                groups.insert(start, None);
                groups.insert(start.saturating_add(length), None);
            }
        }
    }
    let mut new_summary_offset_start = 0;
    let summary_from = if summary_start == 0 {
        footer_at
    } else {
        summary_start
    };
    for r in records(input, summary_from, footer_at) {
        let (at, opcode, body) = r?;
        if let Some(new) = groups.get_mut(&at) {
            *new = Some(o.pos);
        }
        if at == summary_offset_start {
            new_summary_offset_start = o.pos;
        }
        match opcode {
            op::CHUNK_INDEX => {
                let c = chunk(u64_at(body, 16, at)?, at)?;
                let mut b = body[..16].to_vec();
                b.extend_from_slice(&c.new_offset.to_le_bytes());
                b.extend_from_slice(&c.new_length.to_le_bytes());
                let n = u32_at(body, 32, at)? as usize;
                b.extend_from_slice(&body[32..36]);
                for pair in take(body, 36, n, at)?.chunks(10) {
                    let id = take(pair, 0, 2, at)?;
                    b.extend_from_slice(id);
                    b.extend_from_slice(&map(u64_at(pair, 2, at)?, at)?.to_le_bytes());
                }
                let rest = 36 + n;
                b.extend_from_slice(take(body, rest, 8, at)?);
                let name_len = u32_at(body, rest + 8, at)? as usize;
                let uncompressed = u64_at(body, rest + 12 + name_len + 8, at)?;
                let name = c.compression.mcap_name();
                if c.compression == Compression::None {
                    // Left as it was (already compressed, or too large).
                    b.extend_from_slice(take(body, rest + 8, 4 + name_len + 8, at)?);
                } else {
                    b.extend_from_slice(&(name.len() as u32).to_le_bytes());
                    b.extend_from_slice(name.as_bytes());
                    b.extend_from_slice(&c.stored.to_le_bytes());
                }
                b.extend_from_slice(&uncompressed.to_le_bytes());
                o.record(opcode, &b)?;
            }
            op::ATTACHMENT_INDEX | op::METADATA_INDEX => {
                let mut b = map(u64_at(body, 0, at)?, at)?.to_le_bytes().to_vec();
                b.extend_from_slice(&body[8..]);
                o.record(opcode, &b)?;
            }
            op::SUMMARY_OFFSET => {
                let start = u64_at(body, 1, at)?;
                let end = start.saturating_add(u64_at(body, 9, at)?);
                let new = |k: u64| {
                    groups
                        .get(&k)
                        .copied()
                        .flatten()
                        .ok_or_else(|| bad(at, "a summary offset names no record"))
                };
                let (new_start, new_end) = (new(start)?, new(end)?);
                let mut b = vec![body[0]];
                b.extend_from_slice(&new_start.to_le_bytes());
                b.extend_from_slice(&(new_end - new_start).to_le_bytes());
                o.record(opcode, &b)?;
            }
            _ => o.record(opcode, body)?,
        }
    }
    let mut footer = vec![op::FOOTER];
    footer.extend_from_slice(&20u64.to_le_bytes());
    let start = if summary_start == 0 {
        0
    } else {
        new_summary_start
    };
    footer.extend_from_slice(&start.to_le_bytes());
    footer.extend_from_slice(&new_summary_offset_start.to_le_bytes());
    o.put(&footer)?;
    let crc = o.crc.clone().finalize();
    o.put(&crc.to_le_bytes())?;
    o.put(MAGIC)?;
    o.w.flush()?;
    Ok((o.w, o.pos))
}
