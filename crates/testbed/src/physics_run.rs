//! One physics run wired end to end: a [`Scenario`] → the rapier2d [`PhysicsRobot`] → the
//! behaviours ([`behaviors::WallFollower`]) → the [`mapper::Mapper`], until the loop is closed (plus a
//! margin of extra corners) or a limit is reached; then scored against the world's ground truth.
//!
//! The loop itself (frames → behaviours → commands, corners → mapper, the closing stop rule) is
//! the one every back end shares, [`crate::robot_run`]; this module adds the physics back end's
//! ground truth: corner matching, lap limit, r* from the world, trajectory and scores. An
//! observer ([`run_physics_observed`], e.g. [`crate::record::RunRecorder`]) sees the run without
//! changing it.
//!
//! # The start vertex
//! The robot starts on a wall, not at a corner, so the first edge it measures is partial and would
//! not match its later measurements. As in the paper ("the robot starts at a corner and knows its
//! kind"), the first corner the behaviours report is taken as the start vertex `v_0`: the mapper
//! is created there with that corner's detected kind and fed every later corner event. With the
//! scenario's `Auto` start this is normally circuit corner 1.
//!
//! # Scoring
//! - Each corner *detection* (the frame a corner is confirmed, `Step::detected`) is matched to the
//!   nearest true corner of the same kind to the robot's **true** pose at that frame, within
//!   [`PhysicsRunParams::match_tolerance`]; unmatched detections are spurious. Matched corners are
//!   unwrapped along the circuit (the robot goes round in order): a step of `k > 1` corners means
//!   `k − 1` corners were missed; a step of 0 (the same corner twice) counts as spurious.
//!   Precision = correct detections / detections; recall = correct detections / (correct + missed).
//! - Odometry error per edge: the event's `path_length` against the robot's true travel between
//!   the same two frames (the physics back end's `Truth::path_length`); the heading change against
//!   the true turn of the circuit corner, for edges whose both ends matched consecutive corners.
//! - Loop outcome ([`Outcome::score`], as in the idealised run): correct when the accepted vertex is
//!   physically the same true corner as `v_0`.
//!
//! # The mapper's error model
//! Unless the scenario or the run parameters set mapper parameters, the mapper is given the error
//! model of the scenario's noise profile ([`error_model`]): the paper's σ% directly, plus the
//! systematic and slip terms of the realistic profiles folded into a proportional σ at a reference
//! edge of [`REFERENCE_EDGE`] metres, with floors for what the behaviours add (where a manoeuvre
//! ends varies by a centimetre or two from lap to lap; the wall-heading estimate by about a
//! degree). r* is half the distance from the start corner to the nearest other corner of its kind
//! (as the sweeps do, [`RStar`]).

use behaviors::{BehaviorParams, Phase, Side, Step};
use hal::{CornerEvent, CornerKind, Pose2};
use mapper::{MapperParams, OdometryModel};
use serde::{Deserialize, Serialize};
use sim::physics::{BuildError, NoiseParams, PhysicsError, PhysicsRobot, Truth};
use world::{Circuit, WorldError};

use crate::robot_run::{
    Core, Limits, NoObserver, Referee, RunEnd, RunError, RunObserver, StartVertex,
};
use crate::scenario::{Scenario, StartPose};
use crate::sweep::RStar;
use crate::Outcome;

/// Edge length used by [`error_model`] when none is given, metres (about one wall of the paper
/// worlds).
pub const REFERENCE_EDGE: f64 = 2.0;

/// Floor of the mapper's path-length σ for the behaviours' lap-to-lap repeatability, metres.
pub const BEHAVIOUR_LENGTH_FLOOR: f64 = 0.03;

/// Floor of the mapper's turn σ for the wall-heading estimate, radians (≈ 1.7°).
pub const BEHAVIOUR_TURN_FLOOR: f64 = 0.03;

/// Settings of a physics run beyond the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsRunParams {
    /// Behaviour settings; `side` is overridden by the scenario's circuit.
    pub behavior: BehaviorParams,
    /// Mapper parameters; `None`: the scenario's, or defaults with [`error_model`] and r*.
    pub mapper: Option<MapperParams>,
    /// Corner events to keep running after a hypothesis is accepted (to see the map go on
    /// agreeing). Default 2.
    pub extra_corners: u32,
    /// Lap limit; `None`: the scenario's `limits.max_laps` (the time limit always applies).
    pub max_laps: Option<u32>,
    /// Largest distance from the robot's true pose at detection to the matched true corner,
    /// metres. Default 0.45 (an interior corner is detected ~0.3 m from its vertex).
    pub match_tolerance: f64,
    /// Trajectory sampling rate, Hz (0: no trajectory). Default 10.
    pub trajectory_hz: f64,
}

impl Default for PhysicsRunParams {
    fn default() -> Self {
        Self {
            behavior: BehaviorParams::default(),
            mapper: None,
            extra_corners: 2,
            max_laps: None,
            match_tolerance: 0.45,
            trajectory_hz: 10.0,
        }
    }
}

/// Why a physics run could not be done.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PhysicsRunError {
    /// The scenario's circuit is not valid.
    #[error("circuit: {0}")]
    World(#[from] WorldError),
    /// The physics back end could not be built.
    #[error("physics: {0}")]
    Build(#[from] BuildError),
    /// The physics back end failed during the run.
    #[error("physics: {0}")]
    Physics(PhysicsError),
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
    /// The run's observer failed (e.g. writing the log).
    #[error("{0}")]
    Observer(crate::robot_run::ObserverError),
}

/// Why the run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// A hypothesis was accepted and the extra corners were travelled.
    Closed,
    /// The lap limit was reached.
    LapLimit,
    /// The scenario's time limit was reached.
    TimeLimit,
    /// The observer stopped the run (e.g. Ctrl-C on `cornerbot run`) before any limit.
    Stopped,
}

/// One corner the behaviours reported, with its ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectedCorner {
    /// The event as given to the mapper (the first one is v_0's and is not given).
    pub event: CornerEvent,
    /// The mapper vertex it became (0 = v_0).
    pub vertex: u32,
    /// Simulated time of the detection (manoeuvre start), seconds.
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

/// The accepted closure with its ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsClosure {
    /// The accepted vertex v_k.
    pub vertex: u32,
    /// Its true corner, if its detection matched one.
    pub true_corner: Option<usize>,
    /// Bel({H_k}) at acceptance.
    pub belief: f64,
    /// The vertex at which the decision was taken.
    pub at_vertex: u32,
    /// Simulated time of the decision, seconds.
    pub time_s: f64,
    /// True distance travelled by then, metres.
    pub distance_m: f64,
}

/// One trajectory sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Simulated time, seconds.
    pub t: f64,
    /// True pose.
    pub truth: Pose2,
    /// Encoder odometry, expressed in the world frame from the true start pose.
    pub odometry: Pose2,
    /// The behaviour's phase.
    pub phase: Phase,
}

/// The result of one physics run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsRunResult {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Noise profile name.
    pub noise: String,
    /// How the loop closing ended.
    pub outcome: Outcome,
    /// Why the run ended.
    pub end: EndReason,
    /// The accepted closure.
    pub accepted: Option<PhysicsClosure>,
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
    /// Times the chassis began touching a wall.
    pub wall_contacts: u64,
    /// Time spent touching walls, seconds.
    pub contact_time_s: f64,
    /// Simulated time at the end, seconds.
    pub time_s: f64,
    /// True distance travelled, metres.
    pub distance_m: f64,
    /// Sensor frames processed.
    pub frames: u64,
    /// The mapper's error model.
    pub mapper_model: OdometryModel,
    /// r* used, metres (`None` if no corner was reached, so no mapper was made).
    pub r_star: Option<f64>,
    /// Trajectory samples.
    pub trajectory: Vec<TrajectoryPoint>,
}

/// The mapper's error model for a noise profile (see the module docs), for edges of typical
/// length `edge` metres (the run uses the RMS wall length of the circuit: the testbed knows the
/// world, as it does for r*).
///
/// The mapper's model has σ ∝ the measurement plus a floor; the physics profiles have errors that
/// grow with √distance (slip) and, for turns, with the edge length (a heading *drift*). Both are
/// evaluated at `edge`:
/// - Length: `σ_ℓ/ℓ = √((σ%/100)² + s_w²/2 + k²/(2·edge))` — the paper's proportional term; the
///   two wheels' independent radius errors `s_w` average over the axle midpoint; the slip random
///   walk (`k √d` per wheel) as a proportion at `edge`. Floor [`BEHAVIOUR_LENGTH_FLOOR`].
/// - Turn: `σ_θ/|Δθ| = √((σ%/100)² + s_b²)` (the common scale applies to turns too; a wheel-base
///   error `s_b` scales every turn). Floor, in quadrature: [`BEHAVIOUR_TURN_FLOOR`], the heading
///   drift of the wheels' radius mismatch over a travel `d` (`√2·s_w·d / base`) and of slip
///   (`√(2·d)·k / base`), and the wheel-base error at a 90° turn (`s_b·π/2`: the mapper takes
///   the larger of the proportional σ and the floor, not their sum, so the floor carries it).
///   `d` is the travel whose drift reaches the event, one per corner kind ([`DriftDistances`]):
///   the whole edge without the behaviours' drift correction, a few decimetres with it
///   ([`DriftDistances::of`]). At an interior corner `d` also counts each
///   wheel's travel in a 90° in-place turn (`base·π/4`), where slip turns the heading too.
#[must_use]
pub fn error_model(
    noise: &NoiseParams,
    wheel_base: f64,
    edge: f64,
    drift: DriftDistances,
) -> OdometryModel {
    let edge = if edge.is_finite() && edge > 0.0 {
        edge
    } else {
        REFERENCE_EDGE
    };
    let travel = |d: f64| if d.is_finite() && d >= 0.0 { d } else { edge };
    let c = noise.distance_sigma_percent / 100.0;
    let sigma_length =
        (c * c + 0.5 * noise.wheel_scale_sigma.powi(2) + noise.slip_sigma.powi(2) / (2.0 * edge))
            .sqrt();
    let sigma_turn = (c * c + noise.base_scale_sigma.powi(2)).sqrt();
    let floor = |d: f64| {
        let radius_drift = std::f64::consts::SQRT_2 * noise.wheel_scale_sigma * d / wheel_base;
        let slip_drift = (2.0 * d).sqrt() * noise.slip_sigma / wheel_base;
        let base = noise.base_scale_sigma * std::f64::consts::FRAC_PI_2;
        (BEHAVIOUR_TURN_FLOOR.powi(2) + radius_drift.powi(2) + slip_drift.powi(2) + base.powi(2))
            .sqrt()
    };
    let spin = wheel_base * std::f64::consts::FRAC_PI_4;
    OdometryModel {
        // The mapper needs σ̂ > 0 (eq. 7): keep a tiny proportional term for the ideal profile.
        sigma_length: sigma_length.max(1e-3),
        sigma_turn,
        sigma_length_floor: BEHAVIOUR_LENGTH_FLOOR,
        sigma_turn_floor: floor(travel(drift.interior) + spin),
        sigma_turn_floor_exterior: Some(floor(travel(drift.exterior))),
    }
}

/// The travel whose odometry heading drift reaches a corner's heading change, per corner kind,
/// metres (see [`error_model`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftDistances {
    /// At an interior corner (the in-place turn not included).
    pub interior: f64,
    /// At an exterior corner.
    pub exterior: f64,
}

impl DriftDistances {
    /// The same travel `d` at both kinds of corner (e.g. the whole edge).
    #[must_use]
    pub fn both(d: f64) -> Self {
        Self {
            interior: d,
            exterior: d,
        }
    }

    /// What the behaviours with `params` leave uncorrected
    /// (`BehaviorParams::uncorrected_drift_distance`), or the whole `edge` without drift
    /// correction.
    #[must_use]
    pub fn of(params: &BehaviorParams, edge: f64) -> Self {
        Self {
            interior: params
                .uncorrected_drift_distance(CornerKind::Interior)
                .unwrap_or(edge),
            exterior: params
                .uncorrected_drift_distance(CornerKind::Exterior)
                .unwrap_or(edge),
        }
    }
}

/// Root mean square of the circuit's wall lengths, metres.
#[must_use]
pub fn rms_edge(circuit: &Circuit) -> f64 {
    if circuit.corners.is_empty() {
        return REFERENCE_EDGE;
    }
    let sum: f64 = circuit.corners.iter().map(|c| c.edge_in * c.edge_in).sum();
    (sum / circuit.corners.len() as f64).sqrt()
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
}

impl Matcher<'_> {
    /// (true corner, distance, duplicate, missed before).
    fn matched(
        &mut self,
        kind: CornerKind,
        pose: Pose2,
    ) -> (Option<usize>, Option<f64>, bool, u32) {
        self.score.detected += 1;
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
                let advance = (j as u64 + n - last % n) % n;
                if advance == 0 {
                    (true, 0)
                } else {
                    self.last = Some(last + advance);
                    (false, (advance - 1) as u32)
                }
            }
        };
        if duplicate {
            self.score.spurious += 1;
        } else {
            self.score.correct += 1;
            self.score.missed += missed;
        }
        (Some(j), Some(d), duplicate, missed)
    }
}

/// The physics runner's scoring, hooked into the shared loop ([`crate::robot_run`]).
struct PhysicsReferee<'a> {
    matcher: Matcher<'a>,
    circuit: &'a Circuit,
    n: usize,
    explicit_mapper: Option<MapperParams>,
    /// The scenario's mapper settings, and whether it gives `odometry` and `r_star` itself (if
    /// not, the derived ones are kept).
    scenario_mapper: Option<(MapperParams, bool, bool)>,
    model: OdometryModel,
    max_laps: Option<u32>,
    start: Pose2,
    trajectory_hz: f64,
    corners: Vec<DetectedCorner>,
    detection: Option<(f64, Pose2)>,
    last_event_path: f64,
    accepted_at: Option<(f64, f64)>,
    trajectory: Vec<TrajectoryPoint>,
    next_sample: f64,
}

impl Referee<PhysicsRobot> for PhysicsReferee<'_> {
    fn truth(&mut self, robot: &PhysicsRobot) -> Option<Truth> {
        Some(robot.truth())
    }

    fn corner(&mut self, event: &CornerEvent, travel: f64, truth: Option<&Truth>) {
        let Some(truth) = truth else { return };
        let (detected_at_s, true_pose) =
            self.detection.take().unwrap_or((truth.time_s, truth.pose));
        let (true_corner, match_distance, duplicate, missed_before) =
            self.matcher.matched(event.kind, true_pose);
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
        if let Some(p) = &self.explicit_mapper {
            return p.clone();
        }
        let mut p = MapperParams {
            odometry: self.model,
            ..MapperParams::default()
        };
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
        match &self.scenario_mapper {
            None => p,
            // The file's settings, over the derived error model and r* unless it gives them.
            Some((m, odometry, r_star)) => MapperParams {
                odometry: if *odometry { m.odometry } else { p.odometry },
                r_star: if *r_star { m.r_star } else { p.r_star },
                ..m.clone()
            },
        }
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
            self.next_sample += 1.0 / self.trajectory_hz;
        }
        if step.detected.is_some() {
            self.detection = Some((truth.time_s, truth.pose));
        }
    }
}

/// Run one scenario end to end. See the [module docs](self).
pub fn run_physics(
    scenario: &Scenario,
    params: &PhysicsRunParams,
) -> Result<PhysicsRunResult, PhysicsRunError> {
    run_physics_observed(scenario, params, &mut NoObserver)
}

/// The behaviour parameters a physics run of `scenario` uses: the scenario's own if it sets
/// any, else `params`, with the side of the scenario's circuit.
#[must_use]
pub fn scenario_behavior(scenario: &Scenario, params: &BehaviorParams) -> BehaviorParams {
    let params = scenario.behavior.as_ref().unwrap_or(params);
    BehaviorParams {
        side: match scenario.circuit.side {
            world::Side::Left => Side::Left,
            world::Side::Right => Side::Right,
        },
        ..*params
    }
}

/// [`run_physics`] with an observer that sees every frame, corner and mapper event (with ground
/// truth), e.g. a [`crate::record::RunRecorder`]. The observer does not change the result.
pub fn run_physics_observed(
    scenario: &Scenario,
    params: &PhysicsRunParams,
    observer: &mut dyn RunObserver,
) -> Result<PhysicsRunResult, PhysicsRunError> {
    if !(params.match_tolerance.is_finite() && params.match_tolerance > 0.0) {
        return Err(PhysicsRunError::Params {
            field: "match_tolerance",
            reason: format!(
                "must be a positive number of metres, got {}",
                params.match_tolerance
            ),
        });
    }
    if !(params.trajectory_hz.is_finite() && params.trajectory_hz >= 0.0) {
        return Err(PhysicsRunError::Params {
            field: "trajectory_hz",
            reason: format!("must be a number >= 0, got {}", params.trajectory_hz),
        });
    }
    let circuit = scenario.world.circuit(&scenario.circuit)?;
    let n = circuit.corners.len();
    let mut robot: PhysicsRobot = scenario.physics_robot()?;
    let behavior = scenario_behavior(scenario, &params.behavior);
    let mut core = Core::new(
        &scenario.robot,
        behavior,
        StartVertex::FirstCorner,
        Some(params.extra_corners),
    )?;
    let noise = scenario.noise.params();
    let edge = rms_edge(&circuit);
    let model = error_model(
        &noise,
        scenario.robot.wheels.base,
        edge,
        DriftDistances::of(&behavior, edge),
    );

    let mut referee = PhysicsReferee {
        matcher: Matcher {
            circuit: &circuit,
            tolerance: params.match_tolerance,
            // With the automatic start the robot leaves corner 0: misses count from there.
            last: matches!(scenario.start_rule, StartPose::Auto { .. }).then_some(0),
            score: DetectionScore::default(),
        },
        circuit: &circuit,
        n,
        explicit_mapper: params.mapper.clone(),
        scenario_mapper: scenario.mapper.clone().map(|m| {
            (
                m,
                scenario.mapper_sets("odometry"),
                scenario.mapper_sets("r_star"),
            )
        }),
        model,
        max_laps: params.max_laps.or(scenario.limits.max_laps),
        start: scenario.start,
        trajectory_hz: params.trajectory_hz,
        corners: Vec::new(),
        detection: None,
        last_event_path: 0.0,
        accepted_at: None,
        trajectory: Vec::new(),
        next_sample: 0.0,
    };
    let end = match core.drive(&mut robot, &mut referee, Limits::default(), observer) {
        Ok(RunEnd::Closed) => EndReason::Closed,
        Ok(RunEnd::LapLimit) => EndReason::LapLimit,
        Ok(RunEnd::Stopped) => EndReason::Stopped,
        // The physics back end ends its stream at the scenario's time limit.
        Ok(_) => EndReason::TimeLimit,
        Err(RunError::Robot(e)) => return Err(PhysicsRunError::Physics(e)),
        Err(RunError::Behavior(e)) => return Err(PhysicsRunError::Behavior(e)),
        Err(RunError::Mapper(e)) => return Err(PhysicsRunError::Mapper(e)),
        Err(RunError::Params { field, reason }) => {
            return Err(PhysicsRunError::Params { field, reason })
        }
        Err(RunError::Observer(e)) => return Err(PhysicsRunError::Observer(e)),
    };

    let truth = robot.truth();
    let PhysicsReferee {
        matcher,
        corners,
        accepted_at,
        trajectory,
        ..
    } = referee;
    let truth_of = |v: u32| corners.get(v as usize).and_then(|c| c.true_corner);
    let start_corner = corners.first().and_then(|c| c.true_corner);
    let (accepted, made, correct_made) = match &core.mapper {
        Some(m) => {
            let accepted = m.accepted().map(|a| {
                let (time_s, distance_m) = accepted_at.unwrap_or((truth.time_s, truth.path_length));
                PhysicsClosure {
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
    let mapper_params_used = core.mapper_start.as_ref().map(|s| &s.params);

    Ok(PhysicsRunResult {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        noise: scenario.noise.name(),
        outcome,
        end,
        accepted,
        start_corner,
        hypotheses_made: made,
        correct_made,
        corners_per_lap: n as u32,
        laps,
        edges: edge_errors(&corners, &circuit),
        corners,
        detection: score,
        wall_contacts: truth.contact_count,
        contact_time_s: truth.contact_time_s,
        time_s: truth.time_s,
        distance_m: truth.path_length,
        frames: core.frames,
        mapper_model: mapper_params_used.map_or(model, |p| p.odometry),
        r_star: mapper_params_used.map(|p| p.r_star),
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

#[cfg(test)]
mod tests {
    use super::*;
    use sim::physics::NoiseProfile;

    #[test]
    fn the_turn_floors_follow_the_corner_kind() {
        let behavior = BehaviorParams::default();
        let drift = DriftDistances::of(&behavior, 3.0);
        let model = |profile: NoiseProfile| error_model(&profile.params(), 0.15, 3.0, drift);
        // No noise: only the wall-heading estimate's floor, the same at both kinds.
        let ideal = model(NoiseProfile::Ideal);
        assert_eq!(ideal.sigma_turn_floor, BEHAVIOUR_TURN_FLOOR);
        assert_eq!(ideal.sigma_turn_floor_exterior, Some(BEHAVIOUR_TURN_FLOOR));
        // Slip: the arc leaves more travel unmeasured than the in-place turn.
        for profile in [NoiseProfile::HardFloor, NoiseProfile::Carpet] {
            let m = model(profile);
            let ext = m.sigma_turn_floor_exterior.unwrap();
            assert!(ext > m.sigma_turn_floor, "{profile:?}: {m:?}");
            // Never below the wheel-base error at a right angle.
            let base = profile.params().base_scale_sigma * std::f64::consts::FRAC_PI_2;
            assert!(m.sigma_turn_floor > base, "{profile:?}: {m:?}");
        }
        // Without drift correction the whole edge drifts, at both kinds.
        let plain = BehaviorParams {
            drift_correction: false,
            ..behavior
        };
        assert_eq!(DriftDistances::of(&plain, 3.0), DriftDistances::both(3.0));
    }
}
