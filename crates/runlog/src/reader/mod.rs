//! Reading a run log back: metadata, channels with counts and rates, and typed iterators of the
//! project channels in log-time order.
//!
//! [`LogReader::open`] reads the whole file and checks every record (see the `records` walk):
//! any damage is an error naming the byte offset. [`LogReader::open_partial`] keeps what was
//! readable — whole chunks before the damage — and returns the error beside it, which is what
//! `inspect` and `replay` of a crashed run want. Nothing here panics on bad input.
//!
//! [`LogReader::open_channels`] reads only the chunks of the wanted channels, through the
//! summary (`indexed`); [`PartialWalk`] walks a log in memory that does not grow with the file
//! (`partial`).

use std::path::{Path, PathBuf};

use hal::{CornerEvent, MotorCommand, SensorFrame};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::decode;
use crate::metadata::{FileAttachment, MetadataRecord, RunMetadata, EXTRA_RECORD, RUN_RECORD};
use crate::records::{scan, MessageRef, Scan};
pub use crate::records::{Damage, Problem};
use crate::schema::{self, MESSAGE_ENCODING};
use crate::topic;

mod indexed;
mod partial;

use indexed::read_indexed;
pub use partial::PartialWalk;

/// Why a log could not be read (completely).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be read.
    #[error("{}: {source}", hal::source::shown(path))]
    Io {
        /// The log file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file is truncated or corrupt at a byte offset.
    #[error("{}: {damage}", hal::source::shown(path))]
    Damaged {
        /// The log file.
        path: PathBuf,
        /// Where and how.
        damage: Damage,
    },
    /// A message does not decode as its channel's type.
    #[error(
        "{}: byte {offset}: message on {topic}: {reason}",
        hal::source::shown(path)
    )]
    Decode {
        /// The log file.
        path: PathBuf,
        /// Byte offset of the message record.
        offset: u64,
        /// Channel topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// The run's metadata record is missing or bad.
    #[error("{}: metadata record `{record}`{}: {reason}", hal::source::shown(path),
        offset.map(|o| format!(" at byte {o}")).unwrap_or_default())]
    Metadata {
        /// The log file.
        path: PathBuf,
        /// Name of the metadata record.
        record: String,
        /// Byte offset of the record, if there is one.
        offset: Option<u64>,
        /// What is wrong.
        reason: String,
    },
}

impl ReadError {
    /// The byte offset the error is about, if any.
    pub fn offset(&self) -> Option<u64> {
        match self {
            ReadError::Io { .. } => None,
            ReadError::Damaged { damage, .. } => Some(damage.offset),
            ReadError::Decode { offset, .. } => Some(*offset),
            ReadError::Metadata { offset, .. } => *offset,
        }
    }
}

/// A value with the log time it was recorded at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stamped<T> {
    /// Log time, nanoseconds (simulated or board time).
    pub log_time_ns: u64,
    /// Byte offset of the message record in the file.
    pub offset: u64,
    /// The value.
    pub value: T,
}

/// One message as stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawMessage<'a> {
    /// Channel id.
    pub channel_id: u16,
    /// Channel topic.
    pub topic: &'a str,
    /// Per-channel sequence number the recorder gave it.
    pub sequence: u32,
    /// Log time, nanoseconds.
    pub log_time_ns: u64,
    /// Publish time, nanoseconds (the recorder writes the log time).
    pub publish_time_ns: u64,
    /// Byte offset of the message record.
    pub offset: u64,
    /// Payload (JSON text for every channel the recorder writes).
    pub data: &'a [u8],
}

/// A channel, with what its messages add up to.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelInfo {
    /// Channel id.
    pub id: u16,
    /// Topic.
    pub topic: String,
    /// Schema name (empty: no schema).
    pub schema_name: String,
    /// Schema encoding, e.g. `jsonschema`.
    pub schema_encoding: String,
    /// Message encoding, e.g. `json`.
    pub message_encoding: String,
    /// Messages read.
    pub message_count: u64,
    /// Log time of the first message, nanoseconds.
    pub first_log_time_ns: Option<u64>,
    /// Log time of the last message, nanoseconds.
    pub last_log_time_ns: Option<u64>,
    /// Mean rate, `(count − 1) / (last − first)`, hertz; `None` below two messages or with no
    /// time between them.
    pub rate_hz: Option<f64>,
}

/// A log read as far as it could be, with the error that stopped reading, if any.
#[derive(Debug)]
pub struct PartialLog {
    /// Everything readable.
    pub log: LogReader,
    /// Where reading stopped; `None` if the whole file is good.
    pub error: Option<ReadError>,
}

/// A run log in memory, checked. See the module docs.
#[derive(Debug)]
pub struct LogReader {
    path: PathBuf,
    bytes: Vec<u8>,
    scan: Scan,
    /// Indices into `scan.messages`, by log time (file order among equal times).
    order: Vec<usize>,
}

impl LogReader {
    /// Read and check the log at `path`; any damage is an error.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        Self::open_partial(path)?.into_complete()
    }

    /// Read the log at `path`, keeping what is readable. `Err` only when the file cannot be read
    /// or is not MCAP at all.
    pub fn open_partial(path: impl AsRef<Path>) -> Result<PartialLog, ReadError> {
        // Read, not mapped as by `summarize` and `recover`: a reader may live long, and the
        // shared lock guarding a map would keep a recorder from replacing the log meanwhile.
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes_partial(path, bytes)
    }

    /// Read the log at `path` as far as the channels whose topic `wanted` accepts need: through
    /// the summary's chunk indexes, only the chunks holding their messages (and chunks whose
    /// channels the index does not say), plus the header, metadata records and attachments.
    /// What is read is checked as [`Self::open_partial`] checks it (framing, CRCs, references),
    /// the summary's CRC, and the statistics' message counts of the wanted channels against what
    /// was read. Chunks not read are not checked: damage there is not seen (use `open` for
    /// that); nor is a changed value in a metadata record, which MCAP covers only by the
    /// data-section CRC of the whole file (record names are checked against the index). The reader holds only what was read — `messages`, `channels`, counts and
    /// [`Self::chunk_count`] cover those chunks.
    ///
    /// A file without a usable summary (unfinished, damaged there, or anything unexpected on
    /// the way) is walked whole, as by [`Self::open_partial`], keeping only the wanted channels'
    /// messages ([`Self::open_partial_channels`]): the result then says where the damage is.
    ///
    /// Recorder logs keep the `/cornerbot/*` channels in chunks of their own (`FORMAT.md`), so
    /// `open_channels(path, |t| t.starts_with("/cornerbot/"))` reads about a fifth of a
    /// simulated run's file.
    pub fn open_channels(
        path: impl AsRef<Path>,
        wanted: impl Fn(&str) -> bool,
    ) -> Result<PartialLog, ReadError> {
        let path = path.as_ref();
        let io = |source| ReadError::Io {
            path: path.to_owned(),
            source,
        };
        let mut file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        if let Some(scan) = read_indexed(&mut file, len, &wanted).map_err(io)? {
            return Ok(PartialLog {
                log: Self::from_scan(path.to_owned(), scan.0, scan.1),
                error: None,
            });
        }
        drop(file);
        Self::open_partial_channels(path, wanted)
    }

    /// Walk and check the log at `path` as [`Self::open_partial`] does — every record, the same
    /// damage at the same offset, the same channels, counts, metadata and attachments — but keep
    /// the messages of the channels whose topic `wanted` accepts only, their payloads copied out
    /// of the file, which is mapped rather than read (as by `summarize` and `recover`): memory
    /// grows with the wanted messages, not with the file. The map (and its shared lock) is gone
    /// when this returns.
    pub fn open_partial_channels(
        path: impl AsRef<Path>,
        wanted: impl Fn(&str) -> bool,
    ) -> Result<PartialLog, ReadError> {
        PartialWalk::open(path)?.reader(wanted)
    }

    fn from_scan(path: PathBuf, bytes: Vec<u8>, scan: Scan) -> Self {
        let mut order: Vec<usize> = (0..scan.messages.len()).collect();
        order.sort_by_key(|&i| scan.messages[i].log_time);
        LogReader {
            path,
            bytes,
            scan,
            order,
        }
    }

    /// Check a log held in memory (`path` is only used in messages); any damage is an error.
    pub fn from_bytes(path: impl Into<PathBuf>, bytes: Vec<u8>) -> Result<Self, ReadError> {
        Self::from_bytes_partial(path, bytes)?.into_complete()
    }

    /// Read a log held in memory, keeping what is readable.
    pub fn from_bytes_partial(
        path: impl Into<PathBuf>,
        bytes: Vec<u8>,
    ) -> Result<PartialLog, ReadError> {
        let path = path.into();
        let scan = scan(&bytes);
        let error = not_mcap(&path, &scan)?;
        Ok(PartialLog {
            log: Self::from_scan(path, bytes, scan),
            error,
        })
    }

    /// The file this log was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Size of the file, bytes.
    pub fn file_len(&self) -> u64 {
        self.scan.len
    }

    /// Where reading stopped, if the file is damaged.
    pub fn damage(&self) -> Option<&Damage> {
        self.scan.damage.as_ref()
    }

    /// Whether every message the writer wrote was read (the data section is whole). A file can
    /// be data-complete with a damaged summary.
    pub fn is_data_complete(&self) -> bool {
        self.scan.data_complete
    }

    /// The MCAP header's library string (which software wrote the file).
    pub fn library(&self) -> &str {
        &self.scan.header.library
    }

    /// The MCAP header's profile.
    pub fn profile(&self) -> &str {
        &self.scan.header.profile
    }

    /// Every metadata record, in file order.
    pub fn metadata(&self) -> &[MetadataRecord] {
        &self.scan.metadata
    }

    /// The run's description from the `cornerbot.run` and `cornerbot.extra` records.
    pub fn run_metadata(&self) -> Result<RunMetadata, ReadError> {
        let find = |name: &str| self.scan.metadata.iter().find(|m| m.name == name);
        let Some(run) = find(RUN_RECORD) else {
            return Err(ReadError::Metadata {
                path: self.path.clone(),
                record: RUN_RECORD.into(),
                offset: None,
                reason: "not in the file".into(),
            });
        };
        RunMetadata::from_records(&run.entries, find(EXTRA_RECORD).map(|m| &m.entries)).map_err(
            |reason| ReadError::Metadata {
                path: self.path.clone(),
                record: RUN_RECORD.into(),
                offset: Some(run.offset),
                reason,
            },
        )
    }

    /// The attached files, in file order.
    pub fn attachments(&self) -> Vec<FileAttachment> {
        self.scan
            .attachments
            .iter()
            .map(|a| FileAttachment {
                name: a.name.clone(),
                media_type: a.media_type.clone(),
                data: self.bytes[a.data.clone()].to_vec(),
            })
            .collect()
    }

    /// Every channel, by id, with counts and rates of the messages read.
    pub fn channels(&self) -> Vec<ChannelInfo> {
        channel_infos(&self.scan)
    }

    /// The channel on `topic`, if there is one (the first by id).
    pub fn channel(&self, topic: &str) -> Option<ChannelInfo> {
        self.channels().into_iter().find(|c| c.topic == topic)
    }

    /// Messages read.
    pub fn message_count(&self) -> u64 {
        self.scan.message_count
    }

    /// Whole chunks read.
    pub fn chunk_count(&self) -> u32 {
        self.scan.chunks
    }

    /// Whole chunks read, by compression (`""`: uncompressed; `zstd`, `lz4`).
    pub fn chunk_compressions(&self) -> &std::collections::BTreeMap<String, u32> {
        &self.scan.compressions
    }

    /// Log time of the first message, nanoseconds.
    pub fn start_time_ns(&self) -> Option<u64> {
        start_time_ns(&self.scan)
    }

    /// Log time of the last message, nanoseconds.
    pub fn end_time_ns(&self) -> Option<u64> {
        end_time_ns(&self.scan)
    }

    /// Log time from the first message to the last, nanoseconds (0 when empty).
    pub fn duration_ns(&self) -> u64 {
        match (self.start_time_ns(), self.end_time_ns()) {
            (Some(a), Some(b)) => b - a,
            _ => 0,
        }
    }

    /// The walk's result, for the summary.
    pub(crate) fn scan(&self) -> &Scan {
        &self.scan
    }

    fn raw(&self, m: &MessageRef) -> RawMessage<'_> {
        RawMessage {
            channel_id: m.channel_id,
            topic: self
                .scan
                .channels
                .get(&m.channel_id)
                .map_or("", |c| c.topic.as_str()),
            sequence: m.sequence,
            log_time_ns: m.log_time,
            publish_time_ns: m.publish_time,
            offset: m.offset,
            data: self.scan.payload(&self.bytes, m),
        }
    }

    /// Every message, in log-time order.
    pub fn messages(&self) -> impl Iterator<Item = RawMessage<'_>> + '_ {
        self.order.iter().map(|&i| self.raw(&self.scan.messages[i]))
    }

    /// The messages on `topic`, in log-time order.
    pub fn messages_on<'a>(&'a self, topic: &str) -> impl Iterator<Item = RawMessage<'a>> + 'a {
        let ids = self.channel_ids(topic);
        self.order
            .iter()
            .map(|&i| &self.scan.messages[i])
            .filter(move |m| ids.contains(&m.channel_id))
            .map(|m| self.raw(m))
    }

    fn channel_ids(&self, topic: &str) -> Vec<u16> {
        self.scan
            .channels
            .iter()
            .filter(|(_, c)| c.topic == topic)
            .map(|(&id, _)| id)
            .collect()
    }

    /// The JSON messages on `topic`, decoded as `T`, in log-time order. With `schema_name`,
    /// the channel must be registered with that schema (else one error is yielded).
    pub fn json<'a, T: DeserializeOwned>(
        &'a self,
        topic: &str,
        schema_name: Option<&str>,
    ) -> Decoded<'a, T> {
        self.decoded(topic, schema_name, |_| None)
    }

    /// [`Self::json`], trying `fast` on each message first (serde_json where it says `None`).
    fn decoded<'a, T: DeserializeOwned>(
        &'a self,
        topic: &str,
        schema_name: Option<&str>,
        fast: fn(&[u8]) -> Option<T>,
    ) -> Decoded<'a, T> {
        let (ids, pending) = match self.checked_channels(topic, schema_name) {
            Ok(ids) => (ids, None),
            Err(e) => (Vec::new(), Some(e)),
        };
        Decoded {
            log: self,
            next: 0,
            ids,
            topic: topic.to_owned(),
            pending,
            fast,
        }
    }

    /// The ids of the channels on `topic`, each checked to carry JSON (with schema
    /// `schema_name`, if given).
    fn checked_channels(
        &self,
        topic: &str,
        schema_name: Option<&str>,
    ) -> Result<Vec<u16>, ReadError> {
        checked_channels(&self.path, &self.scan, topic, schema_name, |id| {
            self.scan
                .messages
                .iter()
                .find(|m| m.channel_id == id)
                .map_or(0, |m| m.offset)
        })
    }

    /// The JSON text of the messages on `topic`, undecoded, in log-time order; the channel is
    /// checked as by [`Self::json`].
    pub fn payloads<'a>(
        &'a self,
        topic: &str,
        schema_name: Option<&str>,
    ) -> Result<Vec<Stamped<&'a [u8]>>, ReadError> {
        let ids = self.checked_channels(topic, schema_name)?;
        Ok(self
            .order
            .iter()
            .map(|&i| &self.scan.messages[i])
            .filter(|m| ids.contains(&m.channel_id))
            .map(|m| Stamped {
                log_time_ns: m.log_time,
                offset: m.offset,
                value: self.scan.payload(&self.bytes, m),
            })
            .collect())
    }

    /// The motor commands of `/cornerbot/commands` as stored: JSON text, to compare with
    /// [`crate::motor_command_json`] of a command without decoding (equal texts are the same
    /// command, bit for bit).
    pub fn command_payloads(&self) -> Result<Vec<Stamped<&[u8]>>, ReadError> {
        self.payloads(topic::COMMANDS, Some(&schema::MOTOR_COMMAND.name))
    }

    /// Raw sensor frames from `/cornerbot/frames`.
    pub fn frames(&self) -> Decoded<'_, SensorFrame> {
        self.decoded(
            topic::FRAMES,
            Some(&schema::SENSOR_FRAME.name),
            decode::sensor_frame,
        )
    }

    /// Motor commands from `/cornerbot/commands`.
    pub fn commands(&self) -> Decoded<'_, MotorCommand> {
        self.decoded(
            topic::COMMANDS,
            Some(&schema::MOTOR_COMMAND.name),
            decode::motor_command,
        )
    }

    /// Corner events from `/cornerbot/corners`.
    pub fn corners(&self) -> Decoded<'_, CornerEvent> {
        self.json(topic::CORNERS, Some(&schema::CORNER_EVENT.name))
    }

    /// Mapper events from `/cornerbot/mapper`, as JSON values (any schema).
    pub fn mapper_events(&self) -> Decoded<'_, serde_json::Value> {
        self.json(topic::MAPPER, None)
    }
}

/// `Err` if the walk found no MCAP file at all (nothing to read), else the damage, if any, as
/// the error beside what was read.
pub(crate) fn not_mcap(path: &Path, scan: &Scan) -> Result<Option<ReadError>, ReadError> {
    let error = scan.damage.clone().map(|damage| ReadError::Damaged {
        path: path.to_owned(),
        damage,
    });
    if let Some(ReadError::Damaged { damage, .. }) = &error {
        let nothing = matches!(damage.problem, Problem::NotMcap | Problem::Empty)
            && damage.offset == 0
            || matches!(
                damage.problem,
                Problem::Truncated {
                    record: "leading magic",
                    ..
                }
            );
        if nothing {
            return Err(error.expect("matched above"));
        }
    }
    Ok(error)
}

/// The ids of the channels of `scan` on `topic`, each checked to carry JSON (with schema
/// `schema_name`, if given). An error points at the channel's first message in file order,
/// `first_offset(id)` (the channel record itself has no offset kept; 0 if it has none).
fn checked_channels(
    path: &Path,
    scan: &Scan,
    topic: &str,
    schema_name: Option<&str>,
    first_offset: impl Fn(u16) -> u64,
) -> Result<Vec<u16>, ReadError> {
    let ids: Vec<u16> = channel_ids(scan, topic);
    for id in &ids {
        let c = &scan.channels[id];
        let schema = scan.schemas.get(&c.schema_id).map(|s| s.name.as_str());
        let reason = if c.message_encoding != MESSAGE_ENCODING {
            Some(format!(
                "channel {id} has message encoding `{}`, expected `{MESSAGE_ENCODING}`",
                c.message_encoding
            ))
        } else if schema_name.is_some_and(|want| schema != Some(want)) {
            Some(format!(
                "channel {id} has schema `{}`, expected `{}`",
                schema.unwrap_or(""),
                schema_name.unwrap_or("")
            ))
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(ReadError::Decode {
                path: path.to_owned(),
                offset: first_offset(*id),
                topic: topic.to_owned(),
                reason,
            });
        }
    }
    Ok(ids)
}

/// The ids of the channels of `scan` on `topic`.
fn channel_ids(scan: &Scan, topic: &str) -> Vec<u16> {
    scan.channels
        .iter()
        .filter(|(_, c)| c.topic == topic)
        .map(|(&id, _)| id)
        .collect()
}

/// A message's payload `data` decoded as `T`: by `fast` first, else by serde_json (an error
/// names the message).
fn decode_as<T: DeserializeOwned>(
    path: &Path,
    topic: &str,
    fast: fn(&[u8]) -> Option<T>,
    (log_time_ns, offset, data): (u64, u64, &[u8]),
) -> Result<Stamped<T>, ReadError> {
    if let Some(value) = fast(data) {
        return Ok(Stamped {
            log_time_ns,
            offset,
            value,
        });
    }
    match serde_json::from_slice(data) {
        Ok(value) => Ok(Stamped {
            log_time_ns,
            offset,
            value,
        }),
        Err(e) => Err(ReadError::Decode {
            path: path.to_owned(),
            offset,
            topic: topic.to_owned(),
            reason: format!("not a {}: {e}", std::any::type_name::<T>()),
        }),
    }
}

/// Every channel of `scan`, by id, with counts and rates of the messages read (from the walk's
/// tallies, so the same whether it kept the messages or counted them).
pub(crate) fn channel_infos(scan: &Scan) -> Vec<ChannelInfo> {
    scan.channels
        .iter()
        .map(|(&id, c)| {
            let schema = scan.schemas.get(&c.schema_id);
            let tally = scan.tally.get(&id);
            let count = tally.map_or(0, |t| t.count);
            let (first, last) = (tally.map(|t| t.first), tally.map(|t| t.last));
            let rate_hz = match (first, last) {
                (Some(a), Some(b)) if count >= 2 && b > a => {
                    Some((count - 1) as f64 / ((b - a) as f64 * 1e-9))
                }
                _ => None,
            };
            ChannelInfo {
                id,
                topic: c.topic.clone(),
                schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
                schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
                message_encoding: c.message_encoding.clone(),
                message_count: count,
                first_log_time_ns: first,
                last_log_time_ns: last,
                rate_hz,
            }
        })
        .collect()
}

/// Log time of the first message `scan` read, nanoseconds.
pub(crate) fn start_time_ns(scan: &Scan) -> Option<u64> {
    scan.tally.values().map(|t| t.first).min()
}

/// Log time of the last message `scan` read, nanoseconds.
pub(crate) fn end_time_ns(scan: &Scan) -> Option<u64> {
    scan.tally.values().map(|t| t.last).max()
}

impl PartialLog {
    /// The log if nothing was wrong, else the error.
    pub fn into_complete(self) -> Result<LogReader, ReadError> {
        match self.error {
            None => Ok(self.log),
            Some(e) => Err(e),
        }
    }
}

/// Iterator of a channel's messages decoded as `T`, from [`LogReader::json`] and friends.
pub struct Decoded<'a, T> {
    log: &'a LogReader,
    next: usize,
    ids: Vec<u16>,
    topic: String,
    pending: Option<ReadError>,
    /// A decoder for the recorder's own form of `T` (`None`: ask serde_json).
    fast: fn(&[u8]) -> Option<T>,
}

impl<T: DeserializeOwned> Iterator for Decoded<'_, T> {
    type Item = Result<Stamped<T>, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Some(e) = self.pending.take() {
            return Some(Err(e));
        }
        while let Some(&i) = self.log.order.get(self.next) {
            self.next += 1;
            let m = &self.log.scan.messages[i];
            if !self.ids.contains(&m.channel_id) {
                continue;
            }
            let data = self.log.scan.payload(&self.log.bytes, m);
            return Some(decode_as(
                &self.log.path,
                &self.topic,
                self.fast,
                (m.log_time, m.offset, data),
            ));
        }
        None
    }
}
