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

use runlog::{LogReader, ReadError, Stamped};
use serde::Serialize;
use serde_json::Value;

mod compare;
mod fast;
mod in_memory;
mod reevaluation;
mod report;
mod setup;
mod streamed;

pub use crate::mapper_overrides::{apply_overrides, resolve_key, OverrideError};
pub use reevaluation::{reevaluate, ClosingOutcome, MadeHypothesis, ReevaluationReport};
pub use report::{ChannelCount, Divergence, Recovered, ReplayReport};
pub use setup::{ReplayOptions, ReplaySetup};

use in_memory::in_memory;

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

impl From<OverrideError> for ReplayLogError {
    fn from(e: OverrideError) -> Self {
        ReplayLogError::Override {
            given: e.given,
            reason: e.reason,
        }
    }
}

fn to_json<T: Serialize>(v: &T) -> Value {
    // Serialising plain data to a Value cannot fail (no maps with non-string keys here).
    serde_json::to_value(v).unwrap_or(Value::Null)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics_run::{run_physics_observed, PhysicsRunParams};
    use crate::record::{RecordSetup, RunRecorder};
    use crate::scenario::Scenario;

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
