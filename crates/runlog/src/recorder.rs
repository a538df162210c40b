//! Recording a run to MCAP.
//!
//! A [`Recorder`] registers every channel in a fixed order when it is created, writes the run's
//! metadata and attachments, then takes messages stamped with *log time* — simulated or board
//! time in nanoseconds, given by the caller. Nothing reads a clock, and nothing in the file
//! depends on how the work is split between threads, so the same inputs give a byte-identical
//! file.
//!
//! # Threads
//! Encoding and writing happen on a writer thread the recorder starts (the standard design of
//! robot loggers: rosbag2 does the same). A `record_*` call checks its input, copies it — owned
//! and unencoded — into the current batch and returns; the batch is handed to the writer thread
//! over a bounded channel at each flush boundary (and every [`BATCH_MESSAGES`] messages), so the
//! calling thread (the simulation or control loop) pays for a copy, not for JSON and I/O. When
//! the writer falls behind by [`QUEUED_BATCHES`] batches, a call waits for it. Mapper events,
//! `record_json` values and log lines are serialised by the caller's thread (their type is the
//! caller's); everything else is encoded by the writer thread. [`Recorder::record_step`] and
//! [`Recorder::record_poses`] hand over what a control loop records every frame in fewer, larger
//! messages. The writer thread writes the header, the channel definitions, the metadata and the
//! attachments first, then the messages; it polls its queue every 200 µs while batches keep
//! coming (handing a batch to a thread that is not waiting costs the caller no wake-up) and
//! sleeps until woken when the run is quiet.
//!
//! # Errors
//! Bad values are rejected synchronously, by the call that gives them: non-finite numbers
//! ([`RecordError::BadValue`]), a value that is not a JSON object, a schema mismatch, too many
//! ranges; so is a bad configuration at creation, and [`Recorder::create`] fails at once when the
//! file cannot be created. I/O errors after that (disk full, a failing writer — including while
//! writing the header and metadata) happen on the writer thread and are *deferred*: they are
//! returned by the first `record_*`, [`Recorder::flush`] or [`Recorder::finish`] call after the
//! writer thread stopped (at the latest by `finish`), and every later call returns
//! [`RecordError::WriterFailed`] with the same reason. A writer thread that panicked becomes
//! [`RecordError::WriterPanicked`]. No call blocks on a writer thread that has stopped.
//!
//! # Faults
//! Messages go into chunks that are assembled in memory, compressed if asked
//! ([`RecorderConfig::compression`]) and written whole: one chunk
//! sequence for the `/cornerbot/*` channels a replay needs and one for the Foxglove views (see
//! `FORMAT.md`). When a message's log time reaches the next [`ChunkPolicy::flush_period_ns`]
//! boundary (every second by default), the batch is handed over and the writer thread finishes
//! the current chunks and flushes the file to the operating system — the lag is only the queue,
//! normally well under a second of wall time. So a process killed with SIGKILL leaves a file whose
//! complete chunks are all readable: about the last period of log time is lost (plus what is
//! still queued), and [`crate::recover()`] rebuilds an indexed file from the rest. Flushing
//! hands the bytes to the kernel; a power cut or a system crash may lose more, unless
//! [`ChunkPolicy::sync`] is on: then each flush also waits for the storage device
//! (`fsync`), and so does the end of the file, with the folder that holds it.
//! [`Recorder::finish`] hands over the rest, waits for the writer thread and writes the summary
//! and index. Dropping a recorder without `finish` does the same and ignores errors (the Ctrl-C
//! path); call `finish` to see them.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use hal::{CornerEvent, MotorCommand, SensorFrame};
use serde::{Deserialize, Serialize};

use crate::compression::Compression;
use crate::foxglove::{self, Log, LogLevel};
use crate::geometry::{self, Segment, SensorMount};
use crate::mcap_writer::Lane;
use crate::metadata::{FileAttachment, RunMetadata, EXTRA_RECORD, RUN_RECORD};
use crate::scene::{self, MapView};
use crate::schema::{self, JsonSchema};
use crate::topic::{self, frame};
use crate::worker::{self, Definition, Message, Start, SCANS_PER_MESSAGE};
use hal::gp2d12::Reading;
use hal::Pose2;

/// Messages per batch at most: a batch is also handed over when it holds this many, so memory
/// stays bounded whatever the flush period.
pub const BATCH_MESSAGES: usize = 1024;
/// Batches queued for the writer thread at most before a `record_*` call waits for it: room for
/// the batches (seconds of log time) a fast simulation hands over while the writer thread is
/// busy with the kernel or sleeps between looks.
pub const QUEUED_BATCHES: usize = 64;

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

/// What the recorder knows of a channel (the writer thread knows the rest).
struct Slot {
    topic: String,
    schema_name: String,
    schema_json: String,
}

/// The lane of a channel: the `/cornerbot/*` channels are what a replay reads.
fn lane_of(topic: &str) -> Lane {
    if topic.starts_with("/cornerbot/") {
        Lane::Project
    } else {
        Lane::Views
    }
}

/// The recorder's side of the writer thread.
struct Link<W> {
    batches: SyncSender<Vec<Message>>,
    spare: Receiver<Vec<Message>>,
    ack: Receiver<()>,
    failed: Arc<AtomicBool>,
    thread: JoinHandle<Result<W, RecordError>>,
}

/// The MCAP header's `library` field: fixed per build, so files stay reproducible.
pub(crate) const LIBRARY: &str = concat!("cornerbot-runlog ", env!("CARGO_PKG_VERSION"));

/// Writes one run to an MCAP file. See the module docs for threads, timing and faults.
pub struct Recorder<W: Write + Send + 'static = BufWriter<File>> {
    path: PathBuf,
    slots: Vec<Slot>,
    by_topic: BTreeMap<String, usize>,
    sensors: Vec<SensorMount>,
    policy: ChunkPolicy,
    next_flush_ns: u64,
    batch: Vec<Message>,
    /// `None` once finished or once the writer thread's end was collected.
    link: Option<Link<W>>,
    /// The writer thread's error, once returned to the caller.
    failure: Option<String>,
    /// What `/scene/map` has shown so far (each map update sends only what changed).
    map_scene: scene::MapScene,
}

impl Recorder<BufWriter<File>> {
    /// Create (truncate) the log file at `path` and start recording. The file is locked
    /// (an advisory lock, held until the recorder is finished or dropped): a second recorder on
    /// the same path, in this process or another, is refused with [`RecordError::Busy`] before
    /// it truncates anything.
    pub fn create(path: impl AsRef<Path>, config: RecorderConfig) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let io = |source| RecordError::Io {
            path: path.to_owned(),
            source,
        };
        // Checked first: a refused configuration must not leave an empty file behind.
        config.validate()?;
        // Opened without truncating, so that a log another run is writing survives the refusal.
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(RecordError::Busy {
                    path: path.to_owned(),
                })
            }
            // A file system without locks: record unguarded rather than not at all.
            Err(std::fs::TryLockError::Error(_)) => {}
        }
        // Truncate only a file that has something in it. Truncating a new, empty file is not a
        // no-op on ext4: it arms the "replace by truncate" heuristic (auto_da_alloc), and closing
        // the log then forces block allocation and writeback of all of it on the recording
        // thread, which measured ~1.5 ms of a 22 ms run. An old log being replaced pays that,
        // as it would with `O_TRUNC`.
        if file.metadata().map_err(io)?.len() != 0 {
            file.set_len(0).map_err(io)?;
        }
        let sync = if config.chunk_policy.sync {
            // A second handle on the same open file, for the writer thread's fsync calls.
            Some(worker::DeviceSync {
                file: file.try_clone().map_err(io)?,
                path: path.to_owned(),
            })
        } else {
            None
        };
        Self::start(BufWriter::with_capacity(1 << 16, file), path, config, sync)
    }
}

impl<W: Write + Send + 'static> Recorder<W> {
    /// Start recording into `writer` (e.g. a `Cursor<Vec<u8>>`).
    pub fn new(writer: W, config: RecorderConfig) -> Result<Self, RecordError> {
        Self::start(writer, Path::new(""), config, None)
    }

    fn start(
        writer: W,
        path: &Path,
        config: RecorderConfig,
        sync: Option<worker::DeviceSync>,
    ) -> Result<Self, RecordError> {
        config.validate()?;
        let RecorderConfig {
            metadata,
            attachments,
            sensors,
            mapper_schema,
            chunk_policy,
            compression,
        } = config;
        let mut rec = Recorder {
            path: path.to_owned(),
            slots: Vec::new(),
            by_topic: BTreeMap::new(),
            sensors,
            policy: chunk_policy,
            next_flush_ns: chunk_policy.flush_period_ns,
            batch: Vec::with_capacity(BATCH_MESSAGES),
            link: None,
            failure: None,
            map_scene: scene::MapScene::new(),
        };

        // Fixed registration order: the slot constants of `worker` depend on it.
        let mapper_schema = mapper_schema.unwrap_or(schema::MAPPER_EVENT);
        let fixed: [(&str, &JsonSchema); worker::SCANS as usize] = [
            (topic::FRAMES, &schema::SENSOR_FRAME),
            (topic::COMMANDS, &schema::MOTOR_COMMAND),
            (topic::CORNERS, &schema::CORNER_EVENT),
            (topic::MAPPER, &mapper_schema),
            (topic::TF, &schema::FRAME_TRANSFORMS),
            (topic::ODOM, &schema::POSE_IN_FRAME),
            (topic::GROUND_TRUTH, &schema::POSE_IN_FRAME),
            (topic::SCENE_WALLS, &schema::SCENE_UPDATE),
            (topic::SCENE_MAP, &schema::SCENE_UPDATE),
            (topic::LOG, &schema::LOG),
        ];
        let scan_topics: Vec<String> = rec.sensors.iter().map(|s| topic::scan(&s.name)).collect();
        let laser_scan = schema::LASER_SCAN;
        let definitions = fixed
            .into_iter()
            .chain(scan_topics.iter().map(|t| (t.as_str(), &laser_scan)));
        let mut channels = Vec::new();
        for (t, s) in definitions {
            rec.add_slot(t, &s.name, &s.json);
            channels.push(Definition {
                topic: t.to_owned(),
                schema_name: s.name.to_string(),
                schema_json: s.json.to_string(),
                lane: lane_of(t),
            });
        }
        // The writer thread writes the header, definitions, metadata and attachments first.
        let start = Start {
            writer,
            library: LIBRARY,
            max_chunk_bytes: chunk_policy.max_chunk_bytes,
            compression,
            channels,
            metadata: vec![
                (RUN_RECORD.to_owned(), metadata.run_record()),
                (EXTRA_RECORD.to_owned(), metadata.extra),
            ],
            attachments,
            sensors: rec.sensors.clone(),
            flush_period_ns: chunk_policy.flush_period_ns,
            path: path.to_owned(),
            sync,
        };
        let (batches, batches_rx) = mpsc::sync_channel(QUEUED_BATCHES);
        let (spare_tx, spare) = mpsc::sync_channel(8);
        let (ack_tx, ack) = mpsc::sync_channel(1);
        let failed = Arc::new(AtomicBool::new(false));
        let thread_failed = Arc::clone(&failed);
        let thread = std::thread::Builder::new()
            .name("runlog-writer".into())
            .spawn(move || worker::run(start, batches_rx, spare_tx, ack_tx, thread_failed))
            .map_err(|source| RecordError::Io {
                path: path.to_owned(),
                source,
            })?;
        rec.link = Some(Link {
            batches,
            spare,
            ack,
            failed,
            thread,
        });
        Ok(rec)
    }

    fn add_slot(&mut self, topic: &str, schema_name: &str, json: &str) -> usize {
        self.slots.push(Slot {
            topic: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            schema_json: json.to_owned(),
        });
        self.by_topic.insert(topic.to_owned(), self.slots.len() - 1);
        self.slots.len() - 1
    }

    /// The error of a writer thread that has stopped: the first time its own error (or panic),
    /// then [`RecordError::WriterFailed`].
    fn stopped(&mut self) -> RecordError {
        let path = self.path.clone();
        if let Some(reason) = &self.failure {
            return RecordError::WriterFailed {
                path,
                reason: reason.clone(),
            };
        }
        let Some(link) = self.link.take() else {
            return RecordError::Config("recorder already finished".into());
        };
        drop(link.batches);
        link.thread.thread().unpark();
        let error = match link.thread.join() {
            Ok(Err(e)) => e,
            // Stopped without an error: only when the channel closed, which only we do.
            Ok(Ok(_)) => RecordError::WriterFailed {
                path,
                reason: "the writer thread ended early".into(),
            },
            Err(panic) => RecordError::WriterPanicked {
                path,
                reason: panic_message(&*panic),
            },
        };
        self.failure = Some(error.to_string());
        error
    }

    /// Hand the current batch to the writer thread.
    fn send(&mut self) -> Result<(), RecordError> {
        let Some(link) = &self.link else {
            return Err(self.stopped());
        };
        let next = link
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH_MESSAGES));
        let batch = std::mem::replace(&mut self.batch, next);
        if link.batches.send(batch).is_err() {
            return Err(self.stopped());
        }
        Ok(())
    }

    /// Queue `m`, stamped `log_time_ns`, for the writer thread: after a flush marker if it is the
    /// first message past a flush boundary.
    fn push(&mut self, log_time_ns: u64, m: Message) -> Result<(), RecordError> {
        match &self.link {
            Some(link) if !link.failed.load(Ordering::Acquire) => {}
            _ => return Err(self.stopped()),
        }
        if log_time_ns >= self.next_flush_ns {
            // Finish the chunks holding the previous period and hand them to the OS.
            self.batch.push(Message::Flush { ack: false });
            let period = self.policy.flush_period_ns;
            self.next_flush_ns = (log_time_ns / period)
                .saturating_add(1)
                .saturating_mul(period);
            self.send()?;
        }
        self.batch.push(m);
        if self.batch.len() >= BATCH_MESSAGES {
            self.send()?;
        }
        Ok(())
    }

    /// `value` as JSON text; it must be an object.
    fn json<T: Serialize + ?Sized>(&self, slot: usize, value: &T) -> Result<Vec<u8>, RecordError> {
        let topic = || self.slots[slot].topic.clone();
        let data = serde_json::to_vec(value).map_err(|source| RecordError::Serialize {
            topic: topic(),
            source,
        })?;
        if data.first() != Some(&b'{') {
            return Err(RecordError::BadValue {
                topic: topic(),
                reason: "message is not a JSON object".into(),
            });
        }
        Ok(data)
    }

    /// Poses JSON can carry exactly (no NaN or infinity), or `BadValue` on `/tf`.
    fn check_poses(&self, odom: &Pose2, ground_truth: Option<&Pose2>) -> Result<(), RecordError> {
        if geometry::is_finite(odom) && ground_truth.is_none_or(geometry::is_finite) {
            Ok(())
        } else {
            Err(self.non_finite(worker::TF, "a pose"))
        }
    }

    fn non_finite(&self, slot: u16, what: &str) -> RecordError {
        RecordError::BadValue {
            topic: self.slots[usize::from(slot)].topic.clone(),
            reason: format!("{what} is not finite; JSON cannot carry it"),
        }
    }

    /// Record a raw sensor frame on `/cornerbot/frames`.
    pub fn record_frame(
        &mut self,
        log_time_ns: u64,
        frame: &SensorFrame,
    ) -> Result<(), RecordError> {
        self.push(
            log_time_ns,
            Message::Frame {
                t: log_time_ns,
                frame: *frame,
            },
        )
    }

    /// Record a motor command on `/cornerbot/commands`. Wheel values must be finite.
    pub fn record_command(
        &mut self,
        log_time_ns: u64,
        command: &MotorCommand,
    ) -> Result<(), RecordError> {
        if !command.wheels.iter().all(|w| w.is_finite()) {
            return Err(self.non_finite(worker::COMMANDS, "a wheel set-point"));
        }
        self.push(
            log_time_ns,
            Message::Command {
                t: log_time_ns,
                command: *command,
            },
        )
    }

    /// Record a control step: the raw frame on `/cornerbot/frames` and the command sent for it
    /// on `/cornerbot/commands` — [`Self::record_frame`] then [`Self::record_command`], handed
    /// over as one message (half the recording thread's work).
    pub fn record_step(
        &mut self,
        log_time_ns: u64,
        frame: &SensorFrame,
        command: &MotorCommand,
    ) -> Result<(), RecordError> {
        if !command.wheels.iter().all(|w| w.is_finite()) {
            return Err(self.non_finite(worker::COMMANDS, "a wheel set-point"));
        }
        self.push(
            log_time_ns,
            Message::Step {
                t: log_time_ns,
                frame: *frame,
                command: *command,
            },
        )
    }

    /// Record where the robot is: [`Self::record_transforms`], [`Self::record_odometry`] and,
    /// when known, [`Self::record_ground_truth`], in that order, handed over as one message.
    pub fn record_poses(
        &mut self,
        log_time_ns: u64,
        odom: &Pose2,
        ground_truth: Option<&Pose2>,
    ) -> Result<(), RecordError> {
        self.check_poses(odom, ground_truth)?;
        self.push(
            log_time_ns,
            Message::Poses {
                t: log_time_ns,
                odom: *odom,
                truth: ground_truth.copied().unwrap_or_default(),
                has_truth: ground_truth.is_some(),
            },
        )
    }

    /// Record a corner event on `/cornerbot/corners`. Its numbers must be finite.
    pub fn record_corner(
        &mut self,
        log_time_ns: u64,
        event: &CornerEvent,
    ) -> Result<(), RecordError> {
        if ![event.path_length, event.heading_change, event.time]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(self.non_finite(worker::CORNERS, "a corner event field"));
        }
        self.push(
            log_time_ns,
            Message::Corner {
                t: log_time_ns,
                event: *event,
            },
        )
    }

    /// Record a mapper event on `/cornerbot/mapper`. It must serialise to a JSON object; note
    /// that serde_json writes non-finite floats as `null`.
    pub fn record_mapper<T: Serialize + ?Sized>(
        &mut self,
        log_time_ns: u64,
        event: &T,
    ) -> Result<(), RecordError> {
        let data = self.json(usize::from(worker::MAPPER), event)?;
        self.push(
            log_time_ns,
            Message::Json {
                slot: worker::MAPPER,
                t: log_time_ns,
                data,
            },
        )
    }

    /// Write a metadata record `name` after the messages recorded so far: for what is known only
    /// once the run is over (e.g. [`crate::metadata::CORNER_TRUTH_RECORD`]). The records given
    /// at creation ([`RecorderConfig::metadata`]) come before every message; readers take
    /// metadata records wherever they are. A name used twice gives two records.
    pub fn record_metadata(
        &mut self,
        name: &str,
        map: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        if name.is_empty() {
            return Err(RecordError::Config("a metadata record needs a name".into()));
        }
        // Log time 0: a metadata record has no time, and must not schedule a flush.
        self.push(0, Message::Metadata(Box::new((name.to_owned(), map))))
    }

    /// Record `value` on the channel `channel_name`, registering it (with `schema_name` and the
    /// JSON Schema text `schema_json`) on first use. Calling again with the same topic and a
    /// different schema is an error. `value` must serialise to a JSON object. Topics under
    /// `/cornerbot/` go with the project channels (read by a replay), others with the views.
    pub fn record_json<T: Serialize + ?Sized>(
        &mut self,
        channel_name: &str,
        schema_name: &str,
        schema_json: &str,
        log_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        let slot = match self.by_topic.get(channel_name) {
            Some(&slot) => {
                let s = &self.slots[slot];
                if s.schema_name != schema_name || s.schema_json != schema_json {
                    return Err(RecordError::SchemaMismatch {
                        topic: channel_name.to_owned(),
                        registered: s.schema_name.clone(),
                        requested: schema_name.to_owned(),
                    });
                }
                slot
            }
            None => {
                if serde_json::from_str::<serde_json::Value>(schema_json).is_err() {
                    return Err(RecordError::Config(format!(
                        "{channel_name}: schema `{schema_name}` is not JSON"
                    )));
                }
                if self.slots.len() >= usize::from(u16::MAX) {
                    return Err(RecordError::Config(format!(
                        "{channel_name}: too many channels"
                    )));
                }
                self.push(
                    log_time_ns,
                    Message::Define(Box::new(Definition {
                        topic: channel_name.to_owned(),
                        schema_name: schema_name.to_owned(),
                        schema_json: schema_json.to_owned(),
                        lane: lane_of(channel_name),
                    })),
                )?;
                self.add_slot(channel_name, schema_name, schema_json)
            }
        };
        let data = self.json(slot, value)?;
        self.push(
            log_time_ns,
            Message::Json {
                // `slot < u16::MAX`, checked at registration.
                slot: slot as u16,
                t: log_time_ns,
                data,
            },
        )
    }

    /// Record the frame tree on `/tf`: `world → odom` (from `ground_truth` when known, else the
    /// identity) and `odom → base_link` (the odometry pose) every call, plus the fixed
    /// `base_link → sensor` mounts in the first call of each flush period — so every chunk
    /// carries the whole tree (Foxglove can start drawing anywhere) without repeating 5 static
    /// transforms 50 times a second.
    pub fn record_transforms(
        &mut self,
        log_time_ns: u64,
        odom: &Pose2,
        ground_truth: Option<&Pose2>,
    ) -> Result<(), RecordError> {
        self.check_poses(odom, ground_truth)?;
        self.push(
            log_time_ns,
            Message::Transforms {
                t: log_time_ns,
                odom: *odom,
                truth: ground_truth.copied().unwrap_or_default(),
                has_truth: ground_truth.is_some(),
            },
        )
    }

    fn record_pose(
        &mut self,
        slot: u16,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        if !geometry::is_finite(pose) {
            return Err(self.non_finite(slot, "the pose"));
        }
        self.push(
            log_time_ns,
            Message::Pose {
                slot,
                t: log_time_ns,
                pose: *pose,
            },
        )
    }

    /// Record the odometry estimate (pose of `base_link` in `odom`) on `/odom`.
    pub fn record_odometry(&mut self, log_time_ns: u64, pose: &Pose2) -> Result<(), RecordError> {
        self.record_pose(worker::ODOM, log_time_ns, pose)
    }

    /// Record the true pose (of `base_link` in `world`, simulation only) on `/ground_truth`.
    pub fn record_ground_truth(
        &mut self,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        self.record_pose(worker::GROUND_TRUTH, log_time_ns, pose)
    }

    /// Record one single-beam `foxglove.LaserScan` per ranger on `/scan/<name>`, in the
    /// sensor's frame (the range written twice, so that Foxglove draws it). `ranges_m[i]` is
    /// sensor `i`'s range in metres, `None` (or a non-finite value) for no valid reading;
    /// converting ADC counts is the caller's job. Extra entries are an error; missing ones are
    /// recorded as no reading.
    pub fn record_ranges(
        &mut self,
        log_time_ns: u64,
        ranges_m: &[Option<f64>],
    ) -> Result<(), RecordError> {
        self.scans(log_time_ns, ranges_m.len(), |i| {
            ranges_m.get(i).copied().flatten()
        })
    }

    /// [`Self::record_ranges`] from classified raw counts (`RobotSpec::readings(&frame)`):
    /// a valid reading is drawn at its distance, too close / out of range as no reading.
    pub fn record_readings(
        &mut self,
        log_time_ns: u64,
        readings: &[Reading],
    ) -> Result<(), RecordError> {
        self.scans(log_time_ns, readings.len(), |i| {
            readings.get(i).and_then(|r| r.distance())
        })
    }

    /// One scan per sensor, sensor `i`'s range `range(i)`, of `given` ranges.
    fn scans(
        &mut self,
        log_time_ns: u64,
        given: usize,
        range: impl Fn(usize) -> Option<f64>,
    ) -> Result<(), RecordError> {
        if given > self.sensors.len() {
            return Err(RecordError::BadValue {
                topic: topic::SCAN_PREFIX.to_owned(),
                reason: format!(
                    "{given} ranges given, the robot has {} sensors",
                    self.sensors.len()
                ),
            });
        }
        for first in (0..self.sensors.len()).step_by(SCANS_PER_MESSAGE) {
            let count = (self.sensors.len() - first).min(SCANS_PER_MESSAGE);
            let mut ranges = [f64::NAN; SCANS_PER_MESSAGE];
            for (i, r) in ranges.iter_mut().take(count).enumerate() {
                // No reading (or a non-finite one): NaN.
                *r = range(first + i)
                    .filter(|r| r.is_finite())
                    .unwrap_or(f64::NAN);
            }
            self.push(
                log_time_ns,
                Message::Scans {
                    t: log_time_ns,
                    // Fewer than u16::MAX − SCANS sensors (checked at creation).
                    first: first as u16,
                    count: count as u8,
                    ranges,
                },
            )?;
        }
        Ok(())
    }

    /// Record the world's walls (in `world`) on `/scene/walls`; typically once, at the start.
    pub fn record_walls(&mut self, log_time_ns: u64, walls: &[Segment]) -> Result<(), RecordError> {
        let update = scene::walls_update(
            foxglove::Timestamp::from_nanos(log_time_ns),
            frame::WORLD,
            walls,
        );
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_WALLS,
                t: log_time_ns,
                update: Box::new(update),
            },
        )
    }

    /// Record the topological map, its hypotheses and accepted closure on `/scene/map`: what
    /// changed since the last call ([`scene::MapScene`]).
    pub fn record_map(&mut self, log_time_ns: u64, map: &MapView) -> Result<(), RecordError> {
        let update = self
            .map_scene
            .update(foxglove::Timestamp::from_nanos(log_time_ns), map);
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_MAP,
                t: log_time_ns,
                update: Box::new(update),
            },
        )
    }

    /// Record any scene update on `/scene/map`.
    pub fn record_scene(
        &mut self,
        log_time_ns: u64,
        update: &foxglove::SceneUpdate,
    ) -> Result<(), RecordError> {
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_MAP,
                t: log_time_ns,
                update: Box::new(update.clone()),
            },
        )
    }

    /// Record a log line (a behaviour or mapper event) on `/log`.
    pub fn record_log(
        &mut self,
        log_time_ns: u64,
        level: LogLevel,
        name: &str,
        message: &str,
    ) -> Result<(), RecordError> {
        let msg = Log {
            timestamp: foxglove::Timestamp::from_nanos(log_time_ns),
            level,
            message: message.to_owned(),
            name: name.to_owned(),
            file: String::new(),
            line: 0,
        };
        let data = self.json(usize::from(worker::LOG), &msg)?;
        self.push(
            log_time_ns,
            Message::Json {
                slot: worker::LOG,
                t: log_time_ns,
                data,
            },
        )
    }

    /// Finish the current chunks and flush the file now; returns when the writer thread has.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        match &self.link {
            Some(link) if !link.failed.load(Ordering::Acquire) => {}
            _ => return Err(self.stopped()),
        }
        self.batch.push(Message::Flush { ack: true });
        self.send()?;
        if let Some(link) = &self.link {
            link.thread.thread().unpark();
        }
        let acked = self.link.as_ref().is_some_and(|l| l.ack.recv().is_ok());
        if acked {
            Ok(())
        } else {
            Err(self.stopped())
        }
    }

    /// The sensors the recorder was created with.
    pub fn sensors(&self) -> &[SensorMount] {
        &self.sensors
    }

    /// Hand over what is queued, wait for the writer thread to write it, the summary section
    /// (schemas, channels, statistics, chunk and metadata indexes) and the footer, and return
    /// the underlying writer.
    pub fn finish(mut self) -> Result<W, RecordError> {
        if self.failure.is_some() {
            return Err(self.stopped());
        }
        if !self.batch.is_empty() {
            self.send()?;
        }
        let Some(link) = self.link.take() else {
            return Err(self.stopped());
        };
        drop(link.batches);
        link.thread.thread().unpark();
        match link.thread.join() {
            Ok(result) => result,
            Err(panic) => Err(RecordError::WriterPanicked {
                path: self.path.clone(),
                reason: panic_message(&*panic),
            }),
        }
    }
}

/// The text of a panic payload.
fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_owned())
}

impl<W: Write + Send + 'static> Drop for Recorder<W> {
    /// Best effort: hand over what is queued and let the writer thread finish the file, so it
    /// is indexed; errors are ignored (use `finish`).
    fn drop(&mut self) {
        if let Some(link) = self.link.take() {
            if !self.batch.is_empty() {
                let _ = link.batches.send(std::mem::take(&mut self.batch));
            }
            drop(link.batches);
            link.thread.thread().unpark();
            let _ = link.thread.join();
        }
    }
}
