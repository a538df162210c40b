//! What a [`Recorder`] is created with ([`RecorderConfig`]: metadata, attachments, sensors,
//! the mapper's schema, chunking and compression), when it finishes chunks and flushes
//! ([`ChunkPolicy`]), and the settings it refuses ([`RecorderConfig::validate`]).

use serde::{Deserialize, Serialize};

use super::RecordError;
use crate::compression::Compression;
use crate::geometry::{self, SensorMount};
use crate::metadata::{FileAttachment, RunMetadata};
use crate::schema::JsonSchema;
use crate::worker;

// Only the docs name it.
#[cfg(doc)]
use super::Recorder;

/// When chunks are finished and the file flushed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChunkPolicy {
    /// Finish the current chunk and flush the file when a message's log time reaches the next
    /// multiple of this period, nanoseconds (> 0). Bounds the log time lost to a crash.
    pub flush_period_ns: u64,
    /// Also finish a chunk once it holds more than this many bytes.
    pub max_chunk_bytes: u64,
    /// After each flush, also have the file written to the storage device (`fsync`, on the
    /// writer thread), and at the end the whole file and the folder entry naming it, so that a
    /// power cut or a system crash, not only a killed process, loses at most about one period.
    /// Only for a log made by [`Recorder::create`] (a plain writer has nothing to sync). Off by
    /// default: a simulated run can be run again from its seed, and syncing a fast simulation's
    /// log costs it far more than the writing; a board run, which cannot be repeated and writes
    /// in real time, turns it on.
    pub sync: bool,
}

impl Default for ChunkPolicy {
    fn default() -> Self {
        Self {
            flush_period_ns: 1_000_000_000,
            max_chunk_bytes: 1 << 20,
            sync: false,
        }
    }
}

/// Everything a [`Recorder`] needs at creation.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RecorderConfig {
    /// The run's description, written as metadata records.
    pub metadata: RunMetadata,
    /// Files to carry in the log (scenario file, robot description).
    pub attachments: Vec<FileAttachment>,
    /// The rangers, in the order of `SensorFrame::ranges`; each gets a transform and a scan topic.
    pub sensors: Vec<SensorMount>,
    /// Schema of `/cornerbot/mapper`; `None` registers the generic `cornerbot.MapperEvent`.
    pub mapper_schema: Option<JsonSchema>,
    /// Chunking and flushing.
    pub chunk_policy: ChunkPolicy,
    /// How chunks are compressed (default: not at all, the same bytes as before compression
    /// existed). The CRC of a chunk is over its uncompressed records; the writer thread pays for
    /// the compression, and a chunk larger than the readers accept decompressed
    /// ([`crate::MAX_CHUNK_BYTES`]) is written uncompressed.
    pub compression: Compression,
}

impl RecorderConfig {
    /// Check the settings a recorder refuses, without creating anything (so a bad configuration
    /// never leaves an empty log behind).
    pub fn validate(&self) -> Result<(), RecordError> {
        if self.chunk_policy.flush_period_ns == 0 {
            return Err(RecordError::Config("flush_period_ns must be > 0".into()));
        }
        for (i, s) in self.sensors.iter().enumerate() {
            if !hal::spec::is_channel_name(&s.name) {
                return Err(RecordError::Config(format!(
                    "sensor {i} has name `{}`; use letters, digits, `_` and `-`",
                    s.name
                )));
            }
            if !geometry::is_finite(&s.pose) {
                return Err(RecordError::Config(format!(
                    "sensor `{}` has a non-finite pose",
                    s.name
                )));
            }
            if self.sensors[..i].iter().any(|o| o.name == s.name) {
                return Err(RecordError::Config(format!(
                    "two sensors are named `{}`",
                    s.name
                )));
            }
        }
        if self.sensors.len() > usize::from(u16::MAX - worker::SCANS) {
            return Err(RecordError::Config(format!(
                "{} sensors; at most {} can be recorded",
                self.sensors.len(),
                u16::MAX - worker::SCANS
            )));
        }
        Ok(())
    }
}
