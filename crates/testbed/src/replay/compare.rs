//! Comparing a replay with its recording as it goes, on the thorough paths (in memory and
//! streamed): each channel's recorded messages ([`Recorded`]) and the replay's progress through
//! them ([`Expect`]), bit-exact equality of commands and corner events, the [`Comparer`] that
//! stops the run at the first difference, and the [`ReplayReport`] it ends in ([`report_of`]).

use std::path::Path;

use behaviors::Step;
use hal::{CornerEvent, MotorCommand, Pose2, SensorFrame, Truth};
use mapper::{Mapper, MapperEvent};
use runlog::{LogReader, ReadError, Stamped};
use serde_json::Value;

use super::report::{ChannelCount, Divergence, Recovered, ReplayReport};
use super::{to_json, Partial, ReplayLogError};
use crate::robot_run::{ObserverError, RunObserver};

/// A channel's recorded messages, by index in log-time order: all in memory, or read as the
/// replay asks for them (module `streamed`).
pub(super) trait Recorded<T> {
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

/// A channel's recorded JSON messages as their texts, each decoded when it is compared: held
/// decoded, a long run's mapper events took about 12 times their size in the log (0.7 GB for
/// 4 h of a room that never closed its loop).
pub(super) struct JsonTexts(Vec<Stamped<Box<[u8]>>>);

impl JsonTexts {
    /// The mapper events of `log`, each checked to be JSON first (the error of a message that
    /// is not, at its offset, as `LogReader::mapper_events` gives it), so that decoding one
    /// again to compare it cannot fail.
    pub(super) fn mapper_events(log: &LogReader) -> Result<Self, ReplayLogError> {
        for m in log.mapper_events() {
            m.map_err(ReplayLogError::Open)?;
        }
        let texts = log
            .payloads(runlog::topic::MAPPER, None)
            .map_err(ReplayLogError::Open)?;
        Ok(Self(
            texts
                .into_iter()
                .map(|m| Stamped {
                    log_time_ns: m.log_time_ns,
                    offset: m.offset,
                    value: m.value.into(),
                })
                .collect(),
        ))
    }

    /// Leave out the messages from log time `end_ns` on (`super::cut`).
    pub(super) fn cut(&mut self, end_ns: Option<u64>) {
        super::cut(&mut self.0, end_ns);
    }
}

impl Recorded<Value> for JsonTexts {
    fn at(&mut self, i: usize) -> Option<Stamped<Value>> {
        let m = self.0.get(i)?;
        Some(Stamped {
            log_time_ns: m.log_time_ns,
            offset: m.offset,
            // Checked when read (`mapper_events`).
            value: serde_json::from_slice(&m.value).ok()?,
        })
    }

    fn total(&mut self) -> usize {
        self.0.len()
    }
}

/// One channel's recorded messages and the replay's progress through them.
pub(super) struct Expect<T, R = Vec<Stamped<T>>> {
    channel: &'static str,
    recorded: R,
    next: usize,
    _of: std::marker::PhantomData<T>,
}

impl<T, R: Recorded<T>> Expect<T, R> {
    pub(super) fn new(channel: &'static str, recorded: R) -> Self {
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
pub(super) fn same_corner(a: &CornerEvent, b: &CornerEvent) -> bool {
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
pub(super) struct Comparer<C, R> {
    /// The recorded commands as stored: compared as text with the replayed ones (the text is
    /// exact, so equal text is the same command), decoded only when the texts differ.
    pub(super) commands: Expect<C, R>,
    pub(super) corners: Expect<CornerEvent>,
    pub(super) mapper: Expect<Value, JsonTexts>,
    pub(super) divergence: Option<Divergence>,
    /// A recorded command that is not a command: (byte offset, reason).
    pub(super) bad_command: Option<(u64, String)>,
    pub(super) text: Vec<u8>,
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
    /// Commands, corner events and mapper events are compared; the position is not.
    fn needs_position(&self) -> bool {
        false
    }
}

/// The report of a replay of `path` that `comparer` followed, `damage` being where reading
/// stopped, if it did.
pub(super) fn report_of<C: AsRef<[u8]>, R: Recorded<C>>(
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
