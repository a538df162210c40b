//! The control loop every back end shares — physics, replay and the board: sensor frames →
//! [`WallFollower`] → motor commands; corner events → [`Mapper`]; stop rules — over any
//! [`hal::Robot`], with an observer hook ([`RunObserver`]) that sees everything the loop does (the
//! recorder is one) and, for a back end that knows it ([`hal::GroundTruth`]), ground truth beside
//! it.
//!
//! # The start vertex
//! With [`StartVertex::FirstCorner`] (the default, and what the physics runner uses) the robot
//! starts on a wall, and the first corner it reaches is `v_0`: the mapper is created there with
//! that corner's detected kind and fed every later corner event. With
//! [`StartVertex::Known`] the robot starts *at* a corner of known kind ("the robot starts at a
//! corner and knows its kind", Sec. II): the mapper exists from the first frame and gets every
//! corner event.
//!
//! # Log time
//! Everything the loop reports is stamped with the board's (or simulation's) time,
//! `frame.board_time_us · 1000` nanoseconds; corner and mapper events with the time of the frame
//! on which the corner event fired.
//!
//! # For the board
//! [`run_robot`] is the entry point for a generic back end (the serial `BoardRobot`, a replay):
//! explicit behaviour and mapper parameters, no ground truth; it returns when the mapper closed the
//! loop (plus extra corners), a limit is reached, the back end ends the stream, or the observer's
//! [`RunObserver::should_stop`] says so (e.g. on Ctrl-C).
//!
//! # For a back end of one's own
//! Implement `hal::Robot` (the `hal` crate's docs say what a frame must hold and which `hal`
//! functions compute ranger counts and encoder counts) and call [`run_robot`] with
//! [`RobotRunParams::default()`] and the robot's `RobotSpec`. Per frame the loop calls
//! `next_frame`, then `apply` with the behaviours' command. An error of kind
//! `hal::ErrorKind::EndOfStream` ends the run with [`RunEnd::EndOfStream`]; any other kind,
//! `Timeout` included, ends it with [`RunError::Robot`]. With the default behaviours the followed
//! wall is on the right, and under [`StartVertex::FirstCorner`] the robot should start beside a
//! wall, about `follow_distance` (0.20 m) from it; [`RobotRunResult::corners`] then begins with
//! v_0's event, so a closed rectangle shows as v_4 = v_0. The observer's `truth` is always `None`
//! here. A back end that knows where it truly is implements `hal::GroundTruth` as well and runs
//! through [`crate::scored_run::run_scored`] instead: the same loop, with its truth given to the
//! observer every frame and the run scored against its world (corner precision and recall,
//! odometry error per edge, loop outcome), as the physics runs are. Outside this workspace the
//! crate is `cornerbot_testbed`; `crates/testbed/examples/scripted_robot.rs` is a complete
//! example of both. To record the run, pass a [`crate::record::RunRecorder`] as the observer,
//! made from [`crate::record::RecordSetup::for_robot_spec`] (or `for_robot` with a robot file),
//! and call its `finish` afterwards; [`crate::replay::replay_log`] replays the log
//! (`crates/testbed/tests/library_use.rs`).

use behaviors::{BehaviorParams, Step, WallFollower};
use hal::{
    CornerEvent, CornerKind, Error as _, ErrorKind, Pose2, Robot, RobotSpec, SensorFrame, Truth,
};
use mapper::{Mapper, MapperEvent, MapperParams};
use serde::{Deserialize, Serialize};

/// What an observer returns when it cannot go on (e.g. the log's disk is full); the run stops.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Sees what the control loop does, in order, stamped with log time (see the module docs).
///
/// Every method but [`RunObserver::frame`] has an empty default. An error stops the run with
/// [`RunError::Observer`].
pub trait RunObserver {
    /// One control step: the frame, what the behaviours made of it (`step.command` was applied),
    /// the encoder odometry pose after the frame (relative to the first frame), and the ground
    /// truth at the frame's time when the back end knows it (`hal::GroundTruth`, in a
    /// [`crate::scored_run::run_scored`] or physics run).
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &SensorFrame,
        step: &Step,
        odometry: &Pose2,
        truth: Option<&Truth>,
    ) -> Result<(), ObserverError>;

    /// A corner event from the behaviours (the first one is v_0's under
    /// [`StartVertex::FirstCorner`] and is not given to the mapper).
    fn corner(&mut self, _t_ns: u64, _event: &CornerEvent) -> Result<(), ObserverError> {
        Ok(())
    }

    /// The mapper was created, with these parameters and start vertex.
    fn mapper_started(&mut self, _t_ns: u64, _start: &MapperStart) -> Result<(), ObserverError> {
        Ok(())
    }

    /// The mapper observed a corner event and reported `events` (in order); `mapper` is its
    /// state afterwards.
    fn mapper(
        &mut self,
        _t_ns: u64,
        _mapper: &Mapper,
        _events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        Ok(())
    }

    /// Asked once per frame, before waiting for the next one: stop the run now?
    fn should_stop(&mut self) -> bool {
        false
    }

    /// Whether the odometry pose given to [`RunObserver::frame`] needs its position. An
    /// observer that uses the heading at most says `false`, and the behaviours skip the
    /// position's dead reckoning (a third of their time; the commands and events are the same,
    /// bit for bit): the pose's x and y, and those of [`RobotRunResult::odometry`], are then NaN.
    /// Asked once, before the first frame, by [`run_robot`].
    fn needs_position(&self) -> bool {
        true
    }
}

/// An observer that sees nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl RunObserver for NoObserver {
    fn frame(
        &mut self,
        _: u64,
        _: &SensorFrame,
        _: &Step,
        _: &Pose2,
        _: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Which vertex is v_0 (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartVertex {
    /// The first corner reached; its detected kind is v_0's.
    #[default]
    FirstCorner,
    /// The robot starts at a corner of this kind.
    Known(CornerKind),
}

/// How the mapper was started: what a replay needs to start it the same way.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapperStart {
    /// The rule that chose v_0.
    pub start: StartVertex,
    /// Kind of v_0.
    pub start_kind: CornerKind,
    /// The mapper's parameters.
    pub params: MapperParams,
}

/// Settings of a generic run ([`run_robot`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotRunParams {
    /// Behaviour settings, used as given (set `side` for the circuit).
    pub behavior: BehaviorParams,
    /// Mapper parameters.
    pub mapper: MapperParams,
    /// Which vertex is v_0.
    pub start: StartVertex,
    /// Stop this many corner events after a hypothesis is accepted; `None`: do not stop on
    /// closing. Default `Some(2)`.
    pub extra_corners: Option<u32>,
    /// Stop after this much board time since the first frame, seconds; `None`: no limit.
    pub max_time_s: Option<f64>,
    /// Stop after this many frames; `None`: no limit.
    pub max_frames: Option<u64>,
}

impl Default for RobotRunParams {
    fn default() -> Self {
        Self {
            behavior: BehaviorParams::default(),
            mapper: MapperParams::default(),
            start: StartVertex::FirstCorner,
            extra_corners: Some(2),
            max_time_s: None,
            max_frames: None,
        }
    }
}

/// Why a generic run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunEnd {
    /// A hypothesis was accepted and the extra corners were travelled.
    Closed,
    /// The back end has no more frames (end of a replay, the simulation's time limit).
    EndOfStream,
    /// [`RobotRunParams::max_time_s`] was reached.
    TimeLimit,
    /// [`RobotRunParams::max_frames`] was reached.
    FrameLimit,
    /// The lap limit of a run with ground truth was reached.
    LapLimit,
    /// The observer asked to stop.
    Stopped,
}

/// Why a run could not go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError<E: hal::Error> {
    /// The back end failed (anything but the end of its stream).
    #[error("robot: {0}")]
    Robot(E),
    /// Bad behaviour parameters.
    #[error("{0}")]
    Behavior(#[from] behaviors::ParamError),
    /// Bad mapper parameters.
    #[error("mapper parameters: {0}")]
    Mapper(mapper::ParamError),
    /// Bad run parameters.
    #[error("run parameter `{field}`: {reason}")]
    Params {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The observer failed (e.g. writing the log).
    #[error("{0}")]
    Observer(ObserverError),
}

/// A corner event with the log time of the frame it fired on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimedCorner {
    /// Log time, nanoseconds.
    pub t_ns: u64,
    /// The event.
    pub event: CornerEvent,
}

/// The accepted loop closure of a generic run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotClosure {
    /// The accepted vertex v_k (v_k = v_0).
    pub vertex: u32,
    /// Bel({H_k}) at acceptance.
    pub belief: f64,
    /// The vertex at which the decision was taken.
    pub at_vertex: u32,
    /// Log time of the decision, nanoseconds.
    pub t_ns: u64,
}

/// The result of a generic run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotRunResult {
    /// Why the run ended.
    pub end: RunEnd,
    /// Frames processed.
    pub frames: u64,
    /// Board time from the first frame to the last, seconds.
    pub time_s: f64,
    /// Every corner event, in order (the first is v_0's under `FirstCorner`).
    pub corners: Vec<TimedCorner>,
    /// How the mapper was started (`None`: no corner was reached under `FirstCorner`).
    pub mapper: Option<MapperStart>,
    /// The accepted closure.
    pub accepted: Option<RobotClosure>,
    /// Hypotheses made.
    pub hypotheses_made: u32,
    /// Encoder odometry at the end (relative to the first frame; x and y NaN if the observer
    /// did not need the position, [`RunObserver::needs_position`]).
    pub odometry: Pose2,
    /// Encoder path length, metres.
    pub path_length: f64,
}

/// What a back end with ground truth adds to the loop (the scoring of
/// [`crate::scored_run`]). Called in
/// this order per frame: `truth`; on a corner event `corner`, then (first corner)
/// `mapper_params` or (later) `accepted` when the mapper accepts; `stop`; finally `frame`.
pub(crate) trait Referee<R: ?Sized> {
    /// The truth at the current frame.
    fn truth(&mut self, _robot: &R) -> Option<Truth> {
        None
    }
    /// A corner event, before the mapper sees it; `travel` is the encoders' forward travel over
    /// its edge, metres (the event's path length need not be that travel: `arc_split`).
    fn corner(&mut self, _event: &CornerEvent, _travel: f64, _truth: Option<&Truth>) {}
    /// The mapper's parameters, decided at v_0.
    fn mapper_params(&mut self) -> MapperParams;
    /// The mapper accepted a hypothesis on this frame.
    fn accepted(&mut self, _truth: Option<&Truth>) {}
    /// A stop rule of the referee's own, checked after each corner event.
    fn stop(&mut self) -> Option<RunEnd> {
        None
    }
    /// The frame is done.
    fn frame(&mut self, _step: &Step, _truth: Option<&Truth>, _odometry: &Pose2) {}
}

/// A referee without ground truth: fixed mapper parameters.
struct Fixed(MapperParams);

impl<R: ?Sized> Referee<R> for Fixed {
    fn mapper_params(&mut self) -> MapperParams {
        self.0.clone()
    }
}

/// The loop's own state, shared by every back end.
pub(crate) struct Core {
    pub(crate) follower: WallFollower,
    pub(crate) mapper: Option<Mapper>,
    pub(crate) mapper_start: Option<MapperStart>,
    pub(crate) corners: Vec<TimedCorner>,
    pub(crate) accepted_at: Option<u64>,
    pub(crate) frames: u64,
    pub(crate) first_t_ns: Option<u64>,
    pub(crate) last_t_ns: u64,
    start: StartVertex,
    extra_corners: Option<u32>,
    extra: u32,
    sink: Vec<MapperEvent>,
}

/// Limits of [`drive`] besides the referee's.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Limits {
    pub(crate) max_time_ns: Option<u64>,
    pub(crate) max_frames: Option<u64>,
}

impl Core {
    pub(crate) fn new(
        spec: &RobotSpec,
        behavior: BehaviorParams,
        start: StartVertex,
        extra_corners: Option<u32>,
    ) -> Result<Self, behaviors::ParamError> {
        Ok(Self {
            follower: WallFollower::new(spec, behavior)?,
            mapper: None,
            mapper_start: None,
            corners: Vec::new(),
            accepted_at: None,
            frames: 0,
            first_t_ns: None,
            last_t_ns: 0,
            start,
            extra_corners,
            extra: 0,
            sink: Vec::new(),
        })
    }

    fn start_mapper<E: hal::Error>(
        &mut self,
        t_ns: u64,
        kind: CornerKind,
        params: MapperParams,
        observer: &mut dyn RunObserver,
    ) -> Result<(), RunError<E>> {
        let mapper = Mapper::with_start_kind(params.clone(), kind).map_err(RunError::Mapper)?;
        let start = MapperStart {
            start: self.start,
            start_kind: kind,
            params,
        };
        observer
            .mapper_started(t_ns, &start)
            .map_err(RunError::Observer)?;
        self.mapper = Some(mapper);
        self.mapper_start = Some(start);
        Ok(())
    }

    /// Run `robot` until a stop rule fires or its stream ends.
    pub(crate) fn drive<R: Robot + ?Sized, F: Referee<R>>(
        &mut self,
        robot: &mut R,
        referee: &mut F,
        limits: Limits,
        observer: &mut dyn RunObserver,
    ) -> Result<RunEnd, RunError<R::Error>> {
        loop {
            if observer.should_stop() {
                return Ok(RunEnd::Stopped);
            }
            if limits.max_frames.is_some_and(|m| self.frames >= m) {
                return Ok(RunEnd::FrameLimit);
            }
            let frame = match robot.next_frame() {
                Ok(f) => f,
                Err(e) if e.kind() == ErrorKind::EndOfStream => return Ok(RunEnd::EndOfStream),
                Err(e) => return Err(RunError::Robot(e)),
            };
            let t_ns = frame.board_time_us.saturating_mul(1000);
            let first = *self.first_t_ns.get_or_insert(t_ns);
            if limits
                .max_time_ns
                .is_some_and(|m| t_ns.saturating_sub(first) > m)
            {
                return Ok(RunEnd::TimeLimit);
            }
            self.frames += 1;
            self.last_t_ns = t_ns;
            let truth = referee.truth(robot);
            let step = self.follower.step(&frame);
            robot.apply(&step.command).map_err(RunError::Robot)?;
            let odometry = self.follower.odometry().pose();
            observer
                .frame(t_ns, &frame, &step, &odometry, truth.as_ref())
                .map_err(RunError::Observer)?;
            if let StartVertex::Known(kind) = self.start {
                if self.mapper.is_none() {
                    let p = referee.mapper_params();
                    self.start_mapper(t_ns, kind, p, observer)?;
                }
            }

            let mut stop = None;
            if let Some(event) = step.corner {
                observer.corner(t_ns, &event).map_err(RunError::Observer)?;
                self.corners.push(TimedCorner { t_ns, event });
                referee.corner(&event, self.follower.last_edge_travel(), truth.as_ref());
                match self.mapper.as_mut() {
                    None => {
                        // v_0: the first corner reached (module docs).
                        let p = referee.mapper_params();
                        self.start_mapper(t_ns, event.kind, p, observer)?;
                    }
                    Some(m) => {
                        // Events from the behaviours are valid by construction (positive
                        // length, finite heading); the mapper reports otherwise as
                        // InputRejected.
                        self.sink.clear();
                        m.observe(&event, &mut self.sink);
                        observer
                            .mapper(t_ns, m, &self.sink)
                            .map_err(RunError::Observer)?;
                        if self.accepted_at.is_none() {
                            if m.accepted().is_some() {
                                self.accepted_at = Some(t_ns);
                                referee.accepted(truth.as_ref());
                            }
                        } else {
                            self.extra += 1;
                        }
                    }
                }
                if let Some(extra) = self.extra_corners {
                    if self.accepted_at.is_some() && self.extra >= extra {
                        stop = Some(RunEnd::Closed);
                    }
                }
                if let Some(reason) = referee.stop() {
                    stop = stop.or(Some(reason));
                }
            }
            referee.frame(&step, truth.as_ref(), &odometry);
            if let Some(reason) = stop {
                return Ok(reason);
            }
        }
    }

    /// The generic result of the run so far.
    pub(crate) fn result(&self, end: RunEnd) -> RobotRunResult {
        let accepted = self.mapper.as_ref().and_then(|m| {
            m.accepted().map(|a| RobotClosure {
                vertex: a.vertex.0,
                belief: a.belief,
                at_vertex: a.at_vertex.0,
                t_ns: self.accepted_at.unwrap_or(self.last_t_ns),
            })
        });
        let odometry = self.follower.odometry();
        RobotRunResult {
            end,
            frames: self.frames,
            time_s: self.last_t_ns.saturating_sub(self.first_t_ns.unwrap_or(0)) as f64 * 1e-9,
            corners: self.corners.clone(),
            mapper: self.mapper_start.clone(),
            accepted,
            hypotheses_made: self.mapper.as_ref().map_or(0, |m| m.made().len() as u32),
            odometry: odometry.pose(),
            path_length: odometry.path_length(),
        }
    }
}

/// Run any back end: behaviours on its frames, the mapper on the corner events, until a stop rule
/// of `params` fires, the back end's stream ends, or `observer` asks to stop. No ground truth
/// (the observer's `truth` is always `None`). See the [module docs](self).
///
/// `spec` is the robot description the behaviours interpret the frames with.
pub fn run_robot<R: Robot + ?Sized>(
    robot: &mut R,
    spec: &RobotSpec,
    params: &RobotRunParams,
    observer: &mut dyn RunObserver,
) -> Result<RobotRunResult, RunError<R::Error>> {
    let max_time_ns = match params.max_time_s {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            return Err(RunError::Params {
                field: "max_time_s",
                reason: format!("must be a positive number of seconds, got {t}"),
            })
        }
        Some(t) => Some((t * 1e9) as u64),
        None => None,
    };
    params.mapper.validate().map_err(RunError::Mapper)?;
    let mut core = Core::new(spec, params.behavior, params.start, params.extra_corners)?;
    if !observer.needs_position() {
        core.follower = core.follower.without_position();
    }
    let mut referee = Fixed(params.mapper.clone());
    let limits = Limits {
        max_time_ns,
        max_frames: params.max_frames,
    };
    let end = core.drive(robot, &mut referee, limits, observer)?;
    Ok(core.result(end))
}
