//! Chunk compression on the writing side: which compression a log's chunks use, and the
//! encoders (pure Rust, no C toolchain), as the readers (`records::decompress`) decode them.
//!
//! MCAP names the compression of each chunk in the chunk record (`""`, `lz4`, `zstd`); `lz4` is
//! the LZ4 *frame* format, `zstd` one Zstandard frame. Encoding is deterministic: the same
//! records give the same bytes, so the same seed still gives a byte-identical log.

use std::fmt;
use std::io::Write;
use std::str::FromStr;

use crate::records::MAX_CHUNK_BYTES;

/// How the chunks of a log are compressed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Compression {
    /// Uncompressed chunks (the default: logs as they were before compression existed).
    #[default]
    None,
    /// LZ4 frames (`lz4_flex`): fast, about 3× smaller JSON logs.
    Lz4,
    /// Zstandard frames (`ruzstd`, its fastest level, ~ zstd level 1): no smaller than lz4 on
    /// cornerbot's logs and far slower to write (docs/logging-performance.md).
    Zstd,
}

impl Compression {
    /// Every compression, in the order of the CLI's choices.
    pub const ALL: [Compression; 3] = [Compression::None, Compression::Lz4, Compression::Zstd];

    /// The name of the chunk record's `compression` field (`""` for none).
    pub fn mcap_name(self) -> &'static str {
        match self {
            Compression::None => "",
            Compression::Lz4 => "lz4",
            Compression::Zstd => "zstd",
        }
    }

    /// The name people use (`none`, `lz4`, `zstd`), as `FromStr` reads it.
    pub fn name(self) -> &'static str {
        match self {
            Compression::None => "none",
            other => other.mcap_name(),
        }
    }

    /// The compression a chunk record names (`""` or `none`, `lz4`, `zstd`); `None` for any other.
    pub fn from_mcap_name(name: &str) -> Option<Self> {
        match name {
            "" | "none" => Some(Compression::None),
            "lz4" => Some(Compression::Lz4),
            "zstd" => Some(Compression::Zstd),
            _ => None,
        }
    }

    /// Append `records` compressed to `out` and return the compression used: `self`, or
    /// [`Compression::None`] (nothing appended) when uncompressed or when `records` is larger than
    /// the readers accept decompressed ([`MAX_CHUNK_BYTES`]) — such a chunk is written as it is,
    /// which every reader reads.
    pub(crate) fn compress(self, records: &[u8], out: &mut Vec<u8>) -> Compression {
        if records.len() as u64 > MAX_CHUNK_BYTES {
            return Compression::None;
        }
        match self {
            Compression::None => {}
            Compression::Lz4 => {
                // The content size lets a reader allocate once (and check the length).
                // Linked blocks: matches reach back across the 64 KiB blocks (smaller chunks).
                let info = lz4_flex::frame::FrameInfo::new()
                    .content_size(Some(records.len() as u64))
                    .block_mode(lz4_flex::frame::BlockMode::Linked);
                let mut e = lz4_flex::frame::FrameEncoder::with_frame_info(info, &mut *out);
                // Writing to memory cannot fail.
                let written = e.write_all(records);
                let finished = e.finish();
                debug_assert!(written.is_ok() && finished.is_ok(), "lz4 into memory");
            }
            Compression::Zstd => {
                ruzstd::encoding::compress(
                    records,
                    &mut *out,
                    ruzstd::encoding::CompressionLevel::Fastest,
                );
            }
        }
        self
    }
}

impl fmt::Display for Compression {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A compression name that is not `none`, `lz4` or `zstd`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown compression `{0}`; use none, lz4 or zstd")]
pub struct UnknownCompression(pub String);

impl FromStr for Compression {
    type Err = UnknownCompression;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Compression::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownCompression(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compressed_records_decode_to_themselves() {
        let records: Vec<u8> = (0..200_000u32)
            .flat_map(|i| (i % 251).to_le_bytes())
            .collect();
        for c in [Compression::Lz4, Compression::Zstd] {
            let mut out = Vec::new();
            assert_eq!(c.compress(&records, &mut out), c);
            assert!(out.len() < records.len() / 2, "{c}: {}", out.len());
            let back =
                crate::records::decompress(c.mcap_name(), &out, records.len() as u64).unwrap();
            assert_eq!(back, records, "{c}");
            let mut again = Vec::new();
            c.compress(&records, &mut again);
            assert_eq!(again, out, "{c}: deterministic");
        }
        let mut out = Vec::new();
        assert_eq!(
            Compression::None.compress(&records, &mut out),
            Compression::None
        );
        assert!(out.is_empty());
    }

    #[test]
    fn a_chunk_larger_than_the_readers_accept_stays_uncompressed() {
        // calloc'd: no page is touched, and nothing is compressed.
        let records = vec![0u8; MAX_CHUNK_BYTES as usize + 1];
        for c in Compression::ALL {
            let mut out = Vec::new();
            assert_eq!(c.compress(&records, &mut out), Compression::None, "{c}");
            assert!(out.is_empty());
        }
    }

    #[test]
    fn names_read_back() {
        for c in Compression::ALL {
            assert_eq!(c.name().parse::<Compression>(), Ok(c));
            assert_eq!(Compression::from_mcap_name(c.mcap_name()), Some(c));
        }
        assert!("gzip".parse::<Compression>().is_err());
    }
}
