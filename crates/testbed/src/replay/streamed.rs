//! [`thorough`] of a log that cannot be read through its summary — cut short (a killed run),
//! damaged at its end or in a project chunk, garbage after it — without holding its frames and
//! commands (`open_channels` would walk it whole): the file is mapped and
//! walked once as [`LogReader::open_partial`] walks it ([`runlog::PartialWalk`]), the few corner,
//! mapper and mapper start messages are kept as [`in_memory`] keeps them, the frames are checked
//! and decoded once to find what [`in_memory`] would report before replaying (a bad frame, where
//! the readable part ends), and then the frames and commands are read again one chunk at a time
//! as the replay asks for them. Memory: about a chunk, plus the replay's own state.
//!
//! The streamed order is file order, which is log-time order (what [`in_memory`] replays) when
//! each of the two topics has one channel and its log times never decrease; otherwise `None`,
//! and the log is read into memory after all. The outcome is [`in_memory`]'s: the same checks,
//! in the same order, on the same messages.
//!
//! [`thorough`]: super::thorough
//! [`in_memory`]: super::in_memory::in_memory
//! [`LogReader::open_partial`]: runlog::LogReader::open_partial

use std::cell::RefCell;
use std::collections::VecDeque;
use std::path::Path;

use hal::{MotorCommand, SensorFrame};
use runlog::{PartialWalk, RawMessage, ReadError, ReplayError, Stamped};

use super::compare::{report_of, Comparer, Expect, JsonTexts, Recorded};
use super::setup::run_params;
use super::{collect, cut, setup_of, ReplayLogError, ReplayOptions, ReplayReport};
use crate::record::MAPPER_START_TOPIC;
use crate::robot_run::run_robot;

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
        let mut mapper_events = JsonTexts::mapper_events(&log)?;
        if let Some(e) = frames_error {
            return Err(e);
        }
        cut(&mut corners, end);
        mapper_events.cut(end);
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
