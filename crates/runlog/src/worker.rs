//! The recorder's writer thread: what the recording thread sends it ([`Message`]: owned, typed,
//! unencoded), and what it does with it — JSON text, MCAP records, chunks, flushing.
//!
//! The recording thread (the simulation or control loop) only copies messages into a batch and
//! hands the batch over a bounded channel; encoding and I/O happen here, on another core. In each
//! chunk sequence (project, views) messages are in the order of the calls; the thread makes no
//! decision of its own that depends on timing, so the file is the same however batches are cut.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError};
use std::sync::Arc;
use std::time::Duration;

use hal::{CornerEvent, MotorCommand, Pose2, SensorFrame};

use crate::encode::{self, Transform};
use crate::foxglove::{self, SceneUpdate, Timestamp};
use crate::geometry::{self, SensorMount};
use crate::mcap_writer::{Lane, McapWriter};
use crate::metadata::FileAttachment;
use crate::recorder::RecordError;
use crate::topic::frame;

/// One thing for the writer thread to do, in call order.
pub(crate) enum Message {
    /// A raw sensor frame on `/cornerbot/frames`.
    Frame { t: u64, frame: SensorFrame },
    /// A motor command on `/cornerbot/commands`.
    Command { t: u64, command: MotorCommand },
    /// A frame and the command sent for it ([`Message::Frame`] then [`Message::Command`]).
    Step {
        t: u64,
        frame: SensorFrame,
        command: MotorCommand,
    },
    /// `/tf` ([`Message::Transforms`]), `/odom` and, with `has_truth`, `/ground_truth`.
    Poses {
        t: u64,
        odom: Pose2,
        truth: Pose2,
        has_truth: bool,
    },
    /// A corner event on `/cornerbot/corners`.
    Corner { t: u64, event: CornerEvent },
    /// The frame tree on `/tf` from the odometry pose and (`has_truth`) the true pose.
    Transforms {
        t: u64,
        odom: Pose2,
        truth: Pose2,
        has_truth: bool,
    },
    /// A `foxglove.PoseInFrame` on channel `slot` (`/odom` or `/ground_truth`).
    Pose { slot: u16, t: u64, pose: Pose2 },
    /// Single-beam scans of sensors `first`, `first + 1`, … (`count` ≤ [`SCANS_PER_MESSAGE`])
    /// on their scan topics; `ranges[i]` is NaN for no reading.
    Scans {
        t: u64,
        first: u16,
        count: u8,
        ranges: [f64; SCANS_PER_MESSAGE],
    },
    /// A message already encoded as JSON (mapper events, log lines, `record_json`).
    Json { slot: u16, t: u64, data: Vec<u8> },
    /// A scene update on channel `slot`.
    Scene {
        slot: u16,
        t: u64,
        update: Box<SceneUpdate>,
    },
    /// Register a channel (its id is the next: slot + 1).
    Define(Box<Definition>),
    /// Finish the open chunks and flush the file; then, with `ack`, say so on the ack channel.
    Flush { ack: bool },
    /// A metadata record (name, map), after the open chunks.
    Metadata(Box<(String, BTreeMap<String, String>)>),
}

// A message is copied once per `record_*` call, from the recording thread's cache to the writer
// thread's: keep it within a cache line.
const _: () = assert!(std::mem::size_of::<Message>() <= 64);

/// A channel to register.
pub(crate) struct Definition {
    pub topic: String,
    pub schema_name: String,
    pub schema_json: String,
    pub lane: Lane,
}

/// What the writer thread writes first, before any message: the header, every channel
/// definition (in one chunk, so a crash at any later point leaves them readable), the metadata
/// records and the attachments.
pub(crate) struct Start<W> {
    pub writer: W,
    pub library: &'static str,
    pub max_chunk_bytes: u64,
    pub compression: crate::compression::Compression,
    pub channels: Vec<Definition>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    pub attachments: Vec<FileAttachment>,
    pub sensors: Vec<SensorMount>,
    pub flush_period_ns: u64,
    pub path: PathBuf,
    /// Sync the file to its device at each flush and at the end ([`crate::ChunkPolicy::sync`]).
    pub sync: Option<DeviceSync>,
}

/// The file a log with [`crate::ChunkPolicy::sync`] syncs, and its path (for its folder).
pub(crate) struct DeviceSync {
    pub file: std::fs::File,
    pub path: PathBuf,
}

impl DeviceSync {
    /// The data written so far, on the device (at each flush).
    fn data(&self) -> std::io::Result<()> {
        self.file.sync_data()
    }

    /// The whole file, then the folder entry that names it (a new file's name is only durable
    /// once its folder is synced too).
    fn all(&self) -> std::io::Result<()> {
        self.file.sync_all()?;
        let folder = match self.path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => std::path::Path::new("."),
        };
        match std::fs::File::open(folder).and_then(|d| d.sync_all()) {
            // Some file systems cannot sync a folder; the file itself is synced.
            Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => Ok(()),
            r => r,
        }
    }
}

impl<W: Write> Start<W> {
    fn write(self) -> std::io::Result<Worker<W>> {
        let mut file = McapWriter::new(
            self.writer,
            self.library,
            self.max_chunk_bytes,
            self.compression,
        )?;
        for c in &self.channels {
            file.add_channel(
                Lane::Project,
                c.lane,
                &c.topic,
                &c.schema_name,
                crate::schema::SCHEMA_ENCODING,
                c.schema_json.as_bytes(),
                crate::schema::MESSAGE_ENCODING,
            )?;
        }
        file.flush()?;
        for (name, map) in &self.metadata {
            file.metadata(name, map)?;
        }
        for a in &self.attachments {
            file.attachment(0, 0, &a.name, &a.media_type, &a.data)?;
        }
        file.flush()?;
        if let Some(s) = &self.sync {
            s.data()?;
        }
        let mut worker = Worker::new(file, self.path, &self.sensors, self.flush_period_ns);
        worker.sync = self.sync;
        Ok(worker)
    }
}

// Channel slots of the fixed registration order (`Recorder::new`); slot = channel id − 1.
pub(crate) const FRAMES: u16 = 0;
pub(crate) const COMMANDS: u16 = 1;
pub(crate) const CORNERS: u16 = 2;
pub(crate) const MAPPER: u16 = 3;
pub(crate) const TF: u16 = 4;
pub(crate) const ODOM: u16 = 5;
pub(crate) const GROUND_TRUTH: u16 = 6;
pub(crate) const SCENE_WALLS: u16 = 7;
pub(crate) const SCENE_MAP: u16 = 8;
pub(crate) const LOG: u16 = 9;
pub(crate) const SCANS: u16 = 10;

/// Scans carried by one [`Message::Scans`] (the paper's robot has five rangers).
pub(crate) const SCANS_PER_MESSAGE: usize = 5;

/// How long the writer thread sleeps between looks at an empty queue, while batches keep coming
/// (the recorder wakes it at once when it finishes or flushes).
const POLL_PERIOD: Duration = Duration::from_micros(200);
/// Looks at an empty queue before the writer thread blocks until woken (≈ 0.1 s).
const POLLS: u32 = 500;

/// The channel id of slot `slot`.
fn id(slot: u16) -> u16 {
    slot + 1
}

/// The writer thread's state.
pub(crate) struct Worker<W: Write> {
    file: McapWriter<W>,
    path: PathBuf,
    flush_period_ns: u64,
    /// JSON string literals of the frame ids.
    world: Vec<u8>,
    odom: Vec<u8>,
    base_link: Vec<u8>,
    sensor_ids: Vec<Vec<u8>>,
    /// The sensor mounts in `base_link`, as Foxglove poses.
    mounts: Vec<foxglove::Pose>,
    /// Flush period (log time / period) whose `/tf` carried the sensor mounts.
    tf_sensors_period: Option<u64>,
    scratch: Vec<u8>,
    sync: Option<DeviceSync>,
}

impl<W: Write> Worker<W> {
    fn new(
        file: McapWriter<W>,
        path: PathBuf,
        sensors: &[SensorMount],
        flush_period_ns: u64,
    ) -> Self {
        Self {
            file,
            path,
            flush_period_ns,
            world: encode::string_literal(frame::WORLD),
            odom: encode::string_literal(frame::ODOM),
            base_link: encode::string_literal(frame::BASE_LINK),
            sensor_ids: sensors
                .iter()
                .map(|s| encode::string_literal(&s.name))
                .collect(),
            mounts: sensors
                .iter()
                .map(|s| geometry::to_foxglove(&s.pose))
                .collect(),
            tf_sensors_period: None,
            scratch: Vec::new(),
            sync: None,
        }
    }

    fn io(&self, source: std::io::Error) -> RecordError {
        RecordError::Io {
            path: self.path.clone(),
            source,
        }
    }

    /// Do `m`. `ack` is told after an acknowledged flush.
    fn handle(&mut self, m: Message, ack: &SyncSender<()>) -> Result<(), RecordError> {
        let r = match m {
            Message::Frame { t, frame } => self
                .file
                .message(id(FRAMES), t, |o| encode::sensor_frame(o, &frame)),
            Message::Command { t, command } => self
                .file
                .message(id(COMMANDS), t, |o| encode::motor_command(o, &command)),
            Message::Step { t, frame, command } => self
                .file
                .message(id(FRAMES), t, |o| encode::sensor_frame(o, &frame))
                .and_then(|()| {
                    self.file
                        .message(id(COMMANDS), t, |o| encode::motor_command(o, &command))
                }),
            Message::Poses {
                t,
                odom,
                truth,
                has_truth,
            } => self
                .transforms(t, &odom, has_truth.then_some(&truth))
                .and_then(|()| self.pose(ODOM, t, &odom))
                .and_then(|()| {
                    if has_truth {
                        self.pose(GROUND_TRUTH, t, &truth)
                    } else {
                        Ok(())
                    }
                }),
            Message::Corner { t, event } => {
                self.scratch.clear();
                serde_json::to_writer(&mut self.scratch, &event).map_err(|source| {
                    RecordError::Serialize {
                        topic: crate::topic::CORNERS.into(),
                        source,
                    }
                })?;
                let data = &self.scratch;
                self.file
                    .message(id(CORNERS), t, |o| o.extend_from_slice(data))
            }
            Message::Transforms {
                t,
                odom,
                truth,
                has_truth,
            } => self.transforms(t, &odom, has_truth.then_some(&truth)),
            Message::Pose { slot, t, pose } => self.pose(slot, t, &pose),
            Message::Scans {
                t,
                first,
                count,
                ranges,
            } => {
                let stamp = Timestamp::from_nanos(t);
                let mut r = Ok(());
                for (i, &range) in ranges.iter().take(usize::from(count)).enumerate() {
                    // `first + i` < the sensor count (the recorder checks), which fits in u16.
                    let sensor = first + i as u16;
                    let frame_id = &self.sensor_ids[usize::from(sensor)];
                    let range = (!range.is_nan()).then_some(range);
                    r = self.file.message(id(SCANS + sensor), t, |o| {
                        encode::single_beam_scan(o, stamp, frame_id, range)
                    });
                    if r.is_err() {
                        break;
                    }
                }
                r
            }
            Message::Json { slot, t, data } => self
                .file
                .message(id(slot), t, |o| o.extend_from_slice(&data)),
            Message::Scene { slot, t, update } => {
                self.scratch.clear();
                serde_json::to_writer(&mut self.scratch, &*update).map_err(|source| {
                    RecordError::Serialize {
                        topic: if slot == SCENE_WALLS {
                            crate::topic::SCENE_WALLS.into()
                        } else {
                            crate::topic::SCENE_MAP.into()
                        },
                        source,
                    }
                })?;
                let data = &self.scratch;
                self.file
                    .message(id(slot), t, |o| o.extend_from_slice(data))
            }
            Message::Define(d) => self
                .file
                .add_channel(
                    d.lane,
                    d.lane,
                    &d.topic,
                    &d.schema_name,
                    crate::schema::SCHEMA_ENCODING,
                    d.schema_json.as_bytes(),
                    crate::schema::MESSAGE_ENCODING,
                )
                .map(drop),
            Message::Metadata(record) => self.file.metadata(&record.0, &record.1),
            Message::Flush { ack: tell } => {
                let r = self.file.flush().and_then(|()| match &self.sync {
                    Some(s) => s.data(),
                    None => Ok(()),
                });
                if tell && r.is_ok() {
                    // The recorder waits for this; if it is gone, nobody needs to know.
                    let _ = ack.send(());
                }
                r
            }
        };
        r.map_err(|e| self.io(e))
    }

    /// A `foxglove.PoseInFrame` on `/odom` (in `odom`) or `/ground_truth` (in `world`).
    fn pose(&mut self, slot: u16, t: u64, pose: &Pose2) -> std::io::Result<()> {
        let frame_id = if slot == GROUND_TRUTH {
            &self.world
        } else {
            &self.odom
        };
        let p = geometry::to_foxglove(pose);
        let stamp = Timestamp::from_nanos(t);
        self.file.message(id(slot), t, |o| {
            encode::pose_in_frame(o, stamp, frame_id, &p)
        })
    }

    /// `/tf`: `world → odom`, `odom → base_link`, and the sensor mounts in the first message of
    /// each flush period.
    fn transforms(&mut self, t: u64, odom: &Pose2, truth: Option<&Pose2>) -> std::io::Result<()> {
        let world_to_odom = match truth {
            // world→base = world→odom ∘ odom→base, so world→odom = truth ∘ odom⁻¹.
            Some(truth) => truth.compose(&geometry::inverse(odom)),
            None => Pose2::default(),
        };
        let period = t / self.flush_period_ns;
        let with_mounts = self.tf_sensors_period != Some(period);
        self.tf_sensors_period = Some(period);
        let moving = [
            Transform {
                parent: &self.world,
                child: &self.odom,
                pose: geometry::to_foxglove(&world_to_odom),
            },
            Transform {
                parent: &self.odom,
                child: &self.base_link,
                pose: geometry::to_foxglove(odom),
            },
        ];
        let mounts: Vec<Transform<'_>> = if with_mounts {
            self.sensor_ids
                .iter()
                .zip(&self.mounts)
                .map(|(child, pose)| Transform {
                    parent: &self.base_link,
                    child,
                    pose: *pose,
                })
                .collect()
        } else {
            Vec::new()
        };
        let stamp = Timestamp::from_nanos(t);
        self.file.message(id(TF), t, |o| {
            encode::frame_transforms(o, stamp, moving.iter().chain(&mounts))
        })
    }
}

/// The writer thread's body: do every batch in order, return emptied batches through `spare`,
/// and finish the file when the recorder closes the channel. On an error, set `failed` and stop
/// (the channel closes with the thread, so the recorder's next send fails instead of blocking).
pub(crate) fn run<W: Write>(
    start: Start<W>,
    batches: Receiver<Vec<Message>>,
    spare: SyncSender<Vec<Message>>,
    ack: SyncSender<()>,
    failed: Arc<AtomicBool>,
) -> Result<W, RecordError> {
    let path = start.path.clone();
    let result = start
        .write()
        .map_err(|source| RecordError::Io { path, source })
        .and_then(|worker| drain(worker, batches, spare, ack));
    if result.is_err() {
        failed.store(true, Ordering::Release);
    }
    result
}

fn drain<W: Write>(
    mut worker: Worker<W>,
    batches: Receiver<Vec<Message>>,
    spare: SyncSender<Vec<Message>>,
    ack: SyncSender<()>,
) -> Result<W, RecordError> {
    let mut idle = 0;
    loop {
        let mut batch = match batches.try_recv() {
            Ok(batch) => batch,
            // Poll while batches keep coming: a recorder handing over a batch to a thread that
            // is not waiting on the channel pays no wake-up (a simulation hands one over every
            // ~50 µs, and a futex wake costs the sender microseconds each time).
            Err(TryRecvError::Empty) if idle < POLLS => {
                idle += 1;
                std::thread::park_timeout(POLL_PERIOD);
                continue;
            }
            // Quiet (a real-time run, or a paused one): wait to be woken.
            Err(TryRecvError::Empty) => match batches.recv() {
                Ok(batch) => batch,
                Err(_) => break,
            },
            Err(TryRecvError::Disconnected) => break,
        };
        idle = 0;
        for m in batch.drain(..) {
            worker.handle(m, &ack)?;
        }
        // The recorder reuses it; when it has enough spares, let it go.
        let _ = spare.try_send(batch);
    }
    let Worker {
        file, path, sync, ..
    } = worker;
    let io = |source| RecordError::Io {
        path: path.clone(),
        source,
    };
    let mut out = file.finish().map_err(io)?;
    if let Some(s) = sync {
        // What the writer still buffers goes to the file first.
        out.flush().map_err(io)?;
        s.all().map_err(io)?;
    }
    Ok(out)
}
