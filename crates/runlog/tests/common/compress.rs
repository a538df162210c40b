//! A compressed copy of a finished MCAP log, as `mcap compress` makes one: every chunk's records
//! compressed (`zstd`: one Zstandard frame; `lz4`: one LZ4 frame), offsets in the summary's
//! indexes moved to match, the data-section and summary CRCs recomputed, the (optional) summary
//! offset records left out. Shared by `#[path]` between the runlog and the CLI tests.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize
}

fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
}

fn string(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// `data` compressed with `compression` (`zstd` or `lz4`).
pub fn compress(compression: &str, data: &[u8]) -> Vec<u8> {
    match compression {
        "zstd" => {
            ruzstd::encoding::compress_to_vec(data, ruzstd::encoding::CompressionLevel::Fastest)
        }
        "lz4" => {
            let mut e = lz4_flex::frame::FrameEncoder::new(Vec::new());
            e.write_all(data).unwrap();
            e.finish().unwrap()
        }
        other => panic!("no encoder for {other}"),
    }
}

/// The records of `bytes` from `pos` to the footer: offset, opcode, body.
fn records(bytes: &[u8], mut pos: usize) -> Vec<(usize, u8, &[u8])> {
    let mut out = Vec::new();
    while pos + 9 <= bytes.len() - MAGIC.len() {
        let len = u64_at(bytes, pos + 1) as usize;
        out.push((pos, bytes[pos], &bytes[pos + 9..pos + 9 + len]));
        pos += 9 + len;
    }
    out
}

/// `log` (a finished file, uncompressed chunks) with every chunk compressed with `compression`.
pub fn compressed_copy(log: &[u8], compression: &str) -> Vec<u8> {
    assert!(log.starts_with(MAGIC) && log.ends_with(MAGIC));
    let footer = log.len() - MAGIC.len() - 29;
    let summary_start = u64_at(log, footer + 9) as usize;
    let mut out = MAGIC.to_vec();
    // Old offset → new offset of every data-section record; chunk offset → new length and size.
    let mut moved = BTreeMap::new();
    let mut chunks = BTreeMap::new();
    for (at, opcode, body) in records(log, MAGIC.len()) {
        if at >= summary_start {
            break;
        }
        moved.insert(at as u64, out.len() as u64);
        match opcode {
            0x06 => {
                // Start and end time, uncompressed size, uncompressed CRC: kept.
                let mut b = body[..28].to_vec();
                assert_eq!(u32_at(body, 28), 0, "an uncompressed chunk");
                let n = u64_at(body, 32) as usize;
                let packed = compress(compression, &body[40..40 + n]);
                string(&mut b, compression);
                b.extend_from_slice(&(packed.len() as u64).to_le_bytes());
                b.extend_from_slice(&packed);
                chunks.insert(at as u64, (9 + b.len() as u64, packed.len() as u64));
                record(&mut out, opcode, &b);
            }
            0x0F => {
                let crc = crc32fast::hash(&out);
                record(&mut out, opcode, &crc.to_le_bytes());
            }
            _ => record(&mut out, opcode, body),
        }
    }
    let new_summary_start = out.len();
    let map = |old: u64| *moved.get(&old).expect("an index names a record's offset");
    for (_, opcode, body) in records(log, summary_start) {
        match opcode {
            0x08 => {
                let old = u64_at(body, 16);
                let (length, compressed) = chunks[&old];
                let mut b = body[..16].to_vec();
                b.extend_from_slice(&map(old).to_le_bytes());
                b.extend_from_slice(&length.to_le_bytes());
                let n = u32_at(body, 32);
                b.extend_from_slice(&body[32..36]);
                for pair in body[36..36 + n].chunks_exact(10) {
                    b.extend_from_slice(&pair[..2]);
                    b.extend_from_slice(&map(u64_at(pair, 2)).to_le_bytes());
                }
                let rest = 36 + n;
                // message_index_length; then compression, compressed_size, uncompressed_size.
                b.extend_from_slice(&body[rest..rest + 8]);
                assert_eq!(u32_at(body, rest + 8), 0, "an uncompressed chunk");
                string(&mut b, compression);
                b.extend_from_slice(&compressed.to_le_bytes());
                b.extend_from_slice(&body[rest + 20..rest + 28]);
                record(&mut out, opcode, &b);
            }
            0x0A | 0x0D => {
                // Attachment and metadata indexes: the offset first.
                let mut b = map(u64_at(body, 0)).to_le_bytes().to_vec();
                b.extend_from_slice(&body[8..]);
                record(&mut out, opcode, &b);
            }
            // Summary offsets are optional: left out rather than recomputed.
            0x0E => {}
            0x02 => {
                out.push(0x02);
                out.extend_from_slice(&20u64.to_le_bytes());
                out.extend_from_slice(&(new_summary_start as u64).to_le_bytes());
                out.extend_from_slice(&0u64.to_le_bytes());
                let crc = crc32fast::hash(&out[new_summary_start..]);
                out.extend_from_slice(&crc.to_le_bytes());
            }
            _ => record(&mut out, opcode, body),
        }
    }
    out.extend_from_slice(MAGIC);
    out
}

/// A chunk record of a compressed copy: its offset, and where its fields are.
#[derive(Clone, Copy, Debug)]
pub struct ChunkAt {
    /// File offset of the chunk record.
    pub offset: usize,
    /// Offset of its `uncompressed_size` field.
    pub uncompressed_size: usize,
    /// Offset of the first byte of its compression name.
    pub compression: usize,
    /// Offset and length of its compressed records.
    pub payload: (usize, usize),
}

/// The chunk records of `log` (any file with a summary), in file order.
pub fn chunks(log: &[u8]) -> Vec<ChunkAt> {
    let footer = log.len() - MAGIC.len() - 29;
    let summary_start = u64_at(log, footer + 9) as usize;
    records(log, MAGIC.len())
        .into_iter()
        .filter(|&(at, opcode, _)| opcode == 0x06 && at < summary_start)
        .map(|(at, _, body)| {
            let body_at = at + 9;
            let name = u32_at(body, 28);
            let payload = body_at + 32 + name + 8;
            ChunkAt {
                offset: at,
                uncompressed_size: body_at + 16,
                compression: body_at + 32,
                payload: (payload, u64_at(body, 32 + name) as usize),
            }
        })
        .collect()
}
