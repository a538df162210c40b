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
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use crate::geometry::SensorMount;
use crate::mcap_writer::Lane;
use crate::metadata::{EXTRA_RECORD, RUN_RECORD};
use crate::scene;
use crate::schema::{self, JsonSchema};
use crate::topic;
use crate::worker::{self, Definition, Message, Start};

mod channels;
mod config;
mod error;

pub use config::{ChunkPolicy, RecorderConfig};
pub use error::RecordError;

/// Messages per batch at most: a batch is also handed over when it holds this many, so memory
/// stays bounded whatever the flush period.
pub const BATCH_MESSAGES: usize = 1024;
/// Batches queued for the writer thread at most before a `record_*` call waits for it: room for
/// the batches (seconds of log time) a fast simulation hands over while the writer thread is
/// busy with the kernel or sleeps between looks.
pub const QUEUED_BATCHES: usize = 64;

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
