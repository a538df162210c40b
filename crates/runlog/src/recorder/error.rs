//! Why recording failed ([`RecordError`]): what every `record_*` call, [`Recorder::flush`] and
//! [`Recorder::finish`] return, and what the writer thread's deferred errors become.

use std::io;
use std::path::PathBuf;

// Only the docs name it.
#[cfg(doc)]
use super::Recorder;

/// Why recording failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The log file could not be created or written (or the writer thread not started).
    #[error("{}: {source}", hal::source::shown(path))]
    Io {
        /// The log file (empty for in-memory writers).
        path: PathBuf,
        /// What the operating system said.
        source: io::Error,
    },
    /// Another recorder (another run, perhaps another process) is writing this log file now, or
    /// `inspect` or `recover` holds its shared lock while reading it.
    #[error("{}: another run is writing this log now (or `cornerbot inspect` or `recover` is reading it); give this run another log file", hal::source::shown(path))]
    Busy {
        /// The log file.
        path: PathBuf,
    },
    /// The writer thread stopped after an error, which an earlier call returned; nothing more
    /// is recorded.
    #[error(
        "{}: the log writer stopped after an earlier error: {reason}",
        hal::source::shown(path)
    )]
    WriterFailed {
        /// The log file (empty for in-memory writers).
        path: PathBuf,
        /// The earlier error.
        reason: String,
    },
    /// The writer thread panicked (a bug); the file is not finished.
    #[error(
        "{}: the log writer thread panicked: {reason}",
        hal::source::shown(path)
    )]
    WriterPanicked {
        /// The log file (empty for in-memory writers).
        path: PathBuf,
        /// The panic message.
        reason: String,
    },
    /// The configuration cannot be recorded.
    #[error("recorder configuration: {0}")]
    Config(String),
    /// A message could not be serialised.
    #[error("{topic}: serialising message: {source}")]
    Serialize {
        /// Channel topic.
        topic: String,
        /// serde_json's error.
        source: serde_json::Error,
    },
    /// A message has a value JSON cannot carry exactly (NaN or infinity), or is not an object.
    #[error("{topic}: {reason}")]
    BadValue {
        /// Channel topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// `record_json` was called for an existing topic with a different schema.
    #[error("{topic}: already registered with schema `{registered}`, not `{requested}`")]
    SchemaMismatch {
        /// Channel topic.
        topic: String,
        /// Schema it was registered with.
        registered: String,
        /// Schema of this call.
        requested: String,
    },
}
