//! `inspect`: what a log holds — duration, channels with counts and rates, metadata,
//! attachments, and damage — as one serialisable struct with a human-readable `Display`.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::mapped;
use crate::metadata::MetadataRecord;
use crate::reader::{self, ChannelInfo, Damage, LogReader, ReadError};
use crate::records::{self, Scan};

/// An attached file, without its contents.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct AttachmentInfo {
    /// File name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Size, bytes.
    pub bytes: u64,
}

/// Summary of a log, for `cornerbot inspect` (JSON via serde, text via `Display`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LogSummary {
    /// The file, as JSON text (where bytes that are not UTF-8 cannot be given).
    pub path: String,
    /// The file, as a path: what the text view shows (with [`hal::source::shown`]).
    #[serde(skip)]
    pub file: PathBuf,
    /// Its size, bytes.
    pub file_bytes: u64,
    /// MCAP header library (the writer).
    pub library: String,
    /// No damage anywhere.
    pub complete: bool,
    /// Every message the writer wrote was read (true also when only the summary is damaged).
    pub data_complete: bool,
    /// Where reading stopped, if it did.
    pub damage: Option<Damage>,
    /// Log time of the first message, nanoseconds.
    pub start_time_ns: Option<u64>,
    /// Log time of the last message, nanoseconds.
    pub end_time_ns: Option<u64>,
    /// From the first message to the last, seconds.
    pub duration_s: f64,
    /// Messages read.
    pub message_count: u64,
    /// Whole chunks read.
    pub chunk_count: u32,
    /// Whole chunks read, by compression: `none`, `zstd`, `lz4`.
    pub chunk_compressions: BTreeMap<String, u32>,
    /// Channels, by id.
    pub channels: Vec<ChannelInfo>,
    /// Metadata records, in file order.
    pub metadata: Vec<MetadataRecord>,
    /// Attachments, in file order.
    pub attachments: Vec<AttachmentInfo>,
}

/// Summarise the log at `path`, damaged or not; `Err` only if it cannot be read as MCAP at all.
/// Every record is checked as by [`LogReader::open_partial`], whose [`LogReader::summary`] this
/// equals, but the file is mapped and the messages only counted, so memory does not grow with
/// the file (a compressed chunk's records live only while it is checked).
pub fn summarize(path: impl AsRef<Path>) -> Result<LogSummary, ReadError> {
    let path = path.as_ref();
    let bytes = mapped::load(path).map_err(|source| ReadError::Io {
        path: path.to_owned(),
        source,
    })?;
    let scan = records::count(&bytes);
    reader::not_mcap(path, &scan)?;
    Ok(summary_of(path, &scan))
}

impl LogReader {
    /// This log's summary.
    pub fn summary(&self) -> LogSummary {
        summary_of(self.path(), self.scan())
    }
}

/// The summary of the walk `scan` of the file at `path`.
fn summary_of(path: &Path, scan: &Scan) -> LogSummary {
    let start_time_ns = reader::start_time_ns(scan);
    let end_time_ns = reader::end_time_ns(scan);
    let duration_ns = match (start_time_ns, end_time_ns) {
        (Some(a), Some(b)) => b - a,
        _ => 0,
    };
    LogSummary {
        path: path.display().to_string(),
        file: path.to_owned(),
        file_bytes: scan.len,
        library: scan.header.library.clone(),
        complete: scan.damage.is_none(),
        data_complete: scan.data_complete,
        damage: scan.damage.clone(),
        start_time_ns,
        end_time_ns,
        duration_s: duration_ns as f64 * 1e-9,
        message_count: scan.message_count,
        chunk_count: scan.chunks,
        chunk_compressions: scan
            .compressions
            .iter()
            .map(|(c, &n)| (if c.is_empty() { "none" } else { c }.to_owned(), n))
            .collect(),
        channels: reader::channel_infos(scan),
        metadata: scan.metadata.clone(),
        attachments: scan
            .attachments
            .iter()
            .map(|a| AttachmentInfo {
                name: a.name.clone(),
                media_type: a.media_type.clone(),
                bytes: a.data.len() as u64,
            })
            .collect(),
    }
}

/// Long metadata values (scenario text) are cut to this many characters in the text view.
const SHOWN_VALUE_CHARS: usize = 60;

/// Metadata entries shown whole in the text view: the command line says how the run was made
/// (its settings, `--mapper beta=…`, come last, where a cut would lose them).
const SHOWN_WHOLE: [&str; 1] = ["command_line"];

impl fmt::Display for LogSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "file:      {} ({} bytes, written by {})",
            hal::source::shown(&self.file),
            self.file_bytes,
            self.library
        )?;
        match &self.damage {
            None => writeln!(f, "status:    complete")?,
            Some(d) if self.data_complete => {
                writeln!(f, "status:    all messages read; summary damaged at {d}")?
            }
            // `recover` reads what this reader reads: for a chunk it cannot read, it is no help.
            Some(d) if matches!(d.problem, crate::reader::Problem::Unsupported(_)) => {
                writeln!(f, "status:    UNREADABLE from {d}")?
            }
            // What `recover` would keep is not this walk's to say (it also takes the chunks
            // after the damage): `cornerbot inspect` adds it ([`crate::recoverable`]).
            Some(d) => writeln!(f, "status:    DAMAGED at {d}")?,
        }
        // Which compressions the chunks use: `mcap compress`ed logs say so here.
        let compressions = match self.chunk_compressions.len() {
            0 => String::new(),
            1 if self.chunk_compressions.contains_key("none") => ", uncompressed".to_owned(),
            1 => self
                .chunk_compressions
                .keys()
                .map(|c| format!(", {c}"))
                .collect(),
            _ => {
                let each: Vec<String> = self
                    .chunk_compressions
                    .iter()
                    .map(|(c, n)| format!("{n} {c}"))
                    .collect();
                format!(": {}", each.join(", "))
            }
        };
        writeln!(
            f,
            "duration:  {:.3} s ({} messages in {} chunks{compressions})",
            self.duration_s, self.message_count, self.chunk_count
        )?;
        writeln!(f, "channels:")?;
        for c in &self.channels {
            let rate = c
                .rate_hz
                .map_or_else(|| "-".to_owned(), |r| format!("{r:.2} Hz"));
            writeln!(
                f,
                "  {:<24} {:<26} {:>8} msgs  {:>10}",
                c.topic, c.schema_name, c.message_count, rate
            )?;
        }
        for m in &self.metadata {
            writeln!(f, "metadata {}:", m.name)?;
            for (k, v) in &m.entries {
                let one_line = v.replace('\n', " ");
                let limit = if SHOWN_WHOLE.contains(&k.as_str()) {
                    usize::MAX
                } else {
                    SHOWN_VALUE_CHARS
                };
                let shown: String = one_line.chars().take(limit).collect();
                let more = if one_line.chars().count() > limit {
                    "…"
                } else {
                    ""
                };
                writeln!(f, "  {k} = {shown}{more}")?;
            }
        }
        for a in &self.attachments {
            writeln!(
                f,
                "attachment: {} ({}, {} bytes)",
                a.name, a.media_type, a.bytes
            )?;
        }
        Ok(())
    }
}
