//! `runlog` — every cornerbot run, simulated, replayed or on the board, recorded to an MCAP file
//! that Foxglove opens without configuration, and read back well enough to run the robot's
//! software again on the same data.
//!
//! - [`recorder`]: [`Recorder`] writes the project channels (raw sensor frames, motor commands,
//!   corner events, mapper events — bit-exact JSON) and Foxglove views of them (transforms, poses,
//!   single-beam laser scans, scene entities, log lines), chunked and flushed every second of log
//!   time so a killed process loses about the last second. Encoding and writing happen on a
//!   writer thread; the caller's thread only hands over typed messages.
//! - [`reader`]: [`LogReader`] checks a log record by record (framing, CRCs, indexes) and gives
//!   typed iterators in log-time order; damage is a [`ReadError`] naming the byte offset, after
//!   whatever was readable. [`LogReader::open_channels`] reads only the chunks of the channels
//!   wanted (a replay's), through the summary.
//! - [`stream`]: [`ChunkStream`] reads the same chunks one at a time, checked, for a replay
//!   that runs beside its reader; fail-fast (any problem: read with `LogReader` instead).
//! - [`replay`]: [`ReplayRobot`] is a `hal::Robot` that yields a log's frames.
//! - [`recover`](mod@recover): rebuilds a valid, indexed file from the complete chunks of a
//!   truncated one.
//! - [`inspect`]: a serialisable summary of a log (duration, channels, rates, metadata).
//!
//! [`summarize`] and [`recover()`] map the log (under a shared lock, see `mapped`) and keep no
//! per-message state, so their memory does not grow with the file: on a 10-hour, 2.3 GB log,
//! about 1 MB and 30 MB of anonymous memory (2.6 and 4.8 GB when they read it whole).
//! [`LogReader`] holds the whole file and every message's place in it.
//!
//! Every reader also reads chunks compressed with `zstd` or `lz4` (as `mcap compress` leaves
//! them), with the same results. The recorder writes uncompressed chunks unless asked
//! ([`RecorderConfig::compression`], [`Compression`]); [`recover_with`] can keep or change a
//! log's compression.
//!
//! The file layout — every channel, schema and metadata key — is documented in `FORMAT.md`.
#![warn(missing_docs)]

pub mod compression;
pub mod foxglove;
pub mod geometry;
pub mod inspect;
pub mod metadata;
pub mod reader;
pub mod recorder;
pub mod recover;
pub mod replay;
pub mod scene;
pub mod schema;
pub mod stream;
pub mod topic;

mod decode;
mod encode;
mod mapped;
mod mcap_writer;
mod recompress;
mod records;
mod worker;

pub use compression::Compression;
pub use decode::{
    motor_command as motor_command_from_json, sensor_frame as sensor_frame_from_json,
    MotorCommandReader,
};
pub use encode::motor_command as motor_command_json;
pub use geometry::{Point2, Segment, SensorMount};
pub use hal::Pose2;
pub use inspect::{summarize, LogSummary};
pub use metadata::{FileAttachment, MetadataRecord, RunMetadata};
pub use reader::{
    ChannelInfo, Damage, LogReader, PartialLog, PartialWalk, Problem, RawMessage, ReadError,
    Stamped,
};
pub use recorder::{ChunkPolicy, RecordError, Recorder, RecorderConfig};
pub use records::MAX_CHUNK_BYTES;
pub use recover::{
    create_new_beside, recover, recover_with, recoverable, RecoverError, RecoverOptions,
    RecoverReport, Recoverable,
};
pub use replay::{CommandDivergence, ReplayError, ReplayRobot};
pub use schema::JsonSchema;
pub use stream::{ChunkStream, StreamMessage};
