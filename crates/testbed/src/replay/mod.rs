//! Running the robot's software again on a recorded run.
//!
//! - [`replay_log`]: the behaviours and the mapper run on the log's sensor frames (through the
//!   shared loop, [`crate::robot_run`]), with the recorded behaviour and mapper parameters; the
//!   commands must equal the recorded ones bit for bit, the corner events too, and the mapper
//!   events as JSON values. The first difference is reported: channel, log time, expected, got.
//!   First the fast path (module `fast`): a second thread reads, checks and decodes the project
//!   chunks one by one ([`runlog::ChunkStream`]) while the behaviours run here on what it has
//!   handed over; a replayed command is compared with the recorded one as numbers, bit for bit
//!   (the recorded text is decoded exactly). It only ever reports a replay that matches a
//!   whole, good log; anything else (a difference, damage, a setup problem) is done again the
//!   thorough way below, which reads the log with [`runlog::LogReader`] and reports exactly
//!   what and where. A damaged log is replayed through [`runlog::ReplayRobot`].
//! - [`reevaluate`]: the recorded corner events go to a fresh mapper with other parameters
//!   ([`apply_overrides`], `key=value`), without re-running the behaviours; the new loop-closing
//!   outcome is reported beside the recorded one.
//!
//! Both read only the project channels (`/cornerbot/*`, a fifth of a simulated run's file;
//! [`reevaluate`] only the chunks holding corner or mapper messages, a few per cent of those),
//! through the summary's chunk index ([`runlog::LogReader::open_channels`]): damage in the
//! chunks a replay does not read (the Foxglove views; for [`reevaluate`], the frames between
//! corners) is not seen (`cornerbot inspect` reads and checks
//! everything). A damaged (truncated, corrupt) log is read as far as it is whole, as
//! [`runlog::LogReader::open_partial`] reads it, but without holding the file: [`reevaluate`]
//! keeps only its corner and mapper messages, [`replay_log`] reads its frames and commands again
//! a chunk at a time as the replay goes (module `streamed`). The readable part is replayed and
//! the result comes back inside [`ReplayLogError::Damaged`], which names the byte offset of the
//! damage.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::mpsc;

use behaviors::{BehaviorParams, Step};
use hal::{CornerEvent, MotorCommand, Pose2, RobotSpec, SensorFrame, Truth};
use mapper::{Mapper, MapperEvent, MapperParams};
use runlog::{LogReader, ReadError, ReplayError, ReplayRobot, RunMetadata, Stamped};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::corner_truth::CornerTruth;
use crate::outcome::Outcome;
use crate::record::{extra, MAPPER_START_SCHEMA, MAPPER_START_TOPIC};
use crate::robot_run::{
    run_robot, MapperStart, ObserverError, RobotRunParams, RunError, RunObserver, StartVertex,
};
use crate::trace::BeliefCurves;

/// Why a log could not be replayed (completely).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayLogError {
    /// The file could not be read, or is not a run log at all.
    #[error(transparent)]
    Open(ReadError),
    /// The log lacks something a replay needs, or it is malformed.
    #[error("{}: {}{reason}", hal::source::shown(path), offset.map(|o| format!("byte {o}: ")).unwrap_or_default())]
    Setup {
        /// The log file.
        path: PathBuf,
        /// Byte offset of the record at fault, if known.
        offset: Option<u64>,
        /// What is missing or wrong.
        reason: String,
    },
    /// A mapper override (`key=value`) is not valid.
    #[error("--mapper {given}: {reason}")]
    Override {
        /// The override as given.
        given: String,
        /// What is wrong.
        reason: String,
    },
    /// The replay itself failed (bad parameters).
    #[error("{}: replay: {reason}", hal::source::shown(path))]
    Run {
        /// The log file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The log is damaged: everything before the damage was used, with this result.
    #[error("{error}; the readable part was used: {partial}")]
    Damaged {
        /// Where and how the log is damaged (names the byte offset).
        error: ReadError,
        /// What the readable part gave.
        partial: Partial,
    },
}

impl ReplayLogError {
    /// The byte offset the error is about, if any.
    pub fn offset(&self) -> Option<u64> {
        match self {
            ReplayLogError::Open(e) | ReplayLogError::Damaged { error: e, .. } => e.offset(),
            ReplayLogError::Setup { offset, .. } => *offset,
            _ => None,
        }
    }
}

/// The result on the readable part of a damaged log.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Partial {
    /// Of [`replay_log`].
    Replay(Box<ReplayReport>),
    /// Of [`reevaluate`].
    Reevaluation(Box<ReevaluationReport>),
}

impl fmt::Display for Partial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Partial::Replay(r) => r.fmt(f),
            Partial::Reevaluation(r) => r.fmt(f),
        }
    }
}

/// What a replay needs from a log besides its frames: how the run was set up.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplaySetup {
    /// The run's metadata.
    pub metadata: RunMetadata,
    /// The robot description (from the metadata's `robot` text).
    pub robot: RobotSpec,
    /// The behaviour parameters used (metadata `cornerbot.extra` key `behavior`).
    pub behavior: BehaviorParams,
    /// How the mapper was started (`None`: the run reached no corner).
    pub mapper: Option<Stamped<MapperStart>>,
}

impl ReplaySetup {
    /// Read the setup from `log`.
    pub fn from_log(log: &LogReader) -> Result<Self, ReplayLogError> {
        let mapper = log
            .json::<MapperStart>(MAPPER_START_TOPIC, Some(MAPPER_START_SCHEMA))
            .next();
        Self::from_parts(log.path(), log.metadata(), log.run_metadata(), mapper)
    }

    /// The setup from the log's metadata records, its run metadata (as read from them), and the
    /// first message on the mapper start channel (`None`: there is none).
    fn from_parts(
        path: &Path,
        records: &[runlog::MetadataRecord],
        metadata: Result<RunMetadata, ReadError>,
        mapper: Option<Result<Stamped<MapperStart>, ReadError>>,
    ) -> Result<Self, ReplayLogError> {
        let path = path.to_owned();
        let run_offset = records
            .iter()
            .find(|m| m.name == runlog::metadata::RUN_RECORD)
            .map(|m| m.offset);
        let extra_offset = records
            .iter()
            .find(|m| m.name == runlog::metadata::EXTRA_RECORD)
            .map(|m| m.offset);
        // A `ReadError` names the file and the offset itself.
        let metadata = metadata.map_err(ReplayLogError::Open)?;
        if metadata.robot.trim().is_empty() {
            return Err(ReplayLogError::Setup {
                path,
                offset: run_offset,
                reason: "the log records no robot description (its metadata `robot` is empty); \
                         a recording made with `record::RecordSetup` (`for_robot_spec` for a \
                         description made in code) has it"
                    .into(),
            });
        }
        let robot = RobotSpec::from_ron_str(&metadata.robot, "metadata `robot`").map_err(|e| {
            ReplayLogError::Setup {
                path: path.clone(),
                offset: run_offset,
                reason: format!("the recorded robot description does not load: {e}"),
            }
        })?;
        let behavior = match metadata.extra.get(extra::BEHAVIOR) {
            Some(text) => recorded_behavior(text).map_err(|e| ReplayLogError::Setup {
                path: path.clone(),
                offset: extra_offset,
                reason: format!(
                    "metadata `cornerbot.extra` key `{}` is not behaviour parameters: {e}",
                    extra::BEHAVIOR
                ),
            })?,
            None => {
                return Err(ReplayLogError::Setup {
                    path,
                    offset: extra_offset,
                    reason: format!(
                        "metadata `cornerbot.extra` has no key `{}` (the behaviour parameters \
                         of the run); was it written by `testbed::record`?",
                        extra::BEHAVIOR
                    ),
                })
            }
        };
        let mapper = match mapper {
            None => None,
            Some(Ok(s)) => Some(s),
            Some(Err(e)) => return Err(ReplayLogError::Open(e)),
        };
        Ok(Self {
            metadata,
            robot,
            behavior,
            mapper,
        })
    }
}

/// Changes to a replay (to see whether a change of the software changes the run).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayOptions {
    /// Behaviour parameters instead of the recorded ones.
    pub behavior: Option<BehaviorParams>,
    /// Mapper parameters instead of the recorded ones.
    pub mapper: Option<MapperParams>,
}

/// The first difference between a replay and its recording.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Divergence {
    /// The channel: `/cornerbot/commands`, `/cornerbot/corners` or `/cornerbot/mapper`.
    pub channel: String,
    /// Index of the message on its channel (0 = first).
    pub index: usize,
    /// Log time of the differing message, nanoseconds (the recorded one's if there is one).
    pub log_time_ns: u64,
    /// The recorded message (`None`: the recording has no more).
    pub expected: Option<Value>,
    /// The replayed message (`None`: the replay produced no more).
    pub got: Option<Value>,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |v: &Option<Value>| v.as_ref().map_or("(nothing)".to_owned(), Value::to_string);
        write!(
            f,
            "{} message {} at t = {:.3} s: expected {}, got {}",
            self.channel,
            self.index,
            self.log_time_ns as f64 * 1e-9,
            show(&self.expected),
            show(&self.got)
        )
    }
}

/// Messages compared on one channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ChannelCount {
    /// Recorded messages (in the part replayed).
    pub recorded: usize,
    /// Messages the replay produced.
    pub replayed: usize,
}

/// The result of [`replay_log`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReplayReport {
    /// The log file.
    pub log: PathBuf,
    /// Frames in the log (the readable part).
    pub frames_recorded: usize,
    /// Frames replayed (fewer when the replay stopped at a divergence).
    pub frames_replayed: u64,
    /// Log time replayed, seconds.
    pub time_s: f64,
    /// Commands.
    pub commands: ChannelCount,
    /// Corner events.
    pub corners: ChannelCount,
    /// Mapper events.
    pub mapper_events: ChannelCount,
    /// The first difference; `None`: the replay reproduced the recording.
    pub divergence: Option<Divergence>,
    /// Of a log rebuilt by `cornerbot recover`: what its recovery record says of the original.
    /// The recording ends where the original was cut, not where the run ended.
    pub recovered: Option<Recovered>,
}

/// What a log rebuilt by `cornerbot recover` says of its original (its
/// [`runlog::recover::RECOVERY_RECORD`] metadata record).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Recovered {
    /// Bytes of the original after its last readable record.
    pub bytes_lost: Option<u64>,
    /// Where and why the original was damaged (`none`: it was not).
    pub damage: String,
}

impl Recovered {
    /// From a log's metadata records; `None` if it was not written by `recover`.
    fn from_records(records: &[runlog::MetadataRecord]) -> Option<Self> {
        let r = records
            .iter()
            .find(|m| m.name == runlog::recover::RECOVERY_RECORD)?;
        Some(Self {
            bytes_lost: r.entries.get("bytes_lost").and_then(|b| b.parse().ok()),
            damage: r
                .entries
                .get("damage")
                .cloned()
                .unwrap_or_else(|| "not recorded".to_owned()),
        })
    }
}

impl ReplayReport {
    /// Whether the replay reproduced the recording exactly.
    pub fn matches(&self) -> bool {
        self.divergence.is_none()
    }
}

impl fmt::Display for ReplayReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} frames of {} replayed ({:.1} s); commands {}/{}, corners {}/{}, mapper events {}/{} (replayed/recorded): ",
            self.frames_replayed,
            self.frames_recorded,
            self.time_s,
            self.commands.replayed,
            self.commands.recorded,
            self.corners.replayed,
            self.corners.recorded,
            self.mapper_events.replayed,
            self.mapper_events.recorded,
        )?;
        match &self.divergence {
            None => f.write_str("identical")?,
            Some(d) => write!(f, "first difference: {d}")?,
        }
        match &self.recovered {
            Some(r) if r.damage == "none" => {
                f.write_str("; a log rebuilt by `cornerbot recover` from an undamaged one")?
            }
            Some(r) => {
                if self.divergence.is_none() {
                    write!(
                        f,
                        "; a log rebuilt by `cornerbot recover`: the recording ends at {:.1} s, \
                         where the original was cut",
                        self.time_s
                    )?;
                } else {
                    // `recover` keeps the whole chunks after a damaged one: a stretch is missing.
                    f.write_str(
                        "; a log rebuilt by `cornerbot recover`: the difference may be where a \
                         damaged stretch of the original was left out",
                    )?;
                }
                write!(f, " (damage: {}", r.damage)?;
                if let Some(lost) = r.bytes_lost {
                    write!(f, "; {lost} bytes lost")?;
                }
                f.write_str(")")?;
            }
            None => {}
        }
        Ok(())
    }
}

/// A channel's recorded messages, by index in log-time order: all in memory, or read as the
/// replay asks for them (module `streamed`).
trait Recorded<T> {
    /// Message `i` (a copy), if there is one.
    fn at(&mut self, i: usize) -> Option<Stamped<T>>;
    /// How many there are.
    fn total(&mut self) -> usize;
}

impl<T: Clone> Recorded<T> for Vec<Stamped<T>> {
    fn at(&mut self, i: usize) -> Option<Stamped<T>> {
        self.get(i).cloned()
    }

    fn total(&mut self) -> usize {
        self.len()
    }
}

/// One channel's recorded messages and the replay's progress through them.
struct Expect<T, R = Vec<Stamped<T>>> {
    channel: &'static str,
    recorded: R,
    next: usize,
    _of: std::marker::PhantomData<T>,
}

impl<T, R: Recorded<T>> Expect<T, R> {
    fn new(channel: &'static str, recorded: R) -> Self {
        Self {
            channel,
            recorded,
            next: 0,
            _of: std::marker::PhantomData,
        }
    }

    /// Compare the next replayed message; a divergence if it differs or is one too many.
    fn check(
        &mut self,
        t_ns: u64,
        got: &T,
        same: impl Fn(&T, &T) -> bool,
        json: impl Fn(&T) -> Value,
    ) -> Option<Divergence> {
        let same = self
            .recorded
            .at(self.next)
            .is_some_and(|r| same(&r.value, got));
        self.judged(t_ns, got, same, &json, &json)
    }

    /// Take the next replayed message `got`, which is (`same`) or is not the recorded one: a
    /// divergence if it is not, or is one too many.
    fn judged<G>(
        &mut self,
        t_ns: u64,
        got: &G,
        same: bool,
        expected_json: impl Fn(&T) -> Value,
        got_json: impl Fn(&G) -> Value,
    ) -> Option<Divergence> {
        let index = self.next;
        self.next += 1;
        match self.recorded.at(index) {
            Some(_) if same => None,
            r => Some(Divergence {
                channel: self.channel.to_owned(),
                index,
                log_time_ns: r.as_ref().map_or(t_ns, |r| r.log_time_ns),
                expected: r.map(|r| expected_json(&r.value)),
                got: Some(got_json(got)),
            }),
        }
    }

    /// After the replay: a recorded message the replay did not produce.
    fn missing(&mut self, json: impl Fn(&T) -> Value) -> Option<Divergence> {
        self.recorded.at(self.next).map(|r| Divergence {
            channel: self.channel.to_owned(),
            index: self.next,
            log_time_ns: r.log_time_ns,
            expected: Some(json(&r.value)),
            got: None,
        })
    }

    fn count(&mut self) -> ChannelCount {
        ChannelCount {
            recorded: self.recorded.total(),
            replayed: self.next,
        }
    }
}

fn to_json<T: Serialize>(v: &T) -> Value {
    // Serialising plain data to a Value cannot fail (no maps with non-string keys here).
    serde_json::to_value(v).unwrap_or(Value::Null)
}

/// A replayed command as a value, for a report: parsed from the text the recorder writes, so its
/// f32 wheels print as the recorded ones do (`0.59902066`, not the f64 widening
/// `0.5990206599235535`, which would look like a difference where there is none).
fn command_json(c: &MotorCommand) -> Value {
    let mut text = Vec::new();
    runlog::motor_command_json(&mut text, c);
    serde_json::from_slice(&text).unwrap_or_else(|_| to_json(c))
}

/// Bit-exact equality of commands (`-0.0 ≠ 0.0`).
fn same_command(a: &MotorCommand, b: &MotorCommand) -> bool {
    a.seq == b.seq
        && a.wheels
            .iter()
            .zip(&b.wheels)
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Bit-exact equality of corner events.
fn same_corner(a: &CornerEvent, b: &CornerEvent) -> bool {
    a.kind == b.kind
        && a.path_length.to_bits() == b.path_length.to_bits()
        && a.heading_change.to_bits() == b.heading_change.to_bits()
        && a.time.to_bits() == b.time.to_bits()
}

/// A recorded command's JSON text as a value, for a report (its text if it is not JSON).
fn command_text_json<C: AsRef<[u8]>>(text: &C) -> Value {
    let text = text.as_ref();
    serde_json::from_slice(text)
        .unwrap_or_else(|_| Value::String(String::from_utf8_lossy(text).into_owned()))
}

/// Compares the replay with the recording as it goes; stops the run at the first difference.
struct Comparer<C, R> {
    /// The recorded commands as stored: compared as text with the replayed ones (the text is
    /// exact, so equal text is the same command), decoded only when the texts differ.
    commands: Expect<C, R>,
    corners: Expect<CornerEvent>,
    mapper: Expect<Value>,
    divergence: Option<Divergence>,
    /// A recorded command that is not a command: (byte offset, reason).
    bad_command: Option<(u64, String)>,
    text: Vec<u8>,
}

impl<C, R> Comparer<C, R> {
    /// Whether `recorded` (JSON text) is `got`, bit for bit.
    fn same_command(&mut self, recorded: &[u8], offset: u64, got: &MotorCommand) -> bool {
        self.text.clear();
        runlog::motor_command_json(&mut self.text, got);
        if self.text[..] == *recorded {
            return true;
        }
        // Not the text this recorder writes for `got`: it may still be the same command
        // written otherwise (another writer), or not a command at all.
        match serde_json::from_slice::<MotorCommand>(recorded) {
            Ok(r) => same_command(&r, got),
            Err(e) => {
                self.bad_command = Some((offset, format!("not a motor command: {e}")));
                false
            }
        }
    }
}

impl<C: AsRef<[u8]>, R: Recorded<C>> RunObserver for Comparer<C, R> {
    fn frame(
        &mut self,
        t_ns: u64,
        _frame: &SensorFrame,
        step: &Step,
        _odometry: &Pose2,
        _truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        if self.divergence.is_none() {
            let recorded = self
                .commands
                .recorded
                .at(self.commands.next)
                .map(|r| (r.value, r.offset));
            let same = recorded.is_some_and(|(text, offset)| {
                self.same_command(text.as_ref(), offset, &step.command)
            });
            self.divergence =
                self.commands
                    .judged(t_ns, &step.command, same, command_text_json, command_json);
        }
        Ok(())
    }

    fn corner(&mut self, t_ns: u64, event: &CornerEvent) -> Result<(), ObserverError> {
        if self.divergence.is_none() {
            self.divergence = self.corners.check(t_ns, event, same_corner, to_json);
        }
        Ok(())
    }

    fn mapper(
        &mut self,
        t_ns: u64,
        _mapper: &Mapper,
        events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        for e in events {
            if self.divergence.is_some() {
                break;
            }
            let got = to_json(e);
            self.divergence = self.mapper.check(t_ns, &got, |a, b| a == b, Clone::clone);
        }
        Ok(())
    }

    fn should_stop(&mut self) -> bool {
        self.divergence.is_some()
    }
}

/// Decode a channel of `log`; a decoding error names the message's offset.
fn collect<T>(
    it: impl Iterator<Item = Result<Stamped<T>, ReadError>>,
) -> Result<Vec<Stamped<T>>, ReplayLogError> {
    it.collect::<Result<Vec<_>, _>>()
        .map_err(ReplayLogError::Open)
}

/// Open `path` for a replay: only the project channels (`/cornerbot/*`), read through the
/// summary's chunk index when the file is whole ([`LogReader::open_channels`]); a damaged file
/// is read whole, keeping what is readable. `Err` only when nothing is.
fn open(path: &Path) -> Result<(LogReader, Option<ReadError>), ReplayLogError> {
    let partial = LogReader::open_channels(path, |topic| topic.starts_with("/cornerbot/"))
        .map_err(ReplayLogError::Open)?;
    Ok((partial.log, partial.error))
}

/// The setup of `log`. When it is missing from a damaged log, the damage is the error: the
/// run's description lies beyond it (a cut-short file), and "not in the file" would mislead.
fn setup_of(
    log: &LogReader,
    damage: Option<ReadError>,
) -> Result<(ReplaySetup, Option<ReadError>), ReplayLogError> {
    match (ReplaySetup::from_log(log), damage) {
        (Ok(setup), damage) => Ok((setup, damage)),
        (Err(_), Some(damage)) => Err(ReplayLogError::Open(damage)),
        (Err(e), None) => Err(e),
    }
}

/// Of a damaged log, keep the messages before the last frame's log time: the messages of the
/// last frame (and of whatever followed it) may be cut.
fn cut<T>(v: &mut Vec<Stamped<T>>, end_ns: Option<u64>) {
    if let Some(end) = end_ns {
        v.retain(|m| m.log_time_ns < end);
    }
}

/// Replay the log at `path` (see the [module docs](self)).
///
/// `Ok` whether or not the replay matches (see [`ReplayReport::divergence`]); `Err` when the log
/// cannot be replayed, or is damaged ([`ReplayLogError::Damaged`], with the report of the
/// readable part).
pub fn replay_log(path: &Path, options: &ReplayOptions) -> Result<ReplayReport, ReplayLogError> {
    match fast::replay(path, options) {
        Some(report) => Ok(report),
        None => thorough(path, options),
    }
}

/// [`replay_log`] reading the whole log first with [`LogReader`]: any log, any outcome. A log
/// that cannot be read through its summary (cut short, damaged at its end or in a project
/// chunk) is read as it is replayed instead (module `streamed`), with the same outcome.
fn thorough(path: &Path, options: &ReplayOptions) -> Result<ReplayReport, ReplayLogError> {
    if !runlog::ChunkStream::readable(path, |topic| topic.starts_with("/cornerbot/")) {
        if let Some(result) = streamed::thorough(path, options) {
            return result;
        }
    }
    in_memory(path, options)
}

/// [`replay_log`] without its fast path, and with the project channels held in memory
/// ([`LogReader::open_channels`]) whatever the log: what it did before damaged logs were
/// streamed, kept as the reference the streamed path must equal (tests compare them).
pub fn replay_log_in_memory(
    path: &Path,
    options: &ReplayOptions,
) -> Result<ReplayReport, ReplayLogError> {
    in_memory(path, options)
}

/// [`thorough`] with the project channels held in memory ([`LogReader::open_channels`]).
fn in_memory(path: &Path, options: &ReplayOptions) -> Result<ReplayReport, ReplayLogError> {
    let (log, damage) = open(path)?;
    let (setup, damage) = setup_of(&log, damage)?;
    let params = run_params(&setup, options);
    type Texts<'a> = Vec<Stamped<&'a [u8]>>;
    let recorded = |end: Option<u64>| -> Result<Comparer<&[u8], Texts<'_>>, ReplayLogError> {
        let mut commands = log.command_payloads().map_err(ReplayLogError::Open)?;
        let mut corners = collect(log.corners())?;
        let mut mapper_events = collect(log.mapper_events())?;
        cut(&mut commands, end);
        cut(&mut corners, end);
        cut(&mut mapper_events, end);
        Ok(Comparer {
            commands: Expect::new(runlog::topic::COMMANDS, commands),
            corners: Expect::new(runlog::topic::CORNERS, corners),
            mapper: Expect::new(runlog::topic::MAPPER, mapper_events),
            divergence: None,
            bad_command: None,
            text: Vec::new(),
        })
    };
    let run_error = |e: RunError<ReplayError>| ReplayLogError::Run {
        path: path.to_owned(),
        reason: e.to_string(),
    };

    let (frames_recorded, run, comparer) = if damage.is_some() {
        // Of a damaged log, the messages of the last frame (and of whatever followed it) may be
        // cut: replay up to it, unless every message the writer wrote was read (the damage is
        // in the summary or the end magic).
        let mut frames = collect(log.frames())?;
        let end = (!log.is_data_complete())
            .then(|| frames.last().map(|f| f.log_time_ns))
            .flatten();
        cut(&mut frames, end);
        let mut comparer = recorded(end)?;
        let frames_recorded = frames.len();
        let mut robot = ReplayRobot::new(frames, Vec::new());
        let run = run_robot(&mut robot, &setup.robot, &params, &mut comparer).map_err(run_error)?;
        (frames_recorded, run, comparer)
    } else {
        // A whole log: the frames are decoded on another thread while the behaviours run on
        // them here (the machine has a core to spare, and decoding costs about what the
        // behaviours do).
        let frames_recorded = log.messages_on(runlog::topic::FRAMES).count();
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let log = &log;
            let decoder = scope.spawn(move || decode_frames(log, &tx));
            let mut comparer = recorded(None)?;
            let mut robot = FrameStream {
                batches: rx,
                current: Vec::new().into_iter(),
            };
            let run = run_robot(&mut robot, &setup.robot, &params, &mut comparer);
            // A replay that stopped early needs no more frames: the decoder stops too.
            drop(robot);
            // The decoder returns its errors; a panic there is a bug, raised here.
            let frames = decoder
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            frames.map_err(ReplayLogError::Open)?;
            Ok::<_, ReplayLogError>((frames_recorded, run.map_err(run_error)?, comparer))
        })?
    };
    report_of(
        path,
        frames_recorded,
        &run,
        comparer,
        log.metadata(),
        damage,
    )
}

/// The report of a replay of `path` that `comparer` followed, `damage` being where reading
/// stopped, if it did.
fn report_of<C: AsRef<[u8]>, R: Recorded<C>>(
    path: &Path,
    frames_recorded: usize,
    run: &crate::robot_run::RobotRunResult,
    mut comparer: Comparer<C, R>,
    records: &[runlog::MetadataRecord],
    damage: Option<ReadError>,
) -> Result<ReplayReport, ReplayLogError> {
    if let Some((offset, reason)) = comparer.bad_command.take() {
        return Err(ReplayLogError::Setup {
            path: path.to_owned(),
            offset: Some(offset),
            reason: format!("message on {}: {reason}", runlog::topic::COMMANDS),
        });
    }
    let divergence = comparer.divergence.clone().or_else(|| {
        [
            comparer.commands.missing(command_text_json),
            comparer.corners.missing(to_json),
            comparer.mapper.missing(Clone::clone),
        ]
        .into_iter()
        .flatten()
        .min_by_key(|d| d.log_time_ns)
    });
    let report = ReplayReport {
        log: path.to_owned(),
        frames_recorded,
        frames_replayed: run.frames,
        time_s: run.time_s,
        commands: comparer.commands.count(),
        corners: comparer.corners.count(),
        mapper_events: comparer.mapper.count(),
        divergence,
        recovered: Recovered::from_records(records),
    };
    match damage {
        None => Ok(report),
        Some(error) => Err(ReplayLogError::Damaged {
            error,
            partial: Partial::Replay(Box::new(report)),
        }),
    }
}

/// The run parameters of a replay of a run set up as `setup`, changed by `options`.
fn run_params(setup: &ReplaySetup, options: &ReplayOptions) -> RobotRunParams {
    let (start, mapper) = match (&options.mapper, &setup.mapper) {
        (Some(p), s) => (
            s.as_ref()
                .map_or(StartVertex::FirstCorner, |s| s.value.start),
            p.clone(),
        ),
        (None, Some(s)) => (s.value.start, s.value.params.clone()),
        // The run reached no corner; a replay that does would need parameters: the defaults.
        (None, None) => (StartVertex::FirstCorner, MapperParams::default()),
    };
    RobotRunParams {
        behavior: options.behavior.unwrap_or(setup.behavior),
        mapper,
        start,
        extra_corners: None,
        max_time_s: None,
        max_frames: None,
    }
}

/// Frames per batch handed from the decoding thread to the replay.
const FRAME_BATCH: usize = 512;

/// Decode the frames of `log` and send them on in batches; the first decoding error ends it.
/// Stops early when the replay no longer listens.
fn decode_frames(log: &LogReader, tx: &mpsc::Sender<Vec<SensorFrame>>) -> Result<(), ReadError> {
    let mut batch = Vec::with_capacity(FRAME_BATCH);
    for f in log.frames() {
        batch.push(f?.value);
        if batch.len() == FRAME_BATCH {
            let full = std::mem::replace(&mut batch, Vec::with_capacity(FRAME_BATCH));
            if tx.send(full).is_err() {
                return Ok(());
            }
        }
    }
    if !batch.is_empty() {
        let _ = tx.send(batch);
    }
    Ok(())
}

/// A log's frames as they come from the decoding thread, as a `hal::Robot` (commands given to
/// it change nothing, as with [`ReplayRobot`]); the stream ends when the decoder is done.
struct FrameStream {
    batches: mpsc::Receiver<Vec<SensorFrame>>,
    current: std::vec::IntoIter<SensorFrame>,
}

impl hal::ErrorType for FrameStream {
    type Error = ReplayError;
}

impl hal::Robot for FrameStream {
    fn next_frame(&mut self) -> Result<SensorFrame, ReplayError> {
        loop {
            if let Some(f) = self.current.next() {
                return Ok(f);
            }
            match self.batches.recv() {
                Ok(batch) => self.current = batch.into_iter(),
                // The decoder is done (or failed: the caller reads its result).
                Err(_) => return Err(ReplayError::EndOfStream),
            }
        }
    }

    fn apply(&mut self, _command: &MotorCommand) -> Result<(), ReplayError> {
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Re-evaluating loop closing.

/// Behaviour parameters as a log records them. Logs written before the behaviours had
/// `drift_correction`, `drift_extrapolation`, `drift_from_settle` or `arc_split` ran without
/// them, so a record that does not mention one means `false`, not today's default, and those
/// logs still replay as they were recorded.
fn recorded_behavior(text: &str) -> Result<BehaviorParams, serde_json::Error> {
    let mut v: Value = serde_json::from_str(text)?;
    if let Value::Object(fields) = &mut v {
        for added_later in [
            "drift_correction",
            "drift_extrapolation",
            "drift_from_settle",
            "arc_split",
        ] {
            fields.entry(added_later).or_insert(Value::Bool(false));
        }
    }
    serde_json::from_value(v)
}

/// Optional mapper parameters (`group.field`): unset, they are left out of the JSON, which is
/// why [`with_optional`] lists them, so that they can still be set.
const OPTIONAL: [(&str, &str); 1] = [("odometry", "sigma_turn_floor_exterior")];

/// `v` with every unset [`OPTIONAL`] parameter present as `null`.
fn with_optional(mut v: Value) -> Value {
    for (group, field) in OPTIONAL {
        if let Some(Value::Object(g)) = v.get_mut(group) {
            g.entry(field).or_insert(Value::Null);
        }
    }
    v
}

/// Keys [`apply_overrides`] accepts besides dotted field paths of `MapperParams`, with the field
/// they set.
const ALIASES: [(&str, &str); 8] = [
    ("r*", "r_star"),
    ("rstar", "r_star"),
    ("sigma_length", "odometry.sigma_length"),
    ("sigma_turn", "odometry.sigma_turn"),
    ("sigma_length_floor", "odometry.sigma_length_floor"),
    ("sigma_turn_floor", "odometry.sigma_turn_floor"),
    (
        "sigma_turn_floor_exterior",
        "odometry.sigma_turn_floor_exterior",
    ),
    ("nth_lap", "nth_lap.enabled"),
];

/// The mapper parameter an [`apply_overrides`] key names: its dotted field path, with aliases
/// (`r*`, `sigma_length`, …) resolved and surrounding blanks removed. `variant` stays `variant`.
#[must_use]
pub fn resolve_key(key: &str) -> &str {
    let key = key.trim();
    ALIASES
        .iter()
        .find(|(a, _)| *a == key)
        .map_or(key, |(_, k)| k)
}

/// Spellings of enum values accepted besides their serde names.
const VALUE_ALIASES: [(&str, &str); 4] = [
    ("n-minus-1", "n-minus-one"),
    ("n_minus_1", "n-minus-one"),
    ("n_minus_one", "n-minus-one"),
    ("renormalized", "renormalised"),
];

/// Dotted paths of every leaf of a JSON object, for error messages.
fn leaves(v: &Value, prefix: &str, out: &mut Vec<String>) {
    if let Value::Object(m) = v {
        for (k, v) in m {
            let p = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if v.is_object() {
                leaves(v, &p, out);
            } else {
                out.push(p);
            }
        }
    }
}

/// `base` with `overrides` applied, each `key=value`: `key` a field of `MapperParams` (dotted for
/// nested ones: `odometry.sigma_length`, `nth_lap.enabled`; aliases `r*`, `sigma_length`, …),
/// `value` a number, `true`/`false`, or an enum name (`eta=paper|renormalised`,
/// `dof=n|n-minus-1`, `bpa=mass-conserving|printed`), or `variant=NAME` for a named
/// [`Variant`](crate::variant::Variant) (η, dof and b.p.a. reading at once). The result is validated.
pub fn apply_overrides(
    base: &MapperParams,
    overrides: &[String],
) -> Result<MapperParams, ReplayLogError> {
    let mut v = with_optional(to_json(base));
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for given in overrides {
        let bad = |reason: String| ReplayLogError::Override {
            given: given.clone(),
            reason,
        };
        let Some((key, value)) = given.split_once('=') else {
            return Err(bad("expected key=value, e.g. beta=0.999".into()));
        };
        let key = resolve_key(key);
        // A key given twice is a slip (only the last would count): say so rather than guess.
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == key) {
            return Err(bad(format!(
                "`{key}` is already given (`{first}`); give each parameter once"
            )));
        }
        seen.push((key, given));
        let value = value.trim();
        let value = VALUE_ALIASES
            .iter()
            .find(|(a, _)| *a == value)
            .map_or(value, |(_, k)| k);
        if key == "variant" {
            // A named variant sets η, dof and the b.p.a. reading together.
            let variant = crate::variant::Variant::parse(value).map_err(bad)?;
            let current: MapperParams =
                serde_json::from_value(v.clone()).map_err(|e| bad(e.to_string()))?;
            v = to_json(&variant.apply(current));
            continue;
        }
        let mut slot = &mut v;
        for part in key.split('.') {
            match slot.get_mut(part) {
                Some(s) if !part.is_empty() => slot = s,
                _ => {
                    let mut keys = Vec::new();
                    leaves(&with_optional(to_json(base)), "", &mut keys);
                    return Err(bad(format!(
                        "no mapper parameter `{key}`; known: {}",
                        keys.join(", ")
                    )));
                }
            }
        }
        if slot.is_object() {
            return Err(bad(format!(
                "`{key}` is a group of parameters; set one of its fields (`{key}.…`)"
            )));
        }
        *slot = serde_json::from_str(value).unwrap_or_else(|_| Value::String(value.to_owned()));
    }
    let params: MapperParams = serde_json::from_value(v).map_err(|e| ReplayLogError::Override {
        given: overrides.join(" "),
        reason: e.to_string(),
    })?;
    params.validate().map_err(|e| ReplayLogError::Override {
        given: overrides.join(" "),
        reason: e.to_string(),
    })?;
    Ok(params)
}

/// A hypothesis that was made, with its fate as far as the events tell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MadeHypothesis {
    /// Its id (H_k: "v_k = v_0").
    pub hypothesis: u32,
    /// Squared Mahalanobis distance of v_0 at v_k.
    pub mahalanobis2: f64,
    /// m({H_k}) of eq. 6.
    pub initial_support: f64,
    /// Bel({H_k}) after the last corner (0 when no longer live).
    pub final_belief: f64,
}

/// A loop-closing outcome, read from a stream of mapper events.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClosingOutcome {
    /// The accepted vertex v_k (v_k = v_0), if any.
    pub accepted_vertex: Option<u32>,
    /// Bel({H_k}) at acceptance.
    pub belief: Option<f64>,
    /// The vertex at which the decision was taken.
    pub at_vertex: Option<u32>,
    /// Log time of the decision, seconds.
    pub at_time_s: Option<f64>,
    /// Every hypothesis made, in order.
    pub hypotheses: Vec<MadeHypothesis>,
    /// Corner events the mapper observed (v_0's not included).
    pub corners_observed: usize,
}

impl ClosingOutcome {
    fn add(&mut self, t_ns: u64, e: &MapperEvent) {
        match e {
            MapperEvent::HypothesisMade {
                hypothesis,
                mahalanobis2,
                initial_support,
                ..
            } => self.hypotheses.push(MadeHypothesis {
                hypothesis: hypothesis.0,
                mahalanobis2: *mahalanobis2,
                initial_support: *initial_support,
                final_belief: 0.0,
            }),
            MapperEvent::Belief { hypotheses, .. } => {
                for h in &mut self.hypotheses {
                    h.final_belief = hypotheses
                        .iter()
                        .find(|b| b.hypothesis.0 == h.hypothesis)
                        .map_or(0.0, |b| b.bel);
                }
            }
            MapperEvent::Accepted {
                vertex,
                at_vertex,
                belief,
                ..
            } if self.accepted_vertex.is_none() => {
                self.accepted_vertex = Some(vertex.0);
                self.at_vertex = Some(at_vertex.0);
                self.belief = Some(*belief);
                self.at_time_s = Some(t_ns as f64 * 1e-9);
            }
            MapperEvent::Vertex { .. } => self.corners_observed += 1,
            _ => {}
        }
    }
}

impl fmt::Display for ClosingOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.accepted_vertex, self.at_vertex, self.belief) {
            (Some(v), Some(at), Some(b)) => write!(
                f,
                "accepted v{v} = v0 at v{at} (Bel {b:.4}, t = {:.1} s)",
                self.at_time_s.unwrap_or(0.0)
            )?,
            _ => write!(f, "not accepted")?,
        }
        write!(
            f,
            ", {} made over {} corners",
            match self.hypotheses.len() {
                1 => "1 hypothesis".to_owned(),
                n => format!("{n} hypotheses"),
            },
            self.corners_observed
        )
    }
}

/// The result of [`reevaluate`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReevaluationReport {
    /// The log file.
    pub log: PathBuf,
    /// The overrides applied.
    pub overrides: Vec<String>,
    /// Corner events in the log (v_0's included).
    pub corners: usize,
    /// The recorded mapper parameters.
    pub recorded_params: MapperParams,
    /// The parameters of the re-evaluation.
    pub params: MapperParams,
    /// The recorded outcome (from the recorded mapper events).
    pub recorded: ClosingOutcome,
    /// The outcome with `params`.
    pub reevaluated: ClosingOutcome,
    /// Set when the re-evaluation took no decision on a recording that accepted: how many
    /// corners the recording goes on after its own acceptance (a run stops a few corners after
    /// it closes its loop, `extra_corners`). "Not accepted" then means "not within this log": a
    /// later decision cannot be seen, and stricter settings (a higher β) are judged only on a
    /// recording that went on, e.g. one made with `mapper: (beta: 0.9999999)` in its scenario.
    pub recording_ends_after_acceptance: Option<usize>,
    /// The recorded decision scored against the world's true corners (correct, false alarm,
    /// correct never made, undecided), as the run scored it; `None` when the log does not hold
    /// the run's corner matching (metadata record `cornerbot.corner_truth`, written at the end of
    /// a simulated `cornerbot run`; not on a board, nor in a log cut short or older than the
    /// record). See [`crate::corner_truth`].
    pub recorded_outcome: Option<Outcome>,
    /// The re-evaluation's decision scored the same way: whether the settings tried close the
    /// loop correctly or accept a false alarm.
    pub reevaluated_outcome: Option<Outcome>,
    /// Bel({H}) of each hypothesis of the re-evaluation against the measurement (vertex)
    /// number, for its belief chart (`cornerbot replay --svg`); not in the JSON report.
    #[serde(skip)]
    pub belief: BeliefCurves,
}

impl fmt::Display for ReevaluationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} corner events; recorded: {}; with {}: {}",
            self.corners,
            self.recorded,
            if self.overrides.is_empty() {
                "the recorded parameters".to_owned()
            } else {
                self.overrides.join(" ")
            },
            self.reevaluated
        )?;
        if let (Some(recorded), Some(new)) = (self.recorded_outcome, self.reevaluated_outcome) {
            write!(
                f,
                "\nscored against the true corners: recorded {}, re-evaluated {}",
                outcome_words(recorded),
                outcome_words(new)
            )?;
        }
        if let Some(n) = self.recording_ends_after_acceptance {
            write!(
                f,
                "\nnote: the recording ends {n} corner{} after its own acceptance, so a decision \
                 later than that cannot be seen in this log; to judge stricter settings, \
                 re-evaluate a recording that went on (one made with `mapper: (beta: 0.9999999)` \
                 in its scenario)",
                if n == 1 { "" } else { "s" }
            )?;
        }
        Ok(())
    }
}

/// An outcome as the report says it.
fn outcome_words(o: Outcome) -> &'static str {
    match o {
        Outcome::Correct => "correct",
        Outcome::IncorrectAccepted => "INCORRECT (false alarm)",
        Outcome::CorrectNeverMade => "correct hypothesis never made",
        Outcome::Undecided => "undecided",
    }
}

/// Feed the recorded corner events of the log at `path` to a fresh mapper with the recorded
/// parameters changed by `overrides` ([`apply_overrides`]) and report its outcome beside the
/// recorded one. The behaviours are not run again; v_0 is started as recorded.
pub fn reevaluate(path: &Path, overrides: &[String]) -> Result<ReevaluationReport, ReplayLogError> {
    // Only the chunks that hold corner or mapper messages: reading every project chunk held
    // the frames and commands of the whole run in memory (875 MB for a 1.9 GB log, against
    // 46 MB now). A damaged file is walked whole, as `open` walks it, keeping only these
    // channels' messages (728 MB → 2 MB for a 550 MB truncated log).
    let partial = LogReader::open_channels(path, |topic| {
        [
            runlog::topic::CORNERS,
            runlog::topic::MAPPER,
            MAPPER_START_TOPIC,
        ]
        .contains(&topic)
    })
    .map_err(ReplayLogError::Open)?;
    let (log, damage) = (partial.log, partial.error);
    let (setup, damage) = setup_of(&log, damage)?;
    let corners = collect(log.corners())?;
    let recorded_events = collect(log.mapper_events())?;
    let Some(start) = setup.mapper else {
        // As in `setup_of`: of a damaged log, the mapper start may lie beyond the damage, and
        // "the run reached no corner" would mislead.
        if let Some(damage) = damage {
            return Err(ReplayLogError::Open(damage));
        }
        return Err(ReplayLogError::Setup {
            path: path.to_owned(),
            offset: None,
            reason: format!(
                "no mapper start on {MAPPER_START_TOPIC}: the run reached no corner ({} corner events)",
                corners.len()
            ),
        });
    };
    let params = apply_overrides(&start.value.params, overrides)?;
    let truth = corner_truth_of(path, &log)?;

    let mut recorded = ClosingOutcome::default();
    for m in &recorded_events {
        let e: MapperEvent =
            serde_json::from_value(m.value.clone()).map_err(|e| ReplayLogError::Setup {
                path: path.to_owned(),
                offset: Some(m.offset),
                reason: format!(
                    "{} message is not a mapper event: {e}",
                    runlog::topic::MAPPER
                ),
            })?;
        recorded.add(m.log_time_ns, &e);
    }

    let mut mapper =
        Mapper::with_start_kind(params.clone(), start.value.start_kind).map_err(|e| {
            ReplayLogError::Override {
                given: overrides.join(" "),
                reason: e.to_string(),
            }
        })?;
    // Under FirstCorner the first corner event is v_0 itself (robot_run module docs).
    let skip = usize::from(start.value.start == StartVertex::FirstCorner);
    let mut reevaluated = ClosingOutcome::default();
    let mut belief = BeliefCurves::default();
    let mut events = Vec::new();
    // The measurement number of corner k is k, v_0 being corner 0 (as `cornerbot run` numbers
    // its belief chart).
    for (k, c) in corners.iter().enumerate().skip(skip) {
        events.clear();
        mapper.observe(&c.value, &mut events);
        for e in &events {
            reevaluated.add(c.log_time_ns, e);
            belief.add(u32::try_from(k).unwrap_or(u32::MAX), e);
        }
    }
    let report = ReevaluationReport {
        log: path.to_owned(),
        overrides: overrides.to_vec(),
        corners: corners.len(),
        recorded_params: start.value.params,
        params,
        recording_ends_after_acceptance: match (recorded.at_vertex, reevaluated.accepted_vertex) {
            (Some(at), None) => Some(reevaluated.corners_observed.saturating_sub(at as usize)),
            _ => None,
        },
        recorded_outcome: truth.as_ref().map(|t| t.outcome_of(&recorded)),
        reevaluated_outcome: truth.as_ref().map(|t| t.outcome_of(&reevaluated)),
        recorded,
        reevaluated,
        belief,
    };
    match damage {
        None => Ok(report),
        Some(error) => Err(ReplayLogError::Damaged {
            error,
            partial: Partial::Reevaluation(Box::new(report)),
        }),
    }
}

/// The log's corner matching ([`crate::corner_truth`]), if it has one; a record that does not
/// read is an error at its offset.
fn corner_truth_of(path: &Path, log: &LogReader) -> Result<Option<CornerTruth>, ReplayLogError> {
    let Some(record) = log
        .metadata()
        .iter()
        .find(|r| r.name == runlog::metadata::CORNER_TRUTH_RECORD)
    else {
        return Ok(None);
    };
    CornerTruth::from_record(&record.entries)
        .map(Some)
        .map_err(|why| ReplayLogError::Setup {
            path: path.to_owned(),
            offset: Some(record.offset),
            reason: format!(
                "metadata record {}: {why}",
                runlog::metadata::CORNER_TRUTH_RECORD
            ),
        })
}

impl CornerTruth {
    /// The outcome of a decision read from mapper events.
    fn outcome_of(&self, closing: &ClosingOutcome) -> Outcome {
        self.outcome(
            closing.accepted_vertex,
            closing.hypotheses.iter().map(|h| h.hypothesis),
        )
    }
}

// ---------------------------------------------------------------------------------------------
// The fast path of `replay_log`.

/// [`replay_log`] of a whole, good log that the replay reproduces, with the reading on a second
/// thread: it reads, checks and decodes the project chunks one by one
/// ([`runlog::ChunkStream`]) while the behaviours and the mapper run here on what it has
/// handed over, and each replayed command is compared with the recorded one as numbers (bit
/// for bit; the recorded text decodes exactly). Anything else — damage, a setup problem, a
/// message that does not decode, the first difference — gives `None`, and `replay_log` does
/// it all again the thorough way, which then says exactly what and where. A replay that matches
/// is reported the same either way (the same checks pass on the same data).
mod fast {
    use std::cell::RefCell;
    use std::path::Path;
    use std::sync::mpsc;

    use behaviors::Step;
    use hal::{CornerEvent, MotorCommand, Pose2, SensorFrame, Truth};
    use mapper::{Mapper, MapperEvent};
    use runlog::{ChunkStream, ReadError, ReplayError, RunMetadata, Stamped};
    use serde_json::Value;

    use super::{run_params, same_corner, to_json, ChannelCount, ReplayOptions, ReplayReport};
    use super::{ReplaySetup, MAPPER_START_SCHEMA, MAPPER_START_TOPIC};
    use crate::robot_run::{run_robot, MapperStart, ObserverError, RunEnd, RunObserver};

    /// A command: sequence number and the bits of the two wheels.
    type Command = (u32, [u32; 2]);

    fn bits(c: &MotorCommand) -> Command {
        (c.seq, c.wheels.map(f32::to_bits))
    }

    /// What the reading thread hands over, a chunk or more at a time.
    #[derive(Default)]
    struct Batch {
        frames: Vec<SensorFrame>,
        /// The commands' JSON texts, one after the other, and where each ends.
        command_text: Vec<u8>,
        command_ends: Vec<usize>,
        corners: Vec<CornerEvent>,
        mapper: Vec<Value>,
    }

    impl Batch {
        fn clear(&mut self) {
            self.frames.clear();
            self.command_text.clear();
            self.command_ends.clear();
            self.corners.clear();
            self.mapper.clear();
        }
    }

    /// What a channel is to the replay.
    #[derive(Clone, Copy, PartialEq, Eq)]
    enum Kind {
        Other,
        Frame,
        Command,
        Corner,
        Mapper,
        Start,
    }

    /// Channel id → kind.
    struct Kinds(Vec<Kind>);

    impl Kinds {
        fn new(stream: &ChunkStream) -> Option<Self> {
            let mut kinds = Vec::new();
            let topics = [
                (
                    runlog::topic::FRAMES,
                    Some(&*runlog::schema::SENSOR_FRAME.name),
                    Kind::Frame,
                ),
                (
                    runlog::topic::COMMANDS,
                    Some(&runlog::schema::MOTOR_COMMAND.name),
                    Kind::Command,
                ),
                (
                    runlog::topic::CORNERS,
                    Some(&runlog::schema::CORNER_EVENT.name),
                    Kind::Corner,
                ),
                (runlog::topic::MAPPER, None, Kind::Mapper),
                (MAPPER_START_TOPIC, Some(MAPPER_START_SCHEMA), Kind::Start),
            ];
            for (topic, schema, kind) in topics {
                for id in stream.channel_ids(topic, schema)? {
                    let id = usize::from(id);
                    if kinds.len() <= id {
                        kinds.resize(id + 1, Kind::Other);
                    }
                    kinds[id] = kind;
                }
            }
            Some(Self(kinds))
        }

        #[inline]
        fn of(&self, id: u16) -> Kind {
            self.0.get(usize::from(id)).copied().unwrap_or(Kind::Other)
        }

        fn ids(&self, kind: Kind) -> Vec<u16> {
            (0..self.0.len())
                .filter(|&i| self.0[i] == kind)
                .map(|i| i as u16)
                .collect()
        }
    }

    /// The first mapper start message: its text and byte offset.
    type Start = Option<(Vec<u8>, u64)>;

    /// The reading thread: the mapper start first (the replay needs it before the first frame),
    /// then every chunk in order, decoded into batches. `Some(frames)` when everything was read,
    /// checked and decoded and the pass agrees with what was sent first.
    fn read(
        mut stream: ChunkStream,
        kinds: &Kinds,
        start_tx: mpsc::Sender<Start>,
        tx: mpsc::Sender<Batch>,
        recycled: mpsc::Receiver<Batch>,
    ) -> Option<usize> {
        let start_ids = kinds.ids(Kind::Start);
        let mut start = None;
        for i in stream.chunks_with(&start_ids) {
            stream.chunk(i, |m| {
                if start.is_none() && kinds.of(m.channel_id) == Kind::Start {
                    start = Some((m.data.to_vec(), m.offset));
                }
            })?;
            if start.is_some() {
                break;
            }
        }
        let first_start = start.as_ref().map(|s| s.1);
        start_tx.send(start).ok()?;

        let mut frames = 0usize;
        let mut seen_start = None;
        let mut batch = Batch::default();
        // Small batches first, so the replay starts at once; larger ones later, so it seldom
        // waits on the channel.
        let mut target = 32;
        let mut ok = true;
        let mut listening = true;
        for i in 0..stream.chunk_count() {
            stream.chunk(i, |m| {
                let data = m.data;
                match kinds.of(m.channel_id) {
                    Kind::Frame => match runlog::sensor_frame_from_json(data)
                        .or_else(|| serde_json::from_slice(data).ok())
                    {
                        Some(f) => batch.frames.push(f),
                        None => ok = false,
                    },
                    // Decoded by the replay: this thread has more to do.
                    Kind::Command => {
                        batch.command_text.extend_from_slice(data);
                        batch.command_ends.push(batch.command_text.len());
                    }
                    Kind::Corner => match serde_json::from_slice(data) {
                        Ok(c) => batch.corners.push(c),
                        Err(_) => ok = false,
                    },
                    Kind::Mapper => match serde_json::from_slice(data) {
                        Ok(v) => batch.mapper.push(v),
                        Err(_) => ok = false,
                    },
                    Kind::Start => {
                        seen_start.get_or_insert(m.offset);
                    }
                    Kind::Other => {}
                }
            })?;
            if !ok {
                return None;
            }
            if batch.frames.len() >= target {
                target = (2 * target).min(1024);
                frames += batch.frames.len();
                let mut next = recycled.try_recv().unwrap_or_default();
                next.clear();
                // A replay that stopped (at a difference) listens no more; the checks go on.
                listening = listening && tx.send(std::mem::replace(&mut batch, next)).is_ok();
            }
        }
        frames += batch.frames.len();
        if listening {
            let _ = tx.send(batch);
        }
        (seen_start == first_start && stream.finish()).then_some(frames)
    }

    /// The recorded messages as they come from the reading thread, and the replay's progress
    /// through them.
    struct Feed {
        rx: mpsc::Receiver<Batch>,
        recycle: mpsc::Sender<Batch>,
        frames: Vec<SensorFrame>,
        next_frame: usize,
        /// The recorded commands' texts (as in [`Batch`]), from command `command_base` on
        /// (those before it were compared and dropped).
        command_text: Vec<u8>,
        command_ends: Vec<usize>,
        command_base: usize,
        /// Decodes them (most repeat the last one's wheels, which it then does not parse).
        commands: runlog::MotorCommandReader,
        corners: Vec<CornerEvent>,
        mapper: Vec<Value>,
        /// Messages of each kind compared so far.
        compared: [usize; 3],
        /// The replay differs from the recording.
        differs: bool,
    }

    impl Feed {
        /// Take the next batch; `false` when the reader is done.
        fn pull(&mut self) -> bool {
            let Ok(mut b) = self.rx.recv() else {
                return false;
            };
            // What was used is dropped; when that is everything (as usual: the replay waits on
            // the reader), the batch's buffers are taken over, not copied.
            if self.next_frame == self.frames.len() {
                self.frames.clear();
                std::mem::swap(&mut self.frames, &mut b.frames);
            } else {
                self.frames.drain(..self.next_frame);
                self.frames.append(&mut b.frames);
            }
            self.next_frame = 0;
            // Commands before `compared[0]` were compared (the one being compared, if it is
            // not here yet, is in this batch).
            let used = (self.compared[0] - self.command_base).min(self.command_ends.len());
            if used == self.command_ends.len() {
                self.command_base += used;
                self.command_text.clear();
                self.command_ends.clear();
                std::mem::swap(&mut self.command_text, &mut b.command_text);
                std::mem::swap(&mut self.command_ends, &mut b.command_ends);
            } else {
                let at = self.command_text.len();
                self.command_text.append(&mut b.command_text);
                self.command_ends
                    .extend(b.command_ends.iter().map(|e| e + at));
            }
            self.corners.append(&mut b.corners);
            self.mapper.append(&mut b.mapper);
            let _ = self.recycle.send(b);
            true
        }

        /// Whether recorded command `i` (which is there) is `got`, bit for bit (the recorded
        /// text decodes exactly).
        #[inline]
        fn same_command(&mut self, i: usize, got: &MotorCommand) -> bool {
            let i = i - self.command_base;
            let start = i.checked_sub(1).map_or(0, |j| self.command_ends[j]);
            let recorded = &self.command_text[start..self.command_ends[i]];
            self.commands
                .read(recorded)
                .or_else(|| serde_json::from_slice(recorded).ok())
                .is_some_and(|r| bits(&r) == bits(got))
        }

        /// Whether recorded message `i` of `kind` (0 commands, 1 corners, 2 mapper events) is
        /// there, waiting for it if need be.
        fn has(&mut self, kind: usize, i: usize) -> bool {
            loop {
                let n = [
                    self.command_base + self.command_ends.len(),
                    self.corners.len(),
                    self.mapper.len(),
                ][kind];
                if i < n {
                    return true;
                }
                if !self.pull() {
                    return false;
                }
            }
        }
    }

    /// The frames of the feed, as a `hal::Robot` (commands given to it change nothing).
    struct Frames<'a>(&'a RefCell<Feed>);

    impl hal::ErrorType for Frames<'_> {
        type Error = ReplayError;
    }

    impl hal::Robot for Frames<'_> {
        #[inline]
        fn next_frame(&mut self) -> Result<SensorFrame, ReplayError> {
            let mut feed = self.0.borrow_mut();
            loop {
                if let Some(&f) = feed.frames.get(feed.next_frame) {
                    feed.next_frame += 1;
                    return Ok(f);
                }
                if !feed.pull() {
                    return Err(ReplayError::EndOfStream);
                }
            }
        }

        fn apply(&mut self, _command: &MotorCommand) -> Result<(), ReplayError> {
            Ok(())
        }
    }

    /// Compares the replay with the feed; stops the run at the first difference.
    struct Compare<'a>(&'a RefCell<Feed>);

    impl Compare<'_> {
        /// Compare the next message of `kind` with `same`.
        fn next(&self, kind: usize, same: impl FnOnce(&mut Feed, usize) -> bool) {
            let mut feed = self.0.borrow_mut();
            let i = feed.compared[kind];
            feed.compared[kind] += 1;
            if !(feed.has(kind, i) && same(&mut feed, i)) {
                feed.differs = true;
            }
        }
    }

    impl RunObserver for Compare<'_> {
        #[inline]
        fn frame(
            &mut self,
            _t_ns: u64,
            _frame: &SensorFrame,
            step: &Step,
            _odometry: &Pose2,
            _truth: Option<&Truth>,
        ) -> Result<(), ObserverError> {
            self.next(0, |f, i| f.same_command(i, &step.command));
            Ok(())
        }

        fn corner(&mut self, _t_ns: u64, event: &CornerEvent) -> Result<(), ObserverError> {
            self.next(1, |f, i| same_corner(&f.corners[i], event));
            Ok(())
        }

        fn mapper(
            &mut self,
            _t_ns: u64,
            _mapper: &Mapper,
            events: &[MapperEvent],
        ) -> Result<(), ObserverError> {
            for e in events {
                let got = to_json(e);
                self.next(2, |f, i| f.mapper[i] == got);
            }
            Ok(())
        }

        fn should_stop(&mut self) -> bool {
            self.0.borrow().differs
        }
    }

    /// The setup from what the stream read first; `None` on any problem.
    fn setup(path: &Path, records: &[runlog::MetadataRecord], start: Start) -> Option<ReplaySetup> {
        let find = |name: &str| records.iter().find(|m| m.name == name);
        let run = find(runlog::metadata::RUN_RECORD)?;
        let metadata = RunMetadata::from_records(
            &run.entries,
            find(runlog::metadata::EXTRA_RECORD).map(|m| &m.entries),
        )
        .ok()?;
        let mapper = match start {
            None => None,
            Some((text, offset)) => Some(Ok::<_, ReadError>(Stamped {
                // Not used by a replay: only the value is.
                log_time_ns: 0,
                offset,
                value: serde_json::from_slice::<MapperStart>(&text).ok()?,
            })),
        };
        ReplaySetup::from_parts(path, records, Ok(metadata), mapper).ok()
    }

    /// See the [module docs](self).
    pub(super) fn replay(path: &Path, options: &ReplayOptions) -> Option<ReplayReport> {
        let stream = ChunkStream::open(path, |topic| topic.starts_with("/cornerbot/"))?;
        let kinds = Kinds::new(&stream)?;
        let records = stream.metadata().to_vec();
        let (start_tx, start_rx) = mpsc::channel();
        let (tx, rx) = mpsc::channel();
        let (recycle, recycled) = mpsc::channel();
        std::thread::scope(|scope| {
            let kinds = &kinds;
            let reader = std::thread::Builder::new()
                .name("replay-reader".into())
                .spawn_scoped(scope, move || read(stream, kinds, start_tx, tx, recycled));
            // Without a thread, no fast path.
            let reader = reader.ok()?;
            let feed = RefCell::new(Feed {
                rx,
                recycle,
                frames: Vec::new(),
                next_frame: 0,
                command_text: Vec::new(),
                command_ends: Vec::new(),
                command_base: 0,
                commands: runlog::MotorCommandReader::new(),
                corners: Vec::new(),
                mapper: Vec::new(),
                compared: [0; 3],
                differs: false,
            });
            let outcome = (|| {
                let start = start_rx.recv().ok()?;
                let setup = setup(path, &records, start)?;
                let params = run_params(&setup, options);
                let run = run_robot(
                    &mut Frames(&feed),
                    &setup.robot,
                    &params,
                    &mut Compare(&feed),
                )
                .ok()?;
                Some(run)
            })();
            let mut feed = feed.into_inner();
            // Whatever the reader still sends is needed: a recorded message the replay did not
            // produce is a difference.
            while feed.pull() {}
            drop(feed.rx);
            let frames_recorded = reader
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))?;
            let run = outcome?;
            let [commands, corners, mapper_events] = feed.compared;
            let complete = !feed.differs
                && run.end == RunEnd::EndOfStream
                && run.frames as usize == frames_recorded
                && commands == feed.command_base + feed.command_ends.len()
                && corners == feed.corners.len()
                && mapper_events == feed.mapper.len();
            let count = |n| ChannelCount {
                recorded: n,
                replayed: n,
            };
            complete.then(|| ReplayReport {
                log: path.to_owned(),
                frames_recorded,
                frames_replayed: run.frames,
                time_s: run.time_s,
                commands: count(commands),
                corners: count(corners),
                mapper_events: count(mapper_events),
                divergence: None,
                recovered: super::Recovered::from_records(&records),
            })
        })
    }
}

// ---------------------------------------------------------------------------------------------
// The thorough path of a log without a usable summary, read as it is replayed.

/// [`thorough`] of a log that cannot be read through its summary — cut short (a killed run),
/// damaged at its end or in a project chunk, garbage after it — without holding its frames and
/// commands (`open_channels` would walk it whole): the file is mapped and
/// walked once as [`LogReader::open_partial`] walks it ([`runlog::PartialWalk`]), the few corner,
/// mapper and mapper start messages are kept as [`in_memory`] keeps them, the frames are checked
/// and decoded once to find what [`in_memory`] would report before replaying (a bad frame, where
/// the readable part ends), and then the frames and commands are read again one chunk at a time
/// as the replay asks for them. Memory: about a chunk, plus the replay's own state.
///
/// The streamed order is file order, which is log-time order (what [`in_memory`] replays) when
/// each of the two topics has one channel and its log times never decrease; otherwise `None`,
/// and the log is read into memory after all. The outcome is [`in_memory`]'s: the same checks,
/// in the same order, on the same messages.
mod streamed {
    use std::cell::RefCell;
    use std::collections::VecDeque;
    use std::path::Path;

    use hal::{MotorCommand, SensorFrame};
    use runlog::{PartialWalk, RawMessage, ReadError, ReplayError, Stamped};

    use super::{
        collect, cut, report_of, run_params, run_robot, setup_of, Comparer, Expect, Recorded,
        ReplayLogError, ReplayOptions, ReplayReport, MAPPER_START_TOPIC,
    };

    /// The frames and commands of the walk, read a chunk at a time as they are asked for.
    struct Feed<'w> {
        walk: &'w mut PartialWalk,
        /// The next source (chunk) of the walk to read.
        next: usize,
        frame_id: Option<u16>,
        command_id: Option<u16>,
        /// Messages from this log time on are left out (the cut of a damaged log).
        end: Option<u64>,
        frames: VecDeque<SensorFrame>,
        /// Recorded commands from index `base` on (those before were compared).
        commands: VecDeque<Stamped<Vec<u8>>>,
        base: usize,
        /// Commands read so far.
        read: usize,
        /// Off: only count what is read (the replay is over).
        keep: bool,
        /// The file changed since it was walked.
        error: Option<ReadError>,
    }

    impl Feed<'_> {
        /// Read the next chunk; `false` when there is none.
        fn pull(&mut self) -> bool {
            if self.error.is_some() || self.next >= self.walk.source_count() {
                return false;
            }
            let i = self.next;
            self.next += 1;
            let path = self.walk.path().to_owned();
            let (frame_id, command_id, end, keep) =
                (self.frame_id, self.command_id, self.end, self.keep);
            let (frames, commands, read) = (&mut self.frames, &mut self.commands, &mut self.read);
            let mut bad = None;
            let walked = self.walk.source(i, |m: RawMessage<'_>| {
                if end.is_some_and(|e| m.log_time_ns >= e) {
                    return;
                }
                if Some(m.channel_id) == frame_id {
                    if keep {
                        // Decoded once before (`thorough`): it decodes again.
                        match PartialWalk::frame(&path, &m) {
                            Ok(f) => frames.push_back(f.value),
                            Err(e) => {
                                bad.get_or_insert(e);
                            }
                        }
                    }
                } else if Some(m.channel_id) == command_id {
                    *read += 1;
                    if keep {
                        commands.push_back(Stamped {
                            log_time_ns: m.log_time_ns,
                            offset: m.offset,
                            value: m.data.to_vec(),
                        });
                    }
                }
            });
            match walked.err().or(bad) {
                None => true,
                Some(e) => {
                    self.error = Some(e);
                    false
                }
            }
        }
    }

    /// The feed's frames, as a `hal::Robot` (commands given to it change nothing).
    struct Frames<'f, 'w>(&'f RefCell<Feed<'w>>);

    impl hal::ErrorType for Frames<'_, '_> {
        type Error = ReplayError;
    }

    impl hal::Robot for Frames<'_, '_> {
        fn next_frame(&mut self) -> Result<SensorFrame, ReplayError> {
            let mut feed = self.0.borrow_mut();
            loop {
                if let Some(f) = feed.frames.pop_front() {
                    return Ok(f);
                }
                if !feed.pull() {
                    return Err(ReplayError::EndOfStream);
                }
            }
        }

        fn apply(&mut self, _command: &MotorCommand) -> Result<(), ReplayError> {
            Ok(())
        }
    }

    /// The feed's recorded commands. They are asked for in order (each index at least the one
    /// before), so those before the one asked for are dropped.
    struct Commands<'f, 'w>(&'f RefCell<Feed<'w>>);

    impl Recorded<Vec<u8>> for Commands<'_, '_> {
        fn at(&mut self, i: usize) -> Option<Stamped<Vec<u8>>> {
            let mut feed = self.0.borrow_mut();
            while feed.base < i && feed.commands.pop_front().is_some() {
                feed.base += 1;
            }
            loop {
                if let Some(c) = i.checked_sub(feed.base).and_then(|k| feed.commands.get(k)) {
                    return Some(c.clone());
                }
                if !feed.pull() {
                    return None;
                }
                while feed.base < i && feed.commands.pop_front().is_some() {
                    feed.base += 1;
                }
            }
        }

        fn total(&mut self) -> usize {
            let mut feed = self.0.borrow_mut();
            feed.keep = false;
            while feed.pull() {}
            feed.read
        }
    }

    /// See the [module docs](self). `None`: the log must be read into memory instead.
    pub(super) fn thorough(
        path: &Path,
        options: &ReplayOptions,
    ) -> Option<Result<ReplayReport, ReplayLogError>> {
        let mut walk = match PartialWalk::open(path) {
            Ok(walk) => walk,
            Err(e) => return Some(Err(ReplayLogError::Open(e))),
        };
        let frame_ids = walk.channel_ids(runlog::topic::FRAMES);
        let command_ids = walk.channel_ids(runlog::topic::COMMANDS);
        if frame_ids.len() > 1 || command_ids.len() > 1 {
            return None;
        }
        let (frame_id, command_id) = (frame_ids.first().copied(), command_ids.first().copied());
        let frames_checked = walk.checked_channels(
            runlog::topic::FRAMES,
            Some(&runlog::schema::SENSOR_FRAME.name),
        );
        let commands_checked = walk.checked_channels(
            runlog::topic::COMMANDS,
            Some(&runlog::schema::MOTOR_COMMAND.name),
        );

        // The frames: the first that does not decode, how many, and how many at the last log
        // time (a damaged log's cut); both topics in order.
        let mut last = [0u64; 2];
        let mut ordered = true;
        let (mut frames, mut at_last, mut last_frame) = (0usize, 0usize, None);
        let mut bad_frame = None;
        let decode = frames_checked.is_ok();
        for i in 0..walk.source_count() {
            let path = walk.path().to_owned();
            let walked = walk.source(i, |m| {
                let k = if Some(m.channel_id) == frame_id {
                    0
                } else if Some(m.channel_id) == command_id {
                    1
                } else {
                    return;
                };
                ordered &= m.log_time_ns >= last[k];
                last[k] = m.log_time_ns;
                if k == 1 {
                    return;
                }
                frames += 1;
                if last_frame == Some(m.log_time_ns) {
                    at_last += 1;
                } else {
                    (last_frame, at_last) = (Some(m.log_time_ns), 1);
                }
                if decode && bad_frame.is_none() {
                    bad_frame = PartialWalk::frame(&path, &m).err();
                }
            });
            if let Err(e) = walked {
                return Some(Err(ReplayLogError::Open(e)));
            }
        }
        if !ordered {
            return None;
        }
        let frames_error = frames_checked.err().or(bad_frame);

        // The setup, the corner and mapper events: as `in_memory` reads them.
        let partial = walk.reader(|topic| {
            [
                runlog::topic::CORNERS,
                runlog::topic::MAPPER,
                MAPPER_START_TOPIC,
            ]
            .contains(&topic)
        });
        let partial = match partial {
            Ok(p) => p,
            Err(e) => return Some(Err(ReplayLogError::Open(e))),
        };
        let log = partial.log;
        Some((|| {
            let (setup, damage) = setup_of(&log, partial.error)?;
            let params = run_params(&setup, options);
            // `in_memory`'s order of checks: of a damaged log the frames first, of a whole one
            // after the recorded messages.
            let damaged = damage.is_some();
            let mut frames_error = frames_error.map(ReplayLogError::Open);
            if damaged {
                if let Some(e) = frames_error.take() {
                    return Err(e);
                }
            }
            let end = (damaged && !walk.is_data_complete())
                .then_some(last_frame)
                .flatten();
            commands_checked.map_err(ReplayLogError::Open)?;
            let mut corners = collect(log.corners())?;
            let mut mapper_events = collect(log.mapper_events())?;
            if let Some(e) = frames_error {
                return Err(e);
            }
            cut(&mut corners, end);
            cut(&mut mapper_events, end);
            let frames_recorded = if end.is_some() {
                frames - at_last
            } else {
                frames
            };

            let feed = RefCell::new(Feed {
                walk: &mut walk,
                next: 0,
                frame_id,
                command_id,
                end,
                frames: VecDeque::new(),
                commands: VecDeque::new(),
                base: 0,
                read: 0,
                keep: true,
                error: None,
            });
            let mut comparer = Comparer {
                commands: Expect::new(runlog::topic::COMMANDS, Commands(&feed)),
                corners: Expect::new(runlog::topic::CORNERS, corners),
                mapper: Expect::new(runlog::topic::MAPPER, mapper_events),
                divergence: None,
                bad_command: None,
                text: Vec::new(),
            };
            let run =
                run_robot(&mut Frames(&feed), &setup.robot, &params, &mut comparer).map_err(|e| {
                    ReplayLogError::Run {
                        path: path.to_owned(),
                        reason: e.to_string(),
                    }
                });
            let report = run.and_then(|run| {
                report_of(
                    path,
                    frames_recorded,
                    &run,
                    comparer,
                    log.metadata(),
                    damage,
                )
            });
            match feed.into_inner().error {
                Some(changed) => Err(ReplayLogError::Open(changed)),
                None => report,
            }
        })())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics_run::{run_physics_observed, PhysicsRunParams};
    use crate::record::{RecordSetup, RunRecorder};
    use crate::scenario::Scenario;

    #[test]
    fn logs_from_before_drift_correction_replay_without_it() {
        let old = r#"{"side":"Right","speed":0.18}"#;
        let b = super::recorded_behavior(old).unwrap();
        assert!(!b.drift_correction && !b.drift_extrapolation);
        let before_extrapolation = r#"{"drift_correction":true}"#;
        let b = super::recorded_behavior(before_extrapolation).unwrap();
        assert!(b.drift_correction && !b.drift_extrapolation && !b.drift_from_settle);
        let before_settle = r#"{"drift_correction":true,"drift_extrapolation":true}"#;
        let b = super::recorded_behavior(before_settle).unwrap();
        assert!(b.drift_extrapolation && !b.drift_from_settle && !b.arc_split);
        let new = serde_json::to_string(&BehaviorParams::default()).unwrap();
        assert_eq!(
            super::recorded_behavior(&new).unwrap(),
            BehaviorParams::default()
        );
        assert!(super::recorded_behavior("[1]").is_err());
    }

    #[test]
    fn the_fast_path_reports_what_the_thorough_one_does() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/corridor.ron");
        let s = Scenario::load(&path).unwrap();
        let p = PhysicsRunParams {
            max_laps: Some(1),
            ..PhysicsRunParams::default()
        };
        let log =
            std::env::temp_dir().join(format!("cornerbot-fast-replay-{}.mcap", std::process::id()));
        let setup = RecordSetup::for_scenario_file(&path, &s, &p, vec!["test".into()]).unwrap();
        let mut rec = RunRecorder::create(&log, setup).unwrap();
        run_physics_observed(&s, &p, &mut rec).unwrap();
        rec.finish().unwrap();

        let options = ReplayOptions::default();
        let fast = fast::replay(&log, &options).expect("a good log that replays the same");
        assert!(fast.matches() && fast.frames_replayed > 1000, "{fast}");
        assert_eq!(fast, thorough(&log, &options).unwrap());
        // A replay that differs is left to the thorough path (which reports the difference).
        let reader = LogReader::open(&log).unwrap();
        let mut behavior = ReplaySetup::from_log(&reader).unwrap().behavior;
        behavior.speed *= 1.01;
        let options = ReplayOptions {
            behavior: Some(behavior),
            ..ReplayOptions::default()
        };
        assert_eq!(fast::replay(&log, &options), None);
        assert!(!replay_log(&log, &options).unwrap().matches());
        // So is a damaged one: a flipped bit in a project chunk.
        let mut bytes = std::fs::read(&log).unwrap();
        let pattern = b"\"board_time_us\":1";
        let at = bytes
            .windows(pattern.len())
            .position(|w| w == pattern.as_slice())
            .unwrap();
        bytes[at + pattern.len() - 1] ^= 1;
        std::fs::write(&log, &bytes).unwrap();
        assert_eq!(fast::replay(&log, &ReplayOptions::default()), None);
        assert!(replay_log(&log, &ReplayOptions::default()).is_err());
        let _ = std::fs::remove_file(&log);
    }
}
