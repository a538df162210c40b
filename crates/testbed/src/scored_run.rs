//! A run scored against the world, for any back end that knows its ground truth
//! ([`hal::GroundTruth`]): the shared loop ([`crate::robot_run`]) with a referee that matches
//! every corner detection to the true circuit, measures the odometry error per edge and scores
//! the loop outcome. [`run_scored`] is the entry point; the physics runner
//! ([`crate::physics_run::run_physics`]) is this run with the rapier2d back end and the mapper
//! parameters it derives from the scenario.
//!
//! # The start vertex
//! The robot starts on a wall, not at a corner, so the first edge it measures is partial. The
//! first corner the behaviours report is the start vertex `v_0` (`StartVertex::FirstCorner`):
//! the mapper is created there with that corner's detected kind and fed every later corner event.
//!
//! # Scoring
//! - Each corner *detection* (the frame a corner is confirmed, `Step::detected`) is matched to the
//!   nearest true corner of the same kind to the robot's **true** pose at that frame, within
//!   [`ScoredRunParams::match_tolerance`]; unmatched detections are spurious. Matched corners are
//!   unwrapped along the circuit (the robot goes round in order): a step of `k > 1` corners means
//!   `k − 1` corners were missed; a step of 0 (the same corner twice) counts as spurious.
//!   From each matched detection (or from the start, when nothing matched yet), a true corner
//!   counts as *passed* once the robot's true pose has come within the tolerance of it and left
//!   again with no detection under way: the next corners in order. So a run that follows
//!   shallow corners round as one wall (a hexagon's) scores the corners it passed as missed
//!   instead of recall 1 with nothing detected. A step of `a` corners (0 ≤ a < n, n corners
//!   round the circuit) after `p` passes is `a + n·⌊max(0, p + 1 − a)/n⌋`: whole laps of
//!   passes make it longer, so in a room whose only detectable corner is met once a lap, each
//!   lap's detection is correct (not the same corner twice) and the others are missed, while a
//!   pose that leaves a corner's disc and swings back into it (one pass too many) makes no lap.
//!   A step of 0 after the robot's true path has gone half the circuit's perimeter or more
//!   since the last match (from the start, when nothing matched yet) is no duplicate either but
//!   `n·max(1, round(path / perimeter))`: passes are counted only of the next corner, so one
//!   whose disc the path never enters (an acute vertex, followed farther off than the
//!   tolerance) would hide every pass after it, and the same corner met a lap later would be
//!   "the same corner twice". The corners passed after the last match are missed too.
//!   Precision = correct detections / detections; recall = correct detections / (correct + missed).
//! - Odometry error per edge: the event's `path_length` against the robot's true travel between
//!   the same two frames (`Truth::path_length`); the heading change against the true turn of the
//!   circuit corner, for edges whose both ends matched consecutive corners.
//! - Loop outcome ([`Outcome::score`], as in the idealised run): correct when the accepted vertex is
//!   physically the same true corner as `v_0`.
//!
//! # Ground truth
//! The loop asks the back end for [`Truth`] once per frame, right after `next_frame` (the truth
//! at that frame's time), and hands it to the observer's `frame` (so a
//! [`crate::record::RunRecorder`] writes its ground-truth channel) and to the scoring; once more
//! at the end for the totals. Only `time_s`, `pose` and `path_length` are scored;
//! `contact_count` and `contact_time_s` are reported as they are.

use behaviors::{BehaviorParams, Phase, Step};
use hal::{CornerEvent, CornerKind, GroundTruth, Pose2, Robot, RobotSpec, Truth};
use mapper::MapperParams;
use serde::{Deserialize, Serialize};
use world::Circuit;

use crate::robot_run::{
    Core, Limits, MapperStart, Referee, RunEnd, RunError, RunObserver, StartVertex,
};
use crate::sweep::RStar;
use crate::Outcome;

/// The world a run is scored against.
#[derive(Clone, Debug, PartialEq)]
pub struct ScoredWorld {
    /// The true corners in the order the wall follower meets them (`world::World::circuit`).
    pub circuit: Circuit,
    /// The robot's true start pose, in the circuit's frame (the trajectory's odometry is
    /// expressed from it).
    pub start: Pose2,
    /// The robot starts on the wall leaving `circuit.corners[0]` (as a scenario's automatic
    /// start does): misses are counted from there, so a first detection past corner 1 misses
    /// corner 1. `false`: counting starts at the first matched detection.
    pub leaves_corner_0: bool,
}

/// Settings of a scored run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScoredRunParams {
    /// Behaviour settings, used as given (set `side` for the circuit).
    pub behavior: BehaviorParams,
    /// Mapper parameters (checked when the mapper is created at v_0).
    pub mapper: MapperParams,
    /// Replace `mapper.r_star` at v_0 by half the distance from v_0's true corner to the
    /// nearest other corner of its kind (as the sweeps do; corner 1 if v_0 matched none),
    /// when that is finite. Default `true`.
    pub r_star_from_world: bool,
    /// Corner events to keep running after a hypothesis is accepted. Default 2.
    pub extra_corners: u32,
    /// Stop after this many laps, counted in matched true corners; `None`: no lap limit.
    pub max_laps: Option<u32>,
    /// Stop after this much board time since the first frame, seconds; `None`: no limit.
    pub max_time_s: Option<f64>,
    /// Stop after this many frames; `None`: no limit.
    pub max_frames: Option<u64>,
    /// Largest distance from the robot's true pose at detection to the matched true corner,
    /// metres, at least: see [`match_tolerance`]. Default 0.45 (an interior corner is detected
    /// ~0.3 m from its vertex).
    pub match_tolerance: f64,
    /// Trajectory sampling rate, Hz (0: no trajectory). Default 10. A run longer than
    /// [`MAX_TRAJECTORY_SAMPLES`] samples is thinned (see there).
    pub trajectory_hz: f64,
}

/// Margin over the behaviour's [`BehaviorParams::detection_reach`] within which a detection
/// still matches a true corner, metres: the reach is where the robot should be, and noise,
/// the confirmation frames and the slow approach move it by centimetres.
pub const MATCH_MARGIN: f64 = 0.15;

/// The match tolerance a run scores with: `given` (the run's `match_tolerance`), widened to the
/// behaviour's detection reach plus [`MATCH_MARGIN`] when that is farther. With the default
/// behaviour the reach is 0.30 m and the default 0.45 m stands; a larger `follow_distance` or
/// `interior_distance` detects corners farther from their vertex, and a fixed 0.45 m would call
/// every interior corner spurious from `follow_distance` 0.31 m on.
#[must_use]
pub fn match_tolerance(given: f64, behavior: &BehaviorParams) -> f64 {
    given.max(behavior.detection_reach() + MATCH_MARGIN)
}

/// The most trajectory samples a result holds (10⁴ s of simulated time at 10 Hz; ~22 MB of
/// result.json). When a run reaches it, every other sample is dropped and sampling goes on at
/// half the rate, as often as needed: a long run keeps its whole trajectory at an even, coarser
/// spacing (each sample has its time), and its memory and result.json stop growing with its
/// length. The log keeps the full rate (`/ground_truth`, `/odom`). Without the cap a
/// 2·10⁵ s run wrote a 640 MB result.json.
pub const MAX_TRAJECTORY_SAMPLES: usize = 100_000;

impl Default for ScoredRunParams {
    fn default() -> Self {
        Self {
            behavior: BehaviorParams::default(),
            mapper: MapperParams::default(),
            r_star_from_world: true,
            extra_corners: 2,
            max_laps: None,
            max_time_s: None,
            max_frames: None,
            match_tolerance: 0.45,
            trajectory_hz: 10.0,
        }
    }
}

/// One corner the behaviours reported, with its ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectedCorner {
    /// The event as given to the mapper (the first one is v_0's and is not given).
    pub event: CornerEvent,
    /// The mapper vertex it became (0 = v_0).
    pub vertex: u32,
    /// True time of the detection (manoeuvre start), seconds.
    pub detected_at_s: f64,
    /// True pose at the detection.
    pub true_pose: Pose2,
    /// The matched true corner (index into the circuit), if any.
    pub true_corner: Option<usize>,
    /// Distance from the true pose to the matched corner, metres.
    pub match_distance: Option<f64>,
    /// The matched corner was already the last one matched (a double detection).
    pub duplicate: bool,
    /// True corners skipped since the previous matched detection.
    pub missed_before: u32,
    /// The encoders' travel over the edge (between the two events' frames), metres. The event's
    /// path length is this travel unless `arc_split` moved part of an exterior arc to the next
    /// edge.
    pub travel: f64,
    /// The robot's true travel over the edge (between the two events' frames), metres.
    pub true_path: f64,
}

/// Corner detection scores.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DetectionScore {
    /// Corner events reported.
    pub detected: u32,
    /// Detections matched to the next true corner(s) in order.
    pub correct: u32,
    /// Unmatched or duplicate detections.
    pub spurious: u32,
    /// True corners passed without a detection.
    pub missed: u32,
    /// correct / detected (1 when nothing was detected).
    pub precision: f64,
    /// correct / (correct + missed) (1 when nothing was due).
    pub recall: f64,
}

/// Odometry error over the edges.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EdgeErrors {
    /// Edges scored (the first, partial, one included for lengths).
    pub edges: u32,
    /// Mean of (measured − true travel) / true travel.
    pub mean_relative: f64,
    /// Root mean square of the relative length error.
    pub rms_relative: f64,
    /// Largest |measured − true travel|, metres.
    pub max_abs_m: f64,
    /// Edges with both ends on consecutive true corners, for which the turn is scored.
    pub turns: u32,
    /// Root mean square of (measured heading change − true corner turn), degrees.
    pub turn_rms_deg: f64,
}

/// The accepted closure with its ground truth (`physics_run::PhysicsClosure` is this type).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredClosure {
    /// The accepted vertex v_k.
    pub vertex: u32,
    /// Its true corner, if its detection matched one.
    pub true_corner: Option<usize>,
    /// Bel({H_k}) at acceptance.
    pub belief: f64,
    /// The vertex at which the decision was taken.
    pub at_vertex: u32,
    /// True time of the decision, seconds.
    pub time_s: f64,
    /// True distance travelled by then, metres.
    pub distance_m: f64,
}

/// One trajectory sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// True time, seconds.
    pub t: f64,
    /// True pose.
    pub truth: Pose2,
    /// Encoder odometry, expressed in the world frame from the true start pose.
    pub odometry: Pose2,
    /// The behaviour's phase.
    pub phase: Phase,
}

/// The result of a scored run: what the back end did, scored against the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredRunResult {
    /// Why the run ended.
    pub end: RunEnd,
    /// How the loop closing ended.
    pub outcome: Outcome,
    /// The accepted closure.
    pub accepted: Option<ScoredClosure>,
    /// True corner of v_0 (the first reported corner), if it matched one.
    pub start_corner: Option<usize>,
    /// Hypotheses made.
    pub hypotheses_made: u32,
    /// A hypothesis at the start corner was made.
    pub correct_made: bool,
    /// Corners per lap of the circuit.
    pub corners_per_lap: u32,
    /// Laps completed, counted in matched true corners.
    pub laps: f64,
    /// Every reported corner.
    pub corners: Vec<DetectedCorner>,
    /// Detection scores.
    pub detection: DetectionScore,
    /// Odometry errors.
    pub edges: EdgeErrors,
    /// Times the chassis began touching a wall (`Truth::contact_count` at the end).
    pub wall_contacts: u64,
    /// Time spent touching walls, seconds (`Truth::contact_time_s` at the end).
    pub contact_time_s: f64,
    /// True time at the end (`Truth::time_s`), seconds.
    pub time_s: f64,
    /// True distance travelled (`Truth::path_length` at the end), metres.
    pub distance_m: f64,
    /// Sensor frames processed.
    pub frames: u64,
    /// How the mapper was started, with the parameters it ran with (`None`: no corner was
    /// reached, so no mapper was made).
    pub mapper: Option<MapperStart>,
    /// Trajectory samples.
    pub trajectory: Vec<TrajectoryPoint>,
}

/// The circuit re-indexed to start at corner `start`.
fn rotated(circuit: &Circuit, start: usize) -> Circuit {
    let mut corners = circuit.corners.clone();
    if !corners.is_empty() {
        let k = start % corners.len();
        corners.rotate_left(k);
    }
    Circuit { corners }
}

struct Matcher<'a> {
    circuit: &'a Circuit,
    tolerance: f64,
    /// Unwrapped index of the last matched corner (`None`: nothing to count misses from).
    last: Option<u64>,
    score: DetectionScore,
    /// True corners after `last` the robot has passed undetected since (module docs).
    passed: u64,
    /// The robot is within the tolerance of the next such corner.
    inside_next: bool,
    /// A corner was detected and its event has not come yet.
    pending: bool,
    /// The circuit's perimeter, metres.
    perimeter: f64,
    /// The robot's true path length at the last match's event (0: the start), metres.
    matched_path: f64,
}

impl Matcher<'_> {
    /// (true corner, distance, duplicate, missed before); `path` is the robot's true path
    /// length at the event.
    fn matched(
        &mut self,
        kind: CornerKind,
        pose: Pose2,
        path: f64,
    ) -> (Option<usize>, Option<f64>, bool, u32) {
        self.score.detected += 1;
        self.pending = false;
        let best = self
            .circuit
            .corners
            .iter()
            .enumerate()
            .filter(|(_, c)| c.kind == kind)
            .map(|(i, c)| (i, (c.position[0] - pose.x).hypot(c.position[1] - pose.y)))
            .filter(|&(_, d)| d <= self.tolerance)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((j, d)) = best else {
            self.score.spurious += 1;
            return (None, None, false, 0);
        };
        let n = self.circuit.corners.len() as u64;
        let (duplicate, missed) = match self.last {
            None => {
                self.last = Some(j as u64);
                (false, 0)
            }
            Some(last) => {
                let mut advance = (j as u64 + n - last % n) % n;
                // The corners passed undetected since the last match lie before this one, so
                // when they go round to it (a whole lap or more, e.g. in a room whose only
                // detectable corner is met once a lap) the step is that many laps longer. Only
                // whole laps of passes count: a pose that leaves a corner's disc and comes back
                // (a wide swing) passes it once too often, and must not make a lap of it.
                if self.passed > 0 && self.passed + 1 >= advance {
                    advance += n * ((self.passed + 1 - advance) / n);
                }
                // Half a circuit or more since the last match is a lap, whatever the passes
                // (module docs): a right triangle's 45° corners, followed 0.47 m off, hid the
                // lap to its one square corner, scored a duplicate every lap.
                let travelled = path - self.matched_path;
                if advance == 0 && self.perimeter > 0.0 && travelled >= 0.5 * self.perimeter {
                    advance = n * ((travelled / self.perimeter).round() as u64).max(1);
                }
                if advance == 0 {
                    (true, 0)
                } else {
                    self.last = Some(last + advance);
                    (false, (advance - 1) as u32)
                }
            }
        };
        if !duplicate {
            // Misses up to this corner are its step's; counting passes starts again from it.
            self.passed = 0;
            self.inside_next = false;
            self.matched_path = path;
        }
        if duplicate {
            self.score.spurious += 1;
        } else {
            self.score.correct += 1;
            self.score.missed += missed;
        }
        (Some(j), Some(d), duplicate, missed)
    }

    /// One frame's true pose, `detecting` when a corner was confirmed on it: an undetected
    /// pass of the next true corner after the last match (module docs).
    fn track(&mut self, pose: Pose2, detecting: bool) {
        self.pending |= detecting;
        let (Some(last), false) = (self.last, self.circuit.corners.is_empty()) else {
            return;
        };
        let n = self.circuit.corners.len() as u64;
        let next = &self.circuit.corners[((last + self.passed + 1) % n) as usize];
        let near = (next.position[0] - pose.x).hypot(next.position[1] - pose.y) <= self.tolerance;
        if near {
            self.inside_next = true;
        } else if self.inside_next && !self.pending {
            self.inside_next = false;
            self.passed += 1;
        }
    }
}

/// Keep samples 0, 2, 4, … ([`MAX_TRAJECTORY_SAMPLES`]).
fn thin(trajectory: &mut Vec<TrajectoryPoint>) {
    let mut k = 0;
    trajectory.retain(|_| {
        k += 1;
        k % 2 == 1
    });
}

/// The scoring, hooked into the shared loop ([`crate::robot_run`]).
struct Scorer<'a> {
    matcher: Matcher<'a>,
    circuit: &'a Circuit,
    n: usize,
    mapper: MapperParams,
    r_star_from_world: bool,
    max_laps: Option<u32>,
    start: Pose2,
    trajectory_hz: f64,
    corners: Vec<DetectedCorner>,
    detection: Option<(f64, Pose2)>,
    last_event_path: f64,
    accepted_at: Option<(f64, f64)>,
    trajectory: Vec<TrajectoryPoint>,
    next_sample: f64,
    /// Time between trajectory samples, seconds (doubled at each thinning).
    sample_period: f64,
}

impl<R: GroundTruth + ?Sized> Referee<R> for Scorer<'_> {
    fn truth(&mut self, robot: &R) -> Option<Truth> {
        Some(robot.truth())
    }

    fn corner(&mut self, event: &CornerEvent, travel: f64, truth: Option<&Truth>) {
        let Some(truth) = truth else { return };
        let (detected_at_s, true_pose) =
            self.detection.take().unwrap_or((truth.time_s, truth.pose));
        let (true_corner, match_distance, duplicate, missed_before) =
            self.matcher
                .matched(event.kind, true_pose, truth.path_length);
        let vertex = self.corners.len() as u32;
        self.corners.push(DetectedCorner {
            event: *event,
            vertex,
            detected_at_s,
            true_pose,
            true_corner,
            match_distance,
            duplicate,
            missed_before,
            travel,
            true_path: truth.path_length - self.last_event_path,
        });
        self.last_event_path = truth.path_length;
    }

    fn mapper_params(&mut self) -> MapperParams {
        let mut p = self.mapper.clone();
        if self.r_star_from_world {
            // r* from the true corner of v_0 (the testbed knows the world, module docs).
            let from = self
                .corners
                .first()
                .and_then(|c| c.true_corner)
                .unwrap_or(1 % self.n.max(1));
            let r = RStar::default().for_circuit(&rotated(self.circuit, from));
            if r.is_finite() {
                p.r_star = r;
            }
        }
        p
    }

    fn accepted(&mut self, truth: Option<&Truth>) {
        if let Some(t) = truth {
            self.accepted_at = Some((t.time_s, t.path_length));
        }
    }

    fn stop(&mut self) -> Option<RunEnd> {
        match (self.max_laps, self.matcher.last) {
            (Some(laps), Some(last)) if last >= u64::from(laps) * self.n as u64 => {
                Some(RunEnd::LapLimit)
            }
            _ => None,
        }
    }

    fn frame(&mut self, step: &Step, truth: Option<&Truth>, odometry: &Pose2) {
        let Some(truth) = truth else { return };
        if self.trajectory_hz > 0.0 && truth.time_s + 1e-9 >= self.next_sample {
            self.trajectory.push(TrajectoryPoint {
                t: truth.time_s,
                truth: truth.pose,
                odometry: self.start.compose(odometry),
                phase: step.phase,
            });
            self.next_sample += self.sample_period;
            if self.trajectory.len() >= MAX_TRAJECTORY_SAMPLES {
                thin(&mut self.trajectory);
                self.sample_period *= 2.0;
            }
        }
        if step.detected.is_some() {
            self.detection = Some((truth.time_s, truth.pose));
        }
        self.matcher.track(truth.pose, step.detected.is_some());
    }
}

/// Run any back end that knows its ground truth through the shared loop (behaviours on its
/// frames, the mapper on the corner events, v_0 the first corner reached) until the loop is
/// closed plus `params.extra_corners`, a limit of `params` is reached, the back end's stream
/// ends, or `observer` asks to stop; and score it against `world`. See the [module docs](self).
///
/// `spec` is the robot description the behaviours interpret the frames with. The observer sees
/// every frame with its truth. The physics runs ([`crate::physics_run::run_physics`]) are this
/// function with the rapier2d back end.
pub fn run_scored<R: Robot + GroundTruth + ?Sized>(
    robot: &mut R,
    spec: &RobotSpec,
    world: &ScoredWorld,
    params: &ScoredRunParams,
    observer: &mut dyn RunObserver,
) -> Result<ScoredRunResult, RunError<R::Error>> {
    let bad = |field: &'static str, reason: String| RunError::Params { field, reason };
    if !(params.match_tolerance.is_finite() && params.match_tolerance > 0.0) {
        return Err(bad(
            "match_tolerance",
            format!(
                "must be a positive number of metres, got {}",
                params.match_tolerance
            ),
        ));
    }
    if !(params.trajectory_hz.is_finite() && params.trajectory_hz >= 0.0) {
        return Err(bad(
            "trajectory_hz",
            format!("must be a number >= 0, got {}", params.trajectory_hz),
        ));
    }
    let max_time_ns = match params.max_time_s {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            return Err(bad(
                "max_time_s",
                format!("must be a positive number of seconds, got {t}"),
            ))
        }
        Some(t) => Some((t * 1e9) as u64),
        None => None,
    };
    let circuit = &world.circuit;
    let n = circuit.corners.len();
    let mut core = Core::new(
        spec,
        params.behavior,
        StartVertex::FirstCorner,
        Some(params.extra_corners),
    )?;
    let mut scorer = Scorer {
        matcher: Matcher {
            circuit,
            tolerance: match_tolerance(params.match_tolerance, &params.behavior),
            last: world.leaves_corner_0.then_some(0),
            score: DetectionScore::default(),
            passed: 0,
            inside_next: false,
            pending: false,
            perimeter: circuit.perimeter(),
            matched_path: 0.0,
        },
        circuit,
        n,
        mapper: params.mapper.clone(),
        r_star_from_world: params.r_star_from_world,
        max_laps: params.max_laps,
        start: world.start,
        trajectory_hz: params.trajectory_hz,
        corners: Vec::new(),
        detection: None,
        last_event_path: 0.0,
        accepted_at: None,
        trajectory: Vec::new(),
        next_sample: 0.0,
        sample_period: 1.0 / params.trajectory_hz,
    };
    let limits = Limits {
        max_time_ns,
        max_frames: params.max_frames,
    };
    let end = core.drive(robot, &mut scorer, limits, observer)?;

    let truth = robot.truth();
    let Scorer {
        matcher,
        corners,
        accepted_at,
        trajectory,
        ..
    } = scorer;
    let truth_of = |v: u32| corners.get(v as usize).and_then(|c| c.true_corner);
    let start_corner = corners.first().and_then(|c| c.true_corner);
    let (accepted, made, correct_made) = match &core.mapper {
        Some(m) => {
            let accepted = m.accepted().map(|a| {
                let (time_s, distance_m) = accepted_at.unwrap_or((truth.time_s, truth.path_length));
                ScoredClosure {
                    vertex: a.vertex.0,
                    true_corner: truth_of(a.vertex.0),
                    belief: a.belief,
                    at_vertex: a.at_vertex.0,
                    time_s,
                    distance_m,
                }
            });
            let correct_made = start_corner.is_some()
                && m.made()
                    .iter()
                    .any(|h| truth_of(h.vertex.0) == start_corner);
            (accepted, m.made().len() as u32, correct_made)
        }
        None => (None, 0, false),
    };
    let outcome = Outcome::score(
        accepted.map(|a| start_corner.is_some() && a.true_corner == start_corner),
        correct_made,
    );

    let mut score = matcher.score;
    // Corners passed undetected after the last match (module docs).
    score.missed = score
        .missed
        .saturating_add(u32::try_from(matcher.passed).unwrap_or(u32::MAX));
    score.precision = if score.detected == 0 {
        1.0
    } else {
        f64::from(score.correct) / f64::from(score.detected)
    };
    let due = score.correct + score.missed;
    score.recall = if due == 0 {
        1.0
    } else {
        f64::from(score.correct) / f64::from(due)
    };
    let laps = matcher.last.map_or(0.0, |l| l as f64 / n.max(1) as f64);

    Ok(ScoredRunResult {
        end,
        outcome,
        accepted,
        start_corner,
        hypotheses_made: made,
        correct_made,
        corners_per_lap: n as u32,
        laps,
        edges: edge_errors(&corners, circuit),
        corners,
        detection: score,
        wall_contacts: truth.contact_count,
        contact_time_s: truth.contact_time_s,
        time_s: truth.time_s,
        distance_m: truth.path_length,
        frames: core.frames,
        mapper: core.mapper_start.clone(),
        trajectory,
    })
}

fn edge_errors(corners: &[DetectedCorner], circuit: &Circuit) -> EdgeErrors {
    let mut e = EdgeErrors::default();
    let (mut sum, mut sum2, mut turn2) = (0.0, 0.0, 0.0);
    for (i, c) in corners.iter().enumerate() {
        if c.true_path > 0.05 {
            let rel = (c.travel - c.true_path) / c.true_path;
            sum += rel;
            sum2 += rel * rel;
            e.max_abs_m = e.max_abs_m.max((c.travel - c.true_path).abs());
            e.edges += 1;
        }
        let consecutive = i > 0
            && !c.duplicate
            && c.missed_before == 0
            && corners[i - 1].true_corner.is_some()
            && c.true_corner.is_some();
        if let (true, Some(j)) = (consecutive, c.true_corner) {
            let err = c.event.heading_change - circuit.corners[j].turn;
            turn2 += err * err;
            e.turns += 1;
        }
    }
    if e.edges > 0 {
        e.mean_relative = sum / f64::from(e.edges);
        e.rms_relative = (sum2 / f64::from(e.edges)).sqrt();
    }
    if e.turns > 0 {
        e.turn_rms_deg = (turn2 / f64::from(e.turns)).sqrt().to_degrees();
    }
    e
}
