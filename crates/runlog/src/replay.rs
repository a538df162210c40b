//! Replay: a recorded run as a `hal::Robot`, so the robot's software runs again on the same data.
//!
//! [`ReplayRobot`] yields the log's sensor frames in order and ends with
//! [`hal::ErrorKind::EndOfStream`]. Motor commands given to it change nothing (the frames are
//! fixed); they are kept so the caller can compare them, bit for bit, with the recorded ones —
//! the test that the software reproduces the run.

use hal::{ErrorKind, ErrorType, MotorCommand, Robot, SensorFrame};
use serde::Serialize;

use crate::reader::{LogReader, ReadError, Stamped};

/// The replay has no more frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// Every recorded frame has been yielded.
    #[error("end of the recorded frames")]
    EndOfStream,
}

impl hal::Error for ReplayError {
    fn kind(&self) -> ErrorKind {
        match self {
            ReplayError::EndOfStream => ErrorKind::EndOfStream,
        }
    }
}

/// The first place where the commands given to a replay differ from the recorded ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CommandDivergence {
    /// Index of the command (0 = first).
    pub index: usize,
    /// The recorded command, `None` if the recording has fewer.
    pub recorded: Option<MotorCommand>,
    /// The command given during replay, `None` if fewer were given.
    pub applied: Option<MotorCommand>,
}

/// A `hal::Robot` that plays back recorded sensor frames.
#[derive(Clone, Debug, Default)]
pub struct ReplayRobot {
    frames: Vec<Stamped<SensorFrame>>,
    next: usize,
    recorded: Vec<MotorCommand>,
    applied: Vec<MotorCommand>,
}

/// Bit-exact equality (`-0.0 ≠ 0.0`, NaN payloads compared as bits).
fn same(a: &MotorCommand, b: &MotorCommand) -> bool {
    a.seq == b.seq
        && a.wheels
            .iter()
            .zip(&b.wheels)
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

impl ReplayRobot {
    /// Replay the frames of `log`, to be compared with its recorded commands.
    pub fn from_log(log: &LogReader) -> Result<Self, ReadError> {
        let frames = log.frames().collect::<Result<Vec<_>, _>>()?;
        let recorded = log
            .commands()
            .map(|c| c.map(|c| c.value))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            frames,
            next: 0,
            recorded,
            applied: Vec::new(),
        })
    }

    /// Replay `frames` (stamped with their log times), to be compared with `recorded` commands.
    pub fn new(frames: Vec<Stamped<SensorFrame>>, recorded: Vec<MotorCommand>) -> Self {
        Self {
            frames,
            next: 0,
            recorded,
            applied: Vec::new(),
        }
    }

    /// Frames not yet yielded.
    pub fn frames_remaining(&self) -> usize {
        self.frames.len() - self.next
    }

    /// Log time of the frame last yielded (nanoseconds), to stamp what the caller records.
    pub fn current_log_time_ns(&self) -> Option<u64> {
        self.next.checked_sub(1).map(|i| self.frames[i].log_time_ns)
    }

    /// The recorded frames.
    pub fn frames(&self) -> &[Stamped<SensorFrame>] {
        &self.frames
    }

    /// The commands recorded in the log.
    pub fn recorded_commands(&self) -> &[MotorCommand] {
        &self.recorded
    }

    /// The commands given to [`Robot::apply`] so far.
    pub fn applied(&self) -> &[MotorCommand] {
        &self.applied
    }

    /// The first index where applied and recorded commands differ (bit-exact), counting a
    /// missing command on either side as a difference; `None` if they agree. Call it after the
    /// replay ends.
    pub fn first_divergence(&self) -> Option<CommandDivergence> {
        let n = self.applied.len().max(self.recorded.len());
        (0..n).find_map(|index| {
            let recorded = self.recorded.get(index).copied();
            let applied = self.applied.get(index).copied();
            match (&recorded, &applied) {
                (Some(r), Some(a)) if same(r, a) => None,
                _ => Some(CommandDivergence {
                    index,
                    recorded,
                    applied,
                }),
            }
        })
    }
}

impl ErrorType for ReplayRobot {
    type Error = ReplayError;
}

impl Robot for ReplayRobot {
    fn next_frame(&mut self) -> Result<SensorFrame, ReplayError> {
        let frame = self.frames.get(self.next).ok_or(ReplayError::EndOfStream)?;
        self.next += 1;
        Ok(frame.value)
    }

    fn apply(&mut self, command: &MotorCommand) -> Result<(), ReplayError> {
        self.applied.push(*command);
        Ok(())
    }
}
