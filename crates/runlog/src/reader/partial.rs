//! The partial walk of a log ([`PartialWalk`]): mapped, walked and checked as
//! [`LogReader::open_partial`] walks it, its messages counted only, then read again one chunk at
//! a time or copied out for the wanted channels ([`LogReader::open_partial_channels`]), so that
//! memory does not grow with the file (`replay` of a damaged log).

use std::path::{Path, PathBuf};

use hal::SensorFrame;

use super::{
    channel_ids, checked_channels, decode_as, not_mcap, LogReader, PartialLog, RawMessage,
    ReadError, Stamped,
};
use crate::decode;
use crate::metadata::MetadataRecord;
use crate::records::{self, MessageRef, Scan};
use crate::topic;

/// A log walked and checked as [`LogReader::open_partial`] walks it — the same damage at the same
/// offset, the same definitions, counts and metadata — with the file mapped and the messages only
/// counted; its accepted messages can then be read again one chunk (or lone message record) at
/// a time, in file order ([`Self::source`]). For a reader whose memory must not grow with the
/// file (`replay` of a damaged log). While it lives, the map's shared lock keeps a recorder
/// from replacing the file.
#[derive(Debug)]
pub struct PartialWalk {
    path: PathBuf,
    bytes: crate::mapped::LogBytes,
    scan: Scan,
    /// Channel topics by id (a copy: the rewalk borrows the scan).
    topics: std::collections::BTreeMap<u16, String>,
}

impl PartialWalk {
    /// Map and walk the log at `path`. `Err` only when the file cannot be read or is not MCAP
    /// at all (as [`LogReader::open_partial`]).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path = path.as_ref();
        let bytes = crate::mapped::load(path).map_err(|source| ReadError::Io {
            path: path.to_owned(),
            source,
        })?;
        let scan = records::count(&bytes);
        not_mcap(path, &scan)?;
        let topics = scan
            .channels
            .iter()
            .map(|(&id, c)| (id, c.topic.clone()))
            .collect();
        Ok(Self {
            path: path.to_owned(),
            bytes,
            scan,
            topics,
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where reading stopped, as [`PartialLog::error`] says it; `None` if the file is good.
    pub fn error(&self) -> Option<ReadError> {
        self.scan.damage.clone().map(|damage| ReadError::Damaged {
            path: self.path.clone(),
            damage,
        })
    }

    /// Whether every message the writer wrote was read.
    pub fn is_data_complete(&self) -> bool {
        self.scan.data_complete
    }

    /// Every metadata record, in file order.
    pub fn metadata(&self) -> &[MetadataRecord] {
        &self.scan.metadata
    }

    /// The ids of the channels on `topic` (checked or not).
    pub fn channel_ids(&self, topic: &str) -> Vec<u16> {
        channel_ids(&self.scan, topic)
    }

    /// The ids of the channels on `topic`, checked as [`LogReader::json`] checks them (the
    /// same error).
    pub fn checked_channels(
        &mut self,
        topic: &str,
        schema_name: Option<&str>,
    ) -> Result<Vec<u16>, ReadError> {
        // Only an error needs the channel's first message: found by reading on.
        let failed = std::cell::Cell::new(None);
        let checked = checked_channels(&self.path, &self.scan, topic, schema_name, |id| {
            failed.set(Some(id));
            0
        });
        let (Err(ReadError::Decode { reason, .. }), Some(id)) = (&checked, failed.get()) else {
            return checked;
        };
        let reason = reason.clone();
        let mut offset = None;
        for i in 0..self.source_count() {
            self.source(i, |m| {
                if m.channel_id == id && offset.is_none() {
                    offset = Some(m.offset);
                }
            })?;
            if offset.is_some() {
                break;
            }
        }
        Err(ReadError::Decode {
            path: self.path.clone(),
            offset: offset.unwrap_or(0),
            topic: topic.to_owned(),
            reason,
        })
    }

    /// Chunks (and lone message records) holding accepted messages.
    pub fn source_count(&self) -> usize {
        self.scan.sources.len()
    }

    /// Give the messages of source `i` (see [`Self::source_count`]), in file order, to `each`.
    /// `Err` only if the file changed since it was walked.
    pub fn source(
        &mut self,
        i: usize,
        mut each: impl FnMut(RawMessage<'_>),
    ) -> Result<(), ReadError> {
        let Self {
            path,
            bytes,
            scan,
            topics,
        } = self;
        records::kept_source(bytes, scan, i, |m, data| {
            each(RawMessage {
                channel_id: m.channel_id,
                topic: topics.get(&m.channel_id).map_or("", String::as_str),
                sequence: m.sequence,
                log_time_ns: m.log_time,
                publish_time_ns: m.publish_time,
                offset: m.offset,
                data,
            });
            Ok::<(), std::convert::Infallible>(())
        })
        .map_err(|e| changed(path, e))
    }

    /// A sensor frame decoded from `m`, a message of the log at `path`, as
    /// [`LogReader::frames`] decodes it (the same error).
    pub fn frame(path: &Path, m: &RawMessage<'_>) -> Result<Stamped<SensorFrame>, ReadError> {
        decode_as(
            path,
            topic::FRAMES,
            decode::sensor_frame,
            (m.log_time_ns, m.offset, m.data),
        )
    }

    /// A [`LogReader`] of the walk holding the messages of the channels whose topic `wanted`
    /// accepts (payloads copied), and the damage (see [`LogReader::open_partial_channels`]).
    pub fn reader(&mut self, wanted: impl Fn(&str) -> bool) -> Result<PartialLog, ReadError> {
        let ids: Vec<u16> = self
            .scan
            .channels
            .iter()
            .filter(|(_, c)| wanted(&c.topic))
            .map(|(&id, _)| id)
            .collect();
        let mut kept = Vec::new();
        let mut messages = Vec::new();
        // (`MessageRef::chunk` is then the rewalk's numbering, which only `recover` uses.)
        records::kept_messages(&self.bytes, &mut self.scan, |m, data| {
            if ids.contains(&m.channel_id) {
                let at = kept.len();
                kept.extend_from_slice(data);
                messages.push(MessageRef {
                    data: at..kept.len(),
                    inflated: None,
                    ..m.clone()
                });
            }
            Ok::<(), std::convert::Infallible>(())
        })
        .map_err(|e| changed(&self.path, e))?;
        let sources = std::mem::take(&mut self.scan.sources);
        let mut scan = self.scan.clone();
        self.scan.sources = sources;
        for a in &mut scan.attachments {
            let at = kept.len();
            kept.extend_from_slice(&self.bytes[a.data.clone()]);
            a.data = at..kept.len();
        }
        scan.messages = messages;
        scan.count_only = false;
        Ok(PartialLog {
            log: LogReader::from_scan(self.path.clone(), kept, scan),
            error: self.error(),
        })
    }
}

/// The error of a rewalk that found the file changed.
fn changed(path: &Path, e: records::Rewalk<std::convert::Infallible>) -> ReadError {
    match e {
        records::Rewalk::Changed(offset) => ReadError::Io {
            path: path.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("byte {offset}: the file changed while it was being read"),
            ),
        },
        records::Rewalk::Stopped(never) => match never {},
    }
}
