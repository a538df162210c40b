//! Reading a run log back: metadata, channels with counts and rates, and typed iterators of the
//! project channels in log-time order.
//!
//! [`LogReader::open`] reads the whole file and checks every record (see the `records` walk):
//! any damage is an error naming the byte offset. [`LogReader::open_partial`] keeps what was
//! readable — whole chunks before the damage — and returns the error beside it, which is what
//! `inspect` and `replay` of a crashed run want. Nothing here panics on bad input.

use std::marker::PhantomData;
use std::path::{Path, PathBuf};

use hal::{CornerEvent, MotorCommand, SensorFrame};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::metadata::{FileAttachment, MetadataRecord, RunMetadata, EXTRA_RECORD, RUN_RECORD};
use crate::records::{scan, MessageRef, Scan};
pub use crate::records::{Damage, Problem};
use crate::schema::{self, MESSAGE_ENCODING};
use crate::topic;

/// Why a log could not be read (completely).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The file is truncated or corrupt at a byte offset.
    #[error("{}: {damage}", path.display())]
    Damaged {
        /// The log file.
        path: PathBuf,
        /// Where and how.
        damage: Damage,
    },
    /// A message does not decode as its channel's type.
    #[error("{}: byte {offset}: message on {topic}: {reason}", path.display())]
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
    #[error("{}: metadata record `{record}`{}: {reason}", path.display(),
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
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes_partial(path, bytes)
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
        let error = scan.damage.clone().map(|damage| ReadError::Damaged {
            path: path.clone(),
            damage,
        });
        if let Some(ReadError::Damaged { damage, .. }) = &error {
            let nothing = matches!(damage.problem, Problem::NotMcap) && damage.offset == 0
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
        let mut order: Vec<usize> = (0..scan.messages.len()).collect();
        order.sort_by_key(|&i| scan.messages[i].log_time);
        Ok(PartialLog {
            log: LogReader {
                path,
                bytes,
                scan,
                order,
            },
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
        let mut out: Vec<ChannelInfo> = self
            .scan
            .channels
            .iter()
            .map(|(&id, c)| {
                let schema = self.scan.schemas.get(&c.schema_id);
                ChannelInfo {
                    id,
                    topic: c.topic.clone(),
                    schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
                    schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
                    message_encoding: c.message_encoding.clone(),
                    message_count: 0,
                    first_log_time_ns: None,
                    last_log_time_ns: None,
                    rate_hz: None,
                }
            })
            .collect();
        for &i in &self.order {
            let m = &self.scan.messages[i];
            if let Ok(k) = out.binary_search_by_key(&m.channel_id, |c| c.id) {
                let c = &mut out[k];
                c.message_count += 1;
                c.first_log_time_ns.get_or_insert(m.log_time);
                c.last_log_time_ns = Some(m.log_time);
            }
        }
        for c in &mut out {
            if let (Some(a), Some(b)) = (c.first_log_time_ns, c.last_log_time_ns) {
                if c.message_count >= 2 && b > a {
                    c.rate_hz = Some((c.message_count - 1) as f64 / ((b - a) as f64 * 1e-9));
                }
            }
        }
        out
    }

    /// The channel on `topic`, if there is one (the first by id).
    pub fn channel(&self, topic: &str) -> Option<ChannelInfo> {
        self.channels().into_iter().find(|c| c.topic == topic)
    }

    /// Messages read.
    pub fn message_count(&self) -> u64 {
        self.scan.messages.len() as u64
    }

    /// Whole chunks read.
    pub fn chunk_count(&self) -> u32 {
        self.scan.chunks
    }

    /// Log time of the first message, nanoseconds.
    pub fn start_time_ns(&self) -> Option<u64> {
        self.order.first().map(|&i| self.scan.messages[i].log_time)
    }

    /// Log time of the last message, nanoseconds.
    pub fn end_time_ns(&self) -> Option<u64> {
        self.order.last().map(|&i| self.scan.messages[i].log_time)
    }

    /// Log time from the first message to the last, nanoseconds (0 when empty).
    pub fn duration_ns(&self) -> u64 {
        match (self.start_time_ns(), self.end_time_ns()) {
            (Some(a), Some(b)) => b - a,
            _ => 0,
        }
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
            data: &self.bytes[m.data.clone()],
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
        let ids = self.channel_ids(topic);
        let mut first_error = None;
        for id in &ids {
            let c = &self.scan.channels[id];
            let schema = self.scan.schemas.get(&c.schema_id).map(|s| s.name.as_str());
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
                // Point at the channel's first message (the channel record itself has no
                // offset kept); 0 if it has none.
                let offset = self
                    .scan
                    .messages
                    .iter()
                    .find(|m| m.channel_id == *id)
                    .map_or(0, |m| m.offset);
                first_error = Some(ReadError::Decode {
                    path: self.path.clone(),
                    offset,
                    topic: topic.to_owned(),
                    reason,
                });
                break;
            }
        }
        Decoded {
            log: self,
            next: 0,
            ids: if first_error.is_some() {
                Vec::new()
            } else {
                ids
            },
            topic: topic.to_owned(),
            pending: first_error,
            _value: PhantomData,
        }
    }

    /// Raw sensor frames from `/cornerbot/frames`.
    pub fn frames(&self) -> Decoded<'_, SensorFrame> {
        self.json(topic::FRAMES, Some(&schema::SENSOR_FRAME.name))
    }

    /// Motor commands from `/cornerbot/commands`.
    pub fn commands(&self) -> Decoded<'_, MotorCommand> {
        self.json(topic::COMMANDS, Some(&schema::MOTOR_COMMAND.name))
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
    _value: PhantomData<fn() -> T>,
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
            let data = &self.log.bytes[m.data.clone()];
            return Some(match serde_json::from_slice(data) {
                Ok(value) => Ok(Stamped {
                    log_time_ns: m.log_time,
                    offset: m.offset,
                    value,
                }),
                Err(e) => Err(ReadError::Decode {
                    path: self.log.path.clone(),
                    offset: m.offset,
                    topic: self.topic.clone(),
                    reason: format!("not a {}: {e}", std::any::type_name::<T>()),
                }),
            });
        }
        None
    }
}
