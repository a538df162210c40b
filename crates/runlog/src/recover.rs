//! Recovery: a valid, indexed MCAP file rebuilt from whatever is whole in a damaged one.
//!
//! A run killed mid-write leaves a file without its summary, usually ending inside a chunk.
//! [`recover`] keeps every definition, metadata record, attachment and message that the strict
//! walk accepted — every complete chunk before the first damage, and every one after it that
//! checks (a flipped bit mid-file loses only its chunk), chunk boundaries preserved —
//! writes them to a new file with a fresh summary, and reports what was lost. The new file also
//! carries a `cornerbot.recovery` metadata record saying what was done. Chunks of the input
//! compressed with `zstd` or `lz4` are kept like any other, but the output is written
//! uncompressed ([`RecoverReport::input_compressions`] says what the input used).

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;

use crate::records::{resync, scan, Damage, Problem};

/// Writer options of the recovered file: uncompressed, CRCs on, chunks assembled in memory
/// (`disable_seeking`) so a chunk reaches the file only when complete.
fn write_options(library: &str) -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(library)
        .chunk_size(None)
        .disable_seeking(true)
}

/// Name of the metadata record `recover` adds.
pub const RECOVERY_RECORD: &str = "cornerbot.recovery";

/// What [`recover`] kept and lost.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct RecoverReport {
    /// Messages written to the output.
    pub messages_recovered: u64,
    /// Whole chunks of the input whose messages were kept.
    pub chunks_recovered: u32,
    /// Bytes of the input's data section not kept: damaged stretches (whole chunks after them
    /// are kept) and what follows the last readable record. 0 when the data section is whole (a
    /// damaged summary is simply rebuilt).
    pub bytes_lost: u64,
    /// Log time of the last message kept, nanoseconds.
    pub last_log_time: Option<u64>,
    /// Size of the input, bytes.
    pub input_bytes: u64,
    /// Size of the output, bytes.
    pub output_bytes: u64,
    /// Where and why reading the input stopped; `None` if it was undamaged.
    pub damage: Option<Damage>,
    /// The input's chunks kept, by compression (`none`, `zstd`, `lz4`); the output's chunks
    /// are all uncompressed.
    pub input_compressions: BTreeMap<String, u32>,
}

/// Why recovery failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecoverError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The input is not an MCAP file: nothing to recover.
    #[error("{}: {damage}", path.display())]
    NotMcap {
        /// The input.
        path: PathBuf,
        /// What is wrong at its start.
        damage: Damage,
    },
    /// Not one message of the input is readable: the output would hold no run, so none is written.
    #[error(
        "{}: no message could be kept ({}); nothing written",
        path.display(),
        damage.as_ref().map_or_else(|| "the log holds none".to_owned(), ToString::to_string)
    )]
    NothingKept {
        /// The input.
        path: PathBuf,
        /// Where and why reading the input stopped; `None` if it is whole but holds no message.
        damage: Option<Damage>,
    },
    /// Writing the output failed.
    #[error("{}: writing MCAP: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
    },
}

/// Rebuild `output` from the readable part of `input` (they may be the same path: the input is
/// read whole first and the output written to a new temporary file, then renamed into place).
/// Fails with [`RecoverError::NothingKept`], writing nothing, if no message could be kept.
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoverReport, RecoverError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let bytes = std::fs::read(input).map_err(|source| RecoverError::Io {
        path: input.to_owned(),
        source,
    })?;
    let (out, report) = recover_bytes(&bytes).map_err(|e| match e {
        RecoverError::NotMcap { damage, .. } => RecoverError::NotMcap {
            path: input.to_owned(),
            damage,
        },
        RecoverError::Write { source, .. } => RecoverError::Write {
            path: output.to_owned(),
            source,
        },
        other => other,
    })?;
    if report.messages_recovered == 0 {
        return Err(RecoverError::NothingKept {
            path: input.to_owned(),
            damage: report.damage,
        });
    }
    let io = |source| RecoverError::Io {
        path: output.to_owned(),
        source,
    };
    let tmp = write_new_beside(output, &out).map_err(io)?;
    if let Err(e) = std::fs::rename(&tmp, output) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(report)
}

/// Write `bytes` to a new file beside `output` and return its path. The file is created with
/// `create_new`, so an existing file there (the input itself, `recover X.recovering -o X`, or
/// anyone's file) is never written over; the next name is tried instead.
fn write_new_beside(output: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    use std::io::Write;
    for n in 0..100 {
        let mut tmp = output.as_os_str().to_owned();
        tmp.push(format!(".recovering-{}-{n}", std::process::id()));
        let tmp = PathBuf::from(tmp);
        let mut file = match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        if let Err(e) = file.write_all(bytes) {
            drop(file);
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
        return Ok(tmp);
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        "100 temporary files beside it exist already",
    ))
}

/// [`recover`] in memory: the rebuilt file and the report.
pub fn recover_bytes(input: &[u8]) -> Result<(Vec<u8>, RecoverReport), RecoverError> {
    let mut scan = scan(input);
    if let Some(d) = &scan.damage {
        if d.offset == 0
            && matches!(
                d.problem,
                Problem::NotMcap
                    | Problem::Empty
                    | Problem::Truncated {
                        record: "leading magic",
                        ..
                    }
            )
        {
            return Err(RecoverError::NotMcap {
                path: PathBuf::new(),
                damage: d.clone(),
            });
        }
    }
    let write_err = |source| RecoverError::Write {
        path: PathBuf::new(),
        source,
    };
    let bytes_lost = if scan.data_complete {
        0
    } else {
        // Damage mid-file: the whole chunks beyond it are kept too.
        let resynced = resync(input, &mut scan);
        let tail = if resynced.reached_end {
            0
        } else {
            scan.len - scan.good_end
        };
        resynced.skipped + tail
    };
    let last_log_time = scan.messages.iter().map(|m| m.log_time).max();
    let library = if scan.header.library.is_empty() {
        crate::recorder::LIBRARY
    } else {
        &scan.header.library
    };
    let mut w = write_options(library)
        .profile(scan.header.profile.as_str())
        .create(Cursor::new(Vec::new()))
        .map_err(write_err)?;
    for (&id, s) in &scan.schemas {
        w.add_schema_with_id(id, &s.name, &s.encoding, &s.data)
            .map_err(write_err)?;
    }
    for (&id, c) in &scan.channels {
        w.add_channel_with_id(id, c.schema_id, &c.topic, &c.message_encoding, &c.metadata)
            .map_err(write_err)?;
    }
    w.flush().map_err(write_err)?;
    for m in &scan.metadata {
        let record = mcap::records::Metadata {
            name: m.name.clone(),
            metadata: m.entries.clone(),
        };
        w.write_metadata(&record).map_err(write_err)?;
    }
    for a in &scan.attachments {
        let attachment = mcap::Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: std::borrow::Cow::Borrowed(&input[a.data.clone()]),
        };
        w.attach(&attachment).map_err(write_err)?;
    }
    let recovery: BTreeMap<String, String> = [
        ("input_bytes", scan.len.to_string()),
        ("bytes_lost", bytes_lost.to_string()),
        ("messages_recovered", scan.messages.len().to_string()),
        ("chunks_recovered", scan.chunks.to_string()),
        (
            "damage",
            scan.damage
                .as_ref()
                .map_or_else(|| "none".to_owned(), |d| d.to_string()),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_owned(), v))
    .collect();
    w.write_metadata(&mcap::records::Metadata {
        name: RECOVERY_RECORD.to_owned(),
        metadata: recovery,
    })
    .map_err(write_err)?;
    w.flush().map_err(write_err)?;

    // Keep the input's chunk boundaries: finish a chunk wherever the input's chunk changes.
    let mut chunk = None;
    for m in &scan.messages {
        if m.chunk != chunk {
            w.flush().map_err(write_err)?;
            chunk = m.chunk;
        }
        let header = MessageHeader {
            channel_id: m.channel_id,
            sequence: m.sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header, scan.payload(input, m))
            .map_err(write_err)?;
    }
    w.finish().map_err(write_err)?;
    let out = w.into_inner().into_inner();
    let report = RecoverReport {
        messages_recovered: scan.messages.len() as u64,
        chunks_recovered: scan.chunks,
        bytes_lost,
        last_log_time,
        input_bytes: scan.len,
        output_bytes: out.len() as u64,
        damage: scan.damage,
        input_compressions: scan
            .compressions
            .into_iter()
            .map(|(c, n)| (if c.is_empty() { "none".to_owned() } else { c }, n))
            .collect(),
    };
    Ok((out, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_kept_is_an_error_and_writes_nothing() {
        let dir = std::env::temp_dir().join(format!("runlog-recover-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (input, output) = (dir.join("magic.mcap"), dir.join("out.mcap"));
        std::fs::write(&input, crate::records::MAGIC).unwrap();
        let err = recover(&input, &output).unwrap_err();
        assert!(matches!(err, RecoverError::NothingKept { .. }), "{err}");
        assert!(!output.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
