//! [`replay_log`] of a whole, good log that the replay reproduces, with the reading on a second
//! thread: it reads, checks and decodes the project chunks one by one
//! ([`runlog::ChunkStream`]) while the behaviours and the mapper run here on what it has
//! handed over, and each replayed command is compared with the recorded one as numbers (bit
//! for bit; the recorded text decodes exactly). Anything else — damage, a setup problem, a
//! message that does not decode, the first difference — gives `None`, and `replay_log` does
//! it all again the thorough way, which then says exactly what and where. A replay that matches
//! is reported the same either way (the same checks pass on the same data).
//!
//! [`replay_log`]: super::replay_log

use std::cell::RefCell;
use std::path::Path;
use std::sync::mpsc;

use behaviors::Step;
use hal::{CornerEvent, MotorCommand, Pose2, SensorFrame, Truth};
use mapper::{Mapper, MapperEvent};
use runlog::{ChunkStream, ReadError, ReplayError, RunMetadata, Stamped};
use serde_json::Value;

use super::compare::same_corner;
use super::setup::run_params;
use super::{to_json, ChannelCount, ReplayOptions, ReplayReport, ReplaySetup};
use crate::record::{MAPPER_START_SCHEMA, MAPPER_START_TOPIC};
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
    /// The mapper events' JSON texts, decoded only to be compared (held decoded, a long run's
    /// events took about 12 times their size).
    mapper: Vec<Box<[u8]>>,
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
                // Checked when compared: a message that is not JSON differs, and one never
                // compared leaves the counts apart; either way the thorough path says so.
                Kind::Mapper => batch.mapper.push(data.into()),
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
    mapper: Vec<Box<[u8]>>,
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
            self.next(2, |f, i| {
                serde_json::from_slice::<Value>(&f.mapper[i]).is_ok_and(|v| v == got)
            });
        }
        Ok(())
    }

    fn should_stop(&mut self) -> bool {
        self.0.borrow().differs
    }
    /// Commands, corner events and mapper events are compared; the position is not.
    fn needs_position(&self) -> bool {
        false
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
