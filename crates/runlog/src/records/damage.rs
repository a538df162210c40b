//! What the walk reports when it stops: where a log is damaged ([`Damage`], a byte offset) and
//! how ([`Problem`]), in words that name the record and the reason.

use serde::Serialize;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
