//! Recovery: a valid, indexed MCAP file rebuilt from whatever is whole in a damaged one.
//!
//! A run killed mid-write leaves a file without its summary, usually ending inside a chunk.
//! [`recover`] keeps every definition, metadata record, attachment and message that the strict
//! walk accepted — every complete chunk before the first damage, and every one after it that
//! checks (a flipped bit mid-file loses only its chunk), chunk boundaries preserved —
//! writes them to a new file with a fresh summary, and reports what was lost. The new file also
//! carries a `cornerbot.recovery` metadata record saying what was done. The input is mapped and
//! the output written straight to its file, so memory does not grow with the log. Chunks of the input
//! compressed with `zstd` or `lz4` are kept like any other. [`recover`] writes the output
//! uncompressed; [`recover_with`] keeps the input's compression when all its kept chunks use one
//! (or uses the one asked for), compressing the uncompressed output's chunks in a second pass
//! ([`RecoverReport::input_compressions`] and [`RecoverReport::output_compression`] say what
//! each uses).

use std::collections::BTreeMap;
use std::io::{BufWriter, Cursor, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use serde::Serialize;

use crate::compression::Compression;
use crate::records::{
    count, kept_messages, resync, scan, Damage, MessageRef, Problem, Rewalk, Scan,
};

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
    /// Channels whose definitions were taken from the input's summary section because the
    /// chunk that defined them was damaged (0 when nothing needed it).
    pub definitions_from_summary: u32,
    /// Log time of the last message kept, nanoseconds.
    pub last_log_time: Option<u64>,
    /// Size of the input, bytes.
    pub input_bytes: u64,
    /// Size of the output, bytes.
    pub output_bytes: u64,
    /// Where and why reading the input stopped; `None` if it was undamaged.
    pub damage: Option<Damage>,
    /// The input's chunks kept, by compression (`none`, `zstd`, `lz4`).
    pub input_compressions: BTreeMap<String, u32>,
    /// The compression of the output's chunks (`none`, `lz4`, `zstd`).
    pub output_compression: String,
}

/// What [`recover`] of a damaged log would keep, found without writing anything: what
/// `inspect` tells before one runs it (a log cut inside its first chunk keeps nothing, and
/// `recover` then refuses to write).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Recoverable {
    /// Messages [`recover`] would write ([`RecoverReport::messages_recovered`]); 0: it would
    /// fail with [`RecoverError::NothingKept`].
    pub messages: u64,
    /// Whole chunks whose messages it would keep ([`RecoverReport::chunks_recovered`]).
    pub chunks: u32,
    /// Bytes of the data section it would not keep ([`RecoverReport::bytes_lost`]).
    pub bytes_lost: u64,
}

/// What [`recover`] of the log at `input` would keep, writing nothing (the same walk, so the
/// two never disagree). Fails as [`recover`] does on a file that cannot be read or is not MCAP.
pub fn recoverable(input: impl AsRef<Path>) -> Result<Recoverable, RecoverError> {
    let input = input.as_ref();
    let bytes = crate::mapped::load(input).map_err(|source| RecoverError::Io {
        path: input.to_owned(),
        source,
    })?;
    let plan = plan(&bytes, count(&bytes)).map_err(|e| named(e, input, input))?;
    Ok(Recoverable {
        messages: plan.scan.message_count,
        chunks: plan.scan.chunks,
        bytes_lost: plan.bytes_lost,
    })
}

/// How [`recover_with`] writes its output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RecoverOptions {
    /// The output's chunk compression; `None`: the input's, when all its kept chunks use one
    /// (else uncompressed).
    pub compression: Option<Compression>,
}

impl RecoverOptions {
    /// The compression of the output of a walk that kept chunks of `compressions` (by MCAP name).
    fn output(&self, compressions: &BTreeMap<String, u32>) -> Compression {
        self.compression.unwrap_or_else(|| {
            let mut names = compressions.keys();
            match (names.next(), names.next()) {
                (Some(only), None) => Compression::from_mcap_name(only).unwrap_or_default(),
                _ => Compression::None,
            }
        })
    }
}

/// Why recovery failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecoverError {
    /// A file could not be read or written.
    #[error("{}: {source}", hal::source::shown(path))]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The input is not an MCAP file: nothing to recover.
    #[error("{}: {damage}", hal::source::shown(path))]
    NotMcap {
        /// The input.
        path: PathBuf,
        /// What is wrong at its start.
        damage: Damage,
    },
    /// Not one message of the input is readable: the output would hold no run, so none is written.
    #[error(
        "{}: no message could be kept ({}); nothing written",
        hal::source::shown(path),
        damage.as_ref().map_or_else(|| "the log holds none".to_owned(), ToString::to_string)
    )]
    NothingKept {
        /// The input.
        path: PathBuf,
        /// Where and why reading the input stopped; `None` if it is whole but holds no message.
        damage: Option<Damage>,
    },
    /// Writing the output failed.
    #[error("{}: writing MCAP: {source}", hal::source::shown(path))]
    Write {
        /// The output.
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
    },
}

/// Rebuild `output` from the readable part of `input` (they may be the same path: the input is
/// mapped, or read whole, first and the output written to a new temporary file, then renamed
/// into place). Fails with [`RecoverError::NothingKept`], writing nothing, if no message could
/// be kept. The input is walked twice — once counting what can be kept, then again writing it
/// straight to the file — so memory does not grow with it; the output is byte for byte what
/// [`recover_bytes`] builds in memory.
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoverReport, RecoverError> {
    recover_with(
        input,
        output,
        &RecoverOptions {
            compression: Some(Compression::None),
        },
    )
}

/// [`recover`], the output's chunks compressed as `options` say. With a compression, the
/// uncompressed output is written first, then its chunks compressed into the final file (the
/// first is mapped, so memory still does not grow with the log); uncompressed, the output is
/// exactly [`recover`]'s.
pub fn recover_with(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
    options: &RecoverOptions,
) -> Result<RecoverReport, RecoverError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let bytes = crate::mapped::load(input).map_err(|source| RecoverError::Io {
        path: input.to_owned(),
        source,
    })?;
    let in_paths = |e| named(e, input, output);
    let mut plan = plan(&bytes, count(&bytes)).map_err(in_paths)?;
    if plan.scan.message_count == 0 {
        return Err(RecoverError::NothingKept {
            path: input.to_owned(),
            damage: plan.scan.damage,
        });
    }
    let io = |source| RecoverError::Io {
        path: output.to_owned(),
        source,
    };
    let (tmp, file) = create_new_beside(output, "recovering").map_err(io)?;
    let written = write_kept(&bytes, &mut plan, BufWriter::with_capacity(1 << 16, file))
        .map_err(in_paths)
        .and_then(|mut w| {
            let n = w.stream_position().map_err(io)?;
            w.into_inner().map_err(|e| io(e.into_error()))?;
            Ok(n)
        });
    let compression = options.output(&plan.scan.compressions);
    let written = written.and_then(|n| {
        if compression == Compression::None {
            return Ok((tmp.clone(), n));
        }
        let packed = compress_file(&tmp, output, compression);
        let _ = std::fs::remove_file(&tmp);
        packed
    });
    let (tmp, report) = match written {
        Ok((file, n)) => (file, plan.report(n, compression)),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    };
    // On disk before it replaces anything (the output may be the input itself): a crash or power
    // cut after the rename must find the recovered log, not an empty file; and a quota or network
    // file system that refuses data only when it is flushed is reported here, naming the output.
    let synced = std::fs::OpenOptions::new()
        .write(true)
        .open(&tmp)
        .and_then(|f| f.sync_all());
    if let Err(e) = synced.and_then(|()| std::fs::rename(&tmp, output)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(report)
}

/// The finished uncompressed output `tmp` with its chunks compressed with `compression`, into
/// another new file beside `output`: that file and its size.
fn compress_file(
    tmp: &Path,
    output: &Path,
    compression: Compression,
) -> Result<(PathBuf, u64), RecoverError> {
    let io = |source| RecoverError::Io {
        path: output.to_owned(),
        source,
    };
    let bytes = crate::mapped::load(tmp).map_err(io)?;
    let (packed, file) = create_new_beside(output, "recovering").map_err(io)?;
    let done = crate::recompress::compress_chunks(
        &bytes,
        compression,
        BufWriter::with_capacity(1 << 16, file),
    )
    .and_then(|(w, n)| w.into_inner().map(|_| n).map_err(|e| e.into_error()));
    match done {
        Ok(n) => Ok((packed, n)),
        Err(e) => {
            let _ = std::fs::remove_file(&packed);
            Err(io(e))
        }
    }
}

/// `e`, from the walk of `input` or the writing of `output`, naming them.
fn named(e: RecoverError, input: &Path, output: &Path) -> RecoverError {
    match e {
        RecoverError::NotMcap { damage, .. } => RecoverError::NotMcap {
            path: input.to_owned(),
            damage,
        },
        RecoverError::Write { source, .. } => RecoverError::Write {
            path: output.to_owned(),
            source,
        },
        RecoverError::Io { source, path } if path.as_os_str().is_empty() => RecoverError::Io {
            path: input.to_owned(),
            source,
        },
        other => other,
    }
}

/// Create a new file beside `path`, named `PATH.TAG-PID-N` (cut to fit: `name_beside`), and
/// return its name and the file.
/// It is created with `create_new`, so an existing file there (the input itself, `recover
/// X.recovering -o X`, or anyone's file) is never written over; the next name is tried instead.
/// What a file that is written whole or not at all is first written to (`recover`'s output, the
/// command line's JSON and pictures), then renamed over `path`.
pub fn create_new_beside(path: &Path, tag: &str) -> std::io::Result<(PathBuf, std::fs::File)> {
    for n in 0..100 {
        let tmp = name_beside(path, &format!(".{tag}-{}-{n}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        "100 temporary files beside it exist already",
    ))
}

/// `path` with `suffix` added to its file name, the name first cut (by whole characters) so
/// that the result fits in the 255 bytes a file name may have on the common file systems: a
/// valid name near that limit must not fail for the sake of its temporary file.
fn name_beside(path: &Path, suffix: &str) -> PathBuf {
    const NAME_MAX: usize = 255;
    match path.file_name() {
        Some(name) if name.len() + suffix.len() > NAME_MAX => {
            let mut short = String::new();
            for c in name.to_string_lossy().chars() {
                if short.len() + c.len_utf8() + suffix.len() > NAME_MAX {
                    break;
                }
                short.push(c);
            }
            path.with_file_name(short + suffix)
        }
        _ => {
            let mut name = path.as_os_str().to_owned();
            name.push(suffix);
            PathBuf::from(name)
        }
    }
}

/// What a walk of the input found, and what the output will say about it.
struct Plan {
    /// The walk (after [`resync`] when the data section is damaged).
    scan: Scan,
    bytes_lost: u64,
    /// Channels whose definitions came from the input's summary (their chunk was damaged).
    definitions_from_summary: u32,
}

impl Plan {
    /// The report, for an output of `output_bytes` compressed with `compression`.
    fn report(self, output_bytes: u64, compression: Compression) -> RecoverReport {
        let scan = self.scan;
        RecoverReport {
            messages_recovered: scan.message_count,
            chunks_recovered: scan.chunks,
            bytes_lost: self.bytes_lost,
            definitions_from_summary: self.definitions_from_summary,
            last_log_time: crate::reader::end_time_ns(&scan),
            input_bytes: scan.len,
            output_bytes,
            damage: scan.damage,
            input_compressions: scan
                .compressions
                .into_iter()
                .map(|(c, n)| (if c.is_empty() { "none".to_owned() } else { c }, n))
                .collect(),
            output_compression: compression.name().to_owned(),
        }
    }
}

/// Refuse an input that is not MCAP; else take in the whole chunks beyond mid-file damage.
fn plan(input: &[u8], mut scan: Scan) -> Result<Plan, RecoverError> {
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
    let (bytes_lost, definitions_from_summary) = if scan.data_complete {
        (0, 0)
    } else {
        // Damage mid-file: the whole chunks beyond it are kept too.
        let resynced = resync(input, &mut scan);
        let tail = if resynced.reached_end {
            0
        } else {
            scan.len - scan.good_end
        };
        (resynced.skipped + tail, resynced.definitions_from_summary)
    };
    Ok(Plan {
        scan,
        bytes_lost,
        definitions_from_summary,
    })
}

fn write_err(source: mcap::McapError) -> RecoverError {
    RecoverError::Write {
        path: PathBuf::new(),
        source,
    }
}

/// Start the output in `out`: header, definitions, metadata, attachments and the recovery
/// record — everything before the messages.
fn write_head<W: Write + Seek>(
    input: &[u8],
    plan: &Plan,
    out: W,
) -> Result<mcap::Writer<W>, RecoverError> {
    let scan = &plan.scan;
    let library = if scan.header.library.is_empty() {
        crate::recorder::LIBRARY
    } else {
        &scan.header.library
    };
    let mut w = write_options(library)
        .profile(scan.header.profile.as_str())
        .create(out)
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
        ("bytes_lost", plan.bytes_lost.to_string()),
        ("messages_recovered", scan.message_count.to_string()),
        ("chunks_recovered", scan.chunks.to_string()),
        (
            "definitions_from_summary",
            plan.definitions_from_summary.to_string(),
        ),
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
    Ok(w)
}

/// Write one kept message, finishing the output's chunk wherever the input's chunk changes
/// (`chunk`: the input chunk of the message before), so the input's chunk boundaries are kept.
fn write_message<W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    chunk: &mut Option<u32>,
    m: &MessageRef,
    data: &[u8],
) -> Result<(), RecoverError> {
    if m.chunk != *chunk {
        w.flush().map_err(write_err)?;
        *chunk = m.chunk;
    }
    let header = MessageHeader {
        channel_id: m.channel_id,
        sequence: m.sequence,
        log_time: m.log_time,
        publish_time: m.publish_time,
    };
    w.write_to_known_channel(&header, data).map_err(write_err)
}

/// The whole output of a counting walk's `plan` of `input`, written to `out` (returned): the
/// messages are read again chunk by chunk ([`kept_messages`]) as they are written.
fn write_kept<W: Write + Seek>(input: &[u8], plan: &mut Plan, out: W) -> Result<W, RecoverError> {
    let mut w = write_head(input, plan, out)?;
    let mut chunk = None;
    kept_messages(input, &mut plan.scan, |m, data| {
        write_message(&mut w, &mut chunk, m, data)
    })
    .map_err(|e| match e {
        Rewalk::Changed(offset) => RecoverError::Io {
            path: PathBuf::new(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("byte {offset}: the input changed while it was being recovered"),
            ),
        },
        Rewalk::Stopped(e) => e,
    })?;
    w.finish().map_err(write_err)?;
    Ok(w.into_inner())
}

/// [`recover`] in memory: the rebuilt file and the report. The messages are kept in memory
/// between reading and writing ([`recover`] reads them twice instead); the output is the same.
pub fn recover_bytes(input: &[u8]) -> Result<(Vec<u8>, RecoverReport), RecoverError> {
    recover_bytes_with(
        input,
        &RecoverOptions {
            compression: Some(Compression::None),
        },
    )
}

/// [`recover_bytes`], the output's chunks compressed as `options` say; the output is what
/// [`recover_with`] writes.
pub fn recover_bytes_with(
    input: &[u8],
    options: &RecoverOptions,
) -> Result<(Vec<u8>, RecoverReport), RecoverError> {
    let plan = plan(input, scan(input))?;
    let mut w = write_head(input, &plan, Cursor::new(Vec::new()))?;
    let mut chunk = None;
    for m in &plan.scan.messages {
        write_message(&mut w, &mut chunk, m, plan.scan.payload(input, m))?;
    }
    w.finish().map_err(write_err)?;
    let mut out = w.into_inner().into_inner();
    let compression = options.output(&plan.scan.compressions);
    if compression != Compression::None {
        out = crate::recompress::compress_chunks(&out, compression, Vec::new())
            .map_err(|source| RecoverError::Io {
                path: PathBuf::new(),
                source,
            })?
            .0;
    }
    let report = plan.report(out.len() as u64, compression);
    Ok((out, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_input_compression_is_kept_only_when_it_is_one() {
        let map = |names: &[(&str, u32)]| -> BTreeMap<String, u32> {
            names.iter().map(|&(k, n)| (k.to_owned(), n)).collect()
        };
        let keep = RecoverOptions::default();
        assert_eq!(keep.output(&map(&[("zstd", 3)])), Compression::Zstd);
        assert_eq!(keep.output(&map(&[("lz4", 3)])), Compression::Lz4);
        assert_eq!(keep.output(&map(&[("", 3)])), Compression::None);
        assert_eq!(keep.output(&map(&[("", 1), ("lz4", 3)])), Compression::None);
        assert_eq!(
            keep.output(&map(&[("lz4", 1), ("zstd", 3)])),
            Compression::None
        );
        assert_eq!(keep.output(&map(&[])), Compression::None);
        let zstd = RecoverOptions {
            compression: Some(Compression::Zstd),
        };
        assert_eq!(zstd.output(&map(&[("lz4", 1), ("", 3)])), Compression::Zstd);
    }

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
