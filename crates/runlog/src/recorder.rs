//! Recording a run to MCAP.
//!
//! A [`Recorder`] registers every channel in a fixed order when it is created, writes the run's
//! metadata and attachments, then takes messages stamped with *log time* — simulated or board
//! time in nanoseconds, given by the caller. Nothing reads a clock, so the same inputs give a
//! byte-identical file.
//!
//! # Faults
//! Messages go into uncompressed chunks that are assembled in memory and written whole. When a
//! message's log time reaches the next [`ChunkPolicy::flush_period_ns`] boundary (every second by
//! default), the current chunk is finished and the file flushed to the operating system, so a
//! process killed with SIGKILL leaves a file whose complete chunks are all readable: at most the
//! last period of log time is lost, and [`crate::recover()`] rebuilds an indexed file from the
//! rest. (Flushing hands the bytes to the kernel; it does not `fsync`, so a power cut may lose
//! more.) [`Recorder::finish`] writes the summary and index. Dropping a recorder without
//! `finish` tries to finish it and ignores errors; call `finish` to see them.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use hal::{CornerEvent, MotorCommand, SensorFrame};
use mcap::records::MessageHeader;
use serde::{Deserialize, Serialize};

use crate::foxglove::{
    self, FrameTransform, FrameTransforms, LaserScan, Log, LogLevel, PoseInFrame,
};
use crate::geometry::{self, Segment, SensorMount};
use crate::metadata::{FileAttachment, RunMetadata, EXTRA_RECORD, RUN_RECORD};
use crate::scene::{self, MapView};
use crate::schema::{self, JsonSchema, MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::topic::{self, frame};
use hal::gp2d12::Reading;
use hal::Pose2;

/// When chunks are finished and the file flushed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChunkPolicy {
    /// Finish the current chunk and flush the file when a message's log time reaches the next
    /// multiple of this period, nanoseconds (> 0). Bounds the log time lost to a crash.
    pub flush_period_ns: u64,
    /// Also finish a chunk once it holds more than this many bytes.
    pub max_chunk_bytes: u64,
}

impl Default for ChunkPolicy {
    fn default() -> Self {
        Self {
            flush_period_ns: 1_000_000_000,
            max_chunk_bytes: 1 << 20,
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
}

/// Why recording failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordError {
    /// The log file could not be created or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log file.
        path: PathBuf,
        /// What the operating system said.
        source: io::Error,
    },
    /// The MCAP writer failed (usually an I/O error underneath).
    #[error("{}: writing MCAP: {source}", path.display())]
    Mcap {
        /// The log file (empty for in-memory writers).
        path: PathBuf,
        /// The writer's error.
        source: mcap::McapError,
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

/// `foxglove.FrameTransforms` over a borrowed slice (the moving part of the tree).
#[derive(Serialize)]
struct TransformsRef<'a> {
    transforms: &'a [FrameTransform],
}

struct Slot {
    topic: String,
    schema_name: String,
    schema_json: String,
    id: u16,
    sequence: u32,
}

// Fixed slot indices of the channels registered first (see `Recorder::new`).
const FRAMES: usize = 0;
const COMMANDS: usize = 1;
const CORNERS: usize = 2;
const MAPPER: usize = 3;
const TF: usize = 4;
const ODOM: usize = 5;
const GROUND_TRUTH: usize = 6;
const SCENE_WALLS: usize = 7;
const SCENE_MAP: usize = 8;
const LOG: usize = 9;
const SCANS: usize = 10;

/// Writes one run to an MCAP file. See the module docs for timing and fault behaviour.
pub struct Recorder<W: Write + Seek = BufWriter<File>> {
    writer: Option<mcap::Writer<W>>,
    path: PathBuf,
    slots: Vec<Slot>,
    by_topic: BTreeMap<String, usize>,
    sensors: Vec<SensorMount>,
    policy: ChunkPolicy,
    next_flush_ns: u64,
    buf: Vec<u8>,
    tf: FrameTransforms,
    /// Flush period (log time / period) in which the sensor transforms were last written.
    tf_sensors_period: Option<u64>,
    scan: LaserScan,
}

impl Recorder<BufWriter<File>> {
    /// Create (truncate) the log file at `path` and start recording.
    pub fn create(path: impl AsRef<Path>, config: RecorderConfig) -> Result<Self, RecordError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::with_path(BufWriter::with_capacity(1 << 16, file), path, config)
    }
}

/// The MCAP header's `library` field: fixed per build, so files stay reproducible.
pub(crate) const LIBRARY: &str = concat!("cornerbot-runlog ", env!("CARGO_PKG_VERSION"));

/// Writer options shared by the recorder and `recover`: uncompressed, CRCs on, chunks assembled
/// in memory (`disable_seeking`) so a chunk reaches the file only when complete.
pub(crate) fn write_options(library: &str, max_chunk_bytes: Option<u64>) -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .library(library)
        .chunk_size(max_chunk_bytes)
        .disable_seeking(true)
}

impl<W: Write + Seek> Recorder<W> {
    /// Start recording into `writer` (e.g. a `Cursor<Vec<u8>>`).
    pub fn new(writer: W, config: RecorderConfig) -> Result<Self, RecordError> {
        Self::with_path(writer, Path::new(""), config)
    }

    fn with_path(writer: W, path: &Path, config: RecorderConfig) -> Result<Self, RecordError> {
        let RecorderConfig {
            metadata,
            attachments,
            sensors,
            mapper_schema,
            chunk_policy,
        } = config;
        if chunk_policy.flush_period_ns == 0 {
            return Err(RecordError::Config("flush_period_ns must be > 0".into()));
        }
        for (i, s) in sensors.iter().enumerate() {
            let ok = !s.name.is_empty()
                && s.name
                    .bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
            if !ok {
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
            if sensors[..i].iter().any(|o| o.name == s.name) {
                return Err(RecordError::Config(format!(
                    "two sensors are named `{}`",
                    s.name
                )));
            }
        }
        let opts = write_options(LIBRARY, Some(chunk_policy.max_chunk_bytes));
        let writer = opts.create(writer).map_err(|source| RecordError::Mcap {
            path: path.to_owned(),
            source,
        })?;
        let mut rec = Recorder {
            writer: Some(writer),
            path: path.to_owned(),
            slots: Vec::new(),
            by_topic: BTreeMap::new(),
            sensors,
            policy: chunk_policy,
            next_flush_ns: chunk_policy.flush_period_ns,
            buf: Vec::with_capacity(4096),
            tf: FrameTransforms::default(),
            tf_sensors_period: None,
            scan: LaserScan::default(),
        };

        // Fixed registration order: the slot constants above depend on it.
        let mapper_schema = mapper_schema.unwrap_or(schema::MAPPER_EVENT);
        let fixed: [(&str, &JsonSchema); SCANS] = [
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
        for (t, s) in fixed {
            rec.register(t, &s.name, &s.json)?;
        }
        let scan_topics: Vec<String> = rec.sensors.iter().map(|s| topic::scan(&s.name)).collect();
        for t in &scan_topics {
            rec.register(t, &schema::LASER_SCAN.name, &schema::LASER_SCAN.json)?;
        }
        // Put the definitions in a chunk of their own, so a crash at any later point leaves
        // them readable.
        rec.mcap(|w| w.flush())?;

        let run = mcap::records::Metadata {
            name: RUN_RECORD.to_owned(),
            metadata: metadata.run_record(),
        };
        let extra = mcap::records::Metadata {
            name: EXTRA_RECORD.to_owned(),
            metadata: metadata.extra.clone(),
        };
        rec.mcap(|w| w.write_metadata(&run))?;
        rec.mcap(|w| w.write_metadata(&extra))?;
        for a in &attachments {
            let attachment = mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: a.name.clone(),
                media_type: a.media_type.clone(),
                data: std::borrow::Cow::Borrowed(&a.data),
            };
            rec.mcap(|w| w.attach(&attachment))?;
        }
        rec.mcap(|w| w.flush())?;

        rec.tf = FrameTransforms {
            transforms: [(frame::WORLD, frame::ODOM), (frame::ODOM, frame::BASE_LINK)]
                .into_iter()
                .chain(
                    rec.sensors
                        .iter()
                        .map(|s| (frame::BASE_LINK, s.name.as_str())),
                )
                .map(|(parent, child)| FrameTransform {
                    parent_frame_id: parent.to_owned(),
                    child_frame_id: child.to_owned(),
                    ..FrameTransform::default()
                })
                .collect(),
        };
        for (t, s) in rec.tf.transforms[2..].iter_mut().zip(&rec.sensors) {
            let p = geometry::to_foxglove(&s.pose);
            t.translation = p.position;
            t.rotation = p.orientation;
        }
        Ok(rec)
    }

    fn mcap<T>(
        &mut self,
        f: impl FnOnce(&mut mcap::Writer<W>) -> mcap::McapResult<T>,
    ) -> Result<T, RecordError> {
        let Some(w) = self.writer.as_mut() else {
            // Unreachable through the public API: `finish` consumes the recorder.
            return Err(RecordError::Config("recorder already finished".into()));
        };
        f(w).map_err(|source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        })
    }

    fn register(
        &mut self,
        topic: &str,
        schema_name: &str,
        json: &str,
    ) -> Result<usize, RecordError> {
        let schema_id =
            self.mcap(|w| w.add_schema(schema_name, SCHEMA_ENCODING, json.as_bytes()))?;
        let id =
            self.mcap(|w| w.add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new()))?;
        self.slots.push(Slot {
            topic: topic.to_owned(),
            schema_name: schema_name.to_owned(),
            schema_json: json.to_owned(),
            id,
            sequence: 0,
        });
        self.by_topic.insert(topic.to_owned(), self.slots.len() - 1);
        Ok(self.slots.len() - 1)
    }

    /// Serialise `value` into the scratch buffer.
    fn encode<T: Serialize + ?Sized>(&mut self, slot: usize, value: &T) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, value).map_err(|source| RecordError::Serialize {
            topic: self.slots[slot].topic.clone(),
            source,
        })?;
        if self.buf.first() != Some(&b'{') {
            return Err(RecordError::BadValue {
                topic: self.slots[slot].topic.clone(),
                reason: "message is not a JSON object".into(),
            });
        }
        Ok(())
    }

    /// Write the scratch buffer as the next message of `slot` at `log_time_ns`.
    fn emit(&mut self, slot: usize, log_time_ns: u64) -> Result<(), RecordError> {
        if log_time_ns >= self.next_flush_ns {
            // Finish the chunk holding the previous period and hand it to the OS.
            self.mcap(|w| w.flush())?;
            let period = self.policy.flush_period_ns;
            self.next_flush_ns = (log_time_ns / period)
                .saturating_add(1)
                .saturating_mul(period);
        }
        let s = &mut self.slots[slot];
        let header = MessageHeader {
            channel_id: s.id,
            sequence: s.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        s.sequence = s.sequence.wrapping_add(1);
        let Some(w) = self.writer.as_mut() else {
            return Err(RecordError::Config("recorder already finished".into()));
        };
        w.write_to_known_channel(&header, &self.buf)
            .map_err(|source| RecordError::Mcap {
                path: self.path.clone(),
                source,
            })
    }

    fn record<T: Serialize + ?Sized>(
        &mut self,
        slot: usize,
        log_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        self.encode(slot, value)?;
        self.emit(slot, log_time_ns)
    }

    fn non_finite(&self, slot: usize, what: &str) -> RecordError {
        RecordError::BadValue {
            topic: self.slots[slot].topic.clone(),
            reason: format!("{what} is not finite; JSON cannot carry it"),
        }
    }

    /// Record a raw sensor frame on `/cornerbot/frames`.
    pub fn record_frame(
        &mut self,
        log_time_ns: u64,
        frame: &SensorFrame,
    ) -> Result<(), RecordError> {
        self.record(FRAMES, log_time_ns, frame)
    }

    /// Record a motor command on `/cornerbot/commands`. Wheel values must be finite.
    pub fn record_command(
        &mut self,
        log_time_ns: u64,
        command: &MotorCommand,
    ) -> Result<(), RecordError> {
        if !command.wheels.iter().all(|w| w.is_finite()) {
            return Err(self.non_finite(COMMANDS, "a wheel set-point"));
        }
        self.record(COMMANDS, log_time_ns, command)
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
            return Err(self.non_finite(CORNERS, "a corner event field"));
        }
        self.record(CORNERS, log_time_ns, event)
    }

    /// Record a mapper event on `/cornerbot/mapper`. It must serialise to a JSON object; note
    /// that serde_json writes non-finite floats as `null`.
    pub fn record_mapper<T: Serialize + ?Sized>(
        &mut self,
        log_time_ns: u64,
        event: &T,
    ) -> Result<(), RecordError> {
        self.record(MAPPER, log_time_ns, event)
    }

    /// Record `value` on the channel `channel_name`, registering it (with `schema_name` and the
    /// JSON Schema text `schema_json`) on first use. Calling again with the same topic and a
    /// different schema is an error. `value` must serialise to a JSON object.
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
                self.register(channel_name, schema_name, schema_json)?
            }
        };
        self.record(slot, log_time_ns, value)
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
        if !geometry::is_finite(odom) || !ground_truth.is_none_or(geometry::is_finite) {
            return Err(self.non_finite(TF, "a pose"));
        }
        let world_to_odom = match ground_truth {
            // world→base = world→odom ∘ odom→base, so world→odom = truth ∘ odom⁻¹.
            Some(truth) => truth.compose(&geometry::inverse(odom)),
            None => Pose2::default(),
        };
        let stamp = foxglove::Timestamp::from_nanos(log_time_ns);
        let mut tf = std::mem::take(&mut self.tf);
        for (t, p) in tf.transforms.iter_mut().zip([world_to_odom, *odom]) {
            let p = geometry::to_foxglove(&p);
            t.translation = p.position;
            t.rotation = p.orientation;
        }
        for t in &mut tf.transforms {
            t.timestamp = stamp;
        }
        let period = log_time_ns / self.policy.flush_period_ns;
        let result = if self.tf_sensors_period == Some(period) {
            let moving = TransformsRef {
                transforms: &tf.transforms[..2],
            };
            self.record(TF, log_time_ns, &moving)
        } else {
            self.tf_sensors_period = Some(period);
            self.record(TF, log_time_ns, &tf)
        };
        self.tf = tf;
        result
    }

    fn record_pose(
        &mut self,
        slot: usize,
        frame_id: &str,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        if !geometry::is_finite(pose) {
            return Err(self.non_finite(slot, "the pose"));
        }
        let msg = PoseInFrame {
            timestamp: foxglove::Timestamp::from_nanos(log_time_ns),
            frame_id: frame_id.to_owned(),
            pose: geometry::to_foxglove(pose),
        };
        self.record(slot, log_time_ns, &msg)
    }

    /// Record the odometry estimate (pose of `base_link` in `odom`) on `/odom`.
    pub fn record_odometry(&mut self, log_time_ns: u64, pose: &Pose2) -> Result<(), RecordError> {
        self.record_pose(ODOM, frame::ODOM, log_time_ns, pose)
    }

    /// Record the true pose (of `base_link` in `world`, simulation only) on `/ground_truth`.
    pub fn record_ground_truth(
        &mut self,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        self.record_pose(GROUND_TRUTH, frame::WORLD, log_time_ns, pose)
    }

    /// Record one single-beam `foxglove.LaserScan` per ranger on `/scan/<name>`, in the
    /// sensor's frame. `ranges_m[i]` is sensor `i`'s range in metres, `None` (or a non-finite
    /// value) for no valid reading; converting ADC counts is the caller's job. Extra entries are
    /// an error; missing ones are recorded as no reading.
    pub fn record_ranges(
        &mut self,
        log_time_ns: u64,
        ranges_m: &[Option<f64>],
    ) -> Result<(), RecordError> {
        if ranges_m.len() > self.sensors.len() {
            return Err(RecordError::BadValue {
                topic: topic::SCAN_PREFIX.to_owned(),
                reason: format!(
                    "{} ranges given, the robot has {} sensors",
                    ranges_m.len(),
                    self.sensors.len()
                ),
            });
        }
        let mut scan = std::mem::take(&mut self.scan);
        scan.timestamp = foxglove::Timestamp::from_nanos(log_time_ns);
        let mut result = Ok(());
        for i in 0..self.sensors.len() {
            scan.frame_id.clear();
            scan.frame_id.push_str(&self.sensors[i].name);
            scan.ranges.clear();
            if let Some(r) = ranges_m.get(i).copied().flatten().filter(|r| r.is_finite()) {
                scan.ranges.push(r);
            }
            result = self.record(SCANS + i, log_time_ns, &scan);
            if result.is_err() {
                break;
            }
        }
        self.scan = scan;
        result
    }

    /// [`Self::record_ranges`] from classified raw counts (`RobotSpec::readings(&frame)`):
    /// a valid reading is drawn at its distance, too close / out of range as no reading.
    pub fn record_readings(
        &mut self,
        log_time_ns: u64,
        readings: &[Reading],
    ) -> Result<(), RecordError> {
        let ranges: Vec<Option<f64>> = readings.iter().map(|r| r.distance()).collect();
        self.record_ranges(log_time_ns, &ranges)
    }

    /// Record the world's walls (in `world`) on `/scene/walls`; typically once, at the start.
    pub fn record_walls(&mut self, log_time_ns: u64, walls: &[Segment]) -> Result<(), RecordError> {
        let update = scene::walls_update(
            foxglove::Timestamp::from_nanos(log_time_ns),
            frame::WORLD,
            walls,
        );
        self.record(SCENE_WALLS, log_time_ns, &update)
    }

    /// Record the topological map, its hypotheses and accepted closure on `/scene/map`.
    pub fn record_map(&mut self, log_time_ns: u64, map: &MapView) -> Result<(), RecordError> {
        let update = scene::map_update(foxglove::Timestamp::from_nanos(log_time_ns), map);
        self.record(SCENE_MAP, log_time_ns, &update)
    }

    /// Record any scene update on `/scene/map`.
    pub fn record_scene(
        &mut self,
        log_time_ns: u64,
        update: &foxglove::SceneUpdate,
    ) -> Result<(), RecordError> {
        self.record(SCENE_MAP, log_time_ns, update)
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
        self.record(LOG, log_time_ns, &msg)
    }

    /// Finish the current chunk and flush the file now.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        self.mcap(|w| w.flush())
    }

    /// The sensors the recorder was created with.
    pub fn sensors(&self) -> &[SensorMount] {
        &self.sensors
    }

    /// Write the summary section (schemas, channels, statistics, chunk and metadata indexes)
    /// and the footer, flush, and return the underlying writer.
    pub fn finish(mut self) -> Result<W, RecordError> {
        let Some(mut w) = self.writer.take() else {
            return Err(RecordError::Config("recorder already finished".into()));
        };
        w.finish().map_err(|source| RecordError::Mcap {
            path: self.path.clone(),
            source,
        })?;
        Ok(w.into_inner())
    }
}

impl<W: Write + Seek> Drop for Recorder<W> {
    /// Best effort: finish the file so it is indexed; errors are ignored (use `finish`).
    fn drop(&mut self) {
        if let Some(mut w) = self.writer.take() {
            let _ = w.finish();
        }
    }
}
