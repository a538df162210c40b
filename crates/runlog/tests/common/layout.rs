//! The record layout of an MCAP file, read by hand for tests that damage a chosen record.

/// The length of the MCAP magic at the start (and end) of a file.
pub const MAGIC_LEN: usize = 8;
/// The data end record's opcode.
pub const DATA_END: u8 = 0x0F;

/// `(offset, opcode, body range)` of the records from `from` up to `end`, or up to and including
/// the data end record (whichever comes first). `from` and `end` may also bound a chunk's
/// uncompressed records.
pub fn records(b: &[u8], from: usize, end: usize) -> Vec<(usize, u8, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut p = from;
    while p < end {
        let len = u64::from_le_bytes(b[p + 1..p + 9].try_into().unwrap()) as usize;
        out.push((p, b[p], p + 9..p + 9 + len));
        if b[p] == DATA_END {
            break;
        }
        p += 9 + len;
    }
    out
}
