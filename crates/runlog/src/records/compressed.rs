//! Compressed chunks: the records of a chunk compressed with `zstd` (a Zstandard frame) or
//! `lz4` (an LZ4 frame) decompressed ([`decompress`]), never more than the chunk's
//! `uncompressed_size` and never above [`MAX_CHUNK_BYTES`], and damage found inside them
//! reported at the chunk record.

use super::Problem;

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
pub(super) fn inside(problem: Problem, at: usize, compression: &str) -> Problem {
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
