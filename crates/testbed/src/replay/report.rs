//! What [`replay_log`](super::replay_log) reports: the [`ReplayReport`], with the first
//! [`Divergence`] between replay and recording, the messages compared on each channel
//! ([`ChannelCount`]), and what a log rebuilt by `cornerbot recover` says of its original
//! ([`Recovered`]).

use std::fmt;
use std::path::PathBuf;

use serde::Serialize;
use serde_json::Value;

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
///
/// [`replay_log`]: super::replay_log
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
    /// The recording ends with the original's last readable chunk, not perhaps where the run ended.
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
    pub(super) fn from_records(records: &[runlog::MetadataRecord]) -> Option<Self> {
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
                         with the last readable chunk of the original",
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
