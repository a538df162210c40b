//! The thorough path of [`replay_log`](super::replay_log) with the project channels held in
//! memory ([`LogReader::open_channels`]): any log, any outcome. Of a whole log the frames are
//! decoded on another thread while the behaviours run on them ([`FrameStream`]).

use std::path::Path;
use std::sync::mpsc;

use hal::{MotorCommand, SensorFrame};
use runlog::{LogReader, ReadError, ReplayError, ReplayRobot, Stamped};

use super::compare::{report_of, Comparer, Expect, JsonTexts};
use super::setup::run_params;
use super::{collect, cut, open, setup_of, ReplayLogError, ReplayOptions, ReplayReport};
use crate::robot_run::{run_robot, RunError};

/// [`thorough`] with the project channels held in memory ([`LogReader::open_channels`]).
///
/// [`thorough`]: super::thorough
pub(super) fn in_memory(
    path: &Path,
    options: &ReplayOptions,
) -> Result<ReplayReport, ReplayLogError> {
    let (log, damage) = open(path)?;
    let (setup, damage) = setup_of(&log, damage)?;
    let params = run_params(&setup, options);
    type Texts<'a> = Vec<Stamped<&'a [u8]>>;
    let recorded = |end: Option<u64>| -> Result<Comparer<&[u8], Texts<'_>>, ReplayLogError> {
        let mut commands = log.command_payloads().map_err(ReplayLogError::Open)?;
        let mut corners = collect(log.corners())?;
        let mut mapper_events = JsonTexts::mapper_events(&log)?;
        cut(&mut commands, end);
        cut(&mut corners, end);
        mapper_events.cut(end);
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
