//! One physics run wired end to end: a [`Scenario`] → the rapier2d [`PhysicsRobot`] → the
//! behaviours ([`behaviors::WallFollower`]) → the [`mapper::Mapper`], until the loop is closed (plus a
//! margin of extra corners) or a limit is reached; then scored against the world's ground truth.
//!
//! The loop and its scoring are those every back end that knows its ground truth gets,
//! [`crate::scored_run::run_scored`] (over the shared loop, [`crate::robot_run`]); this module
//! adds what the physics back end's scenario decides: the robot and its start, the mapper's error
//! model from the noise profile, the lap limit. An observer ([`run_physics_observed`], e.g.
//! [`crate::record::RunRecorder`]) sees the run without changing it.
//!
//! # The start vertex
//! The robot starts on a wall, not at a corner, so the first edge it measures is partial and would
//! not match its later measurements. As in the paper ("the robot starts at a corner and knows its
//! kind"), the first corner the behaviours report is taken as the start vertex `v_0`: the mapper
//! is created there with that corner's detected kind and fed every later corner event. With the
//! scenario's `Auto` start this is normally circuit corner 1.
//!
//! # Scoring
//! As [`crate::scored_run`] says (corner precision and recall, odometry error per edge against
//! `Truth::path_length`, loop outcome), with [`PhysicsRunParams::match_tolerance`].
//!
//! # The mapper's error model
//! Unless the scenario or the run parameters set mapper parameters, the mapper is given the error
//! model of the scenario's noise profile ([`error_model`]): the paper's σ% directly, plus the
//! systematic and slip terms of the realistic profiles folded into a proportional σ at a reference
//! edge of [`REFERENCE_EDGE`] metres, with floors for what the behaviours add (where a manoeuvre
//! ends varies by a centimetre or two from lap to lap; the wall-heading estimate by about a
//! degree). r* is half the distance from the start corner to the nearest other corner of its kind
//! (as the sweeps do, [`crate::sweep::RStar`]).

use behaviors::{BehaviorParams, Side};
use hal::CornerKind;
use mapper::{MapperParams, OdometryModel};
use serde::{Deserialize, Serialize};
use sim::physics::{BuildError, NoiseParams, PhysicsError, PhysicsRobot};
use world::{Circuit, WorldError};

use crate::robot_run::{NoObserver, RunEnd, RunError, RunObserver};
use crate::scenario::{Scenario, StartPose};
use crate::scored_run::{run_scored, ScoredRunParams, ScoredWorld};
use crate::Outcome;

/// The scoring types, defined with the scoring ([`crate::scored_run`]).
pub use crate::scored_run::{
    DetectedCorner, DetectionScore, EdgeErrors, ScoredClosure, TrajectoryPoint,
};

/// The accepted closure of a physics run, with its ground truth.
pub type PhysicsClosure = ScoredClosure;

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
    /// metres, at least: a behaviour that detects corners farther out widens it
    /// ([`crate::scored_run::match_tolerance`]). Default 0.45 (an interior corner is detected
    /// ~0.3 m from its vertex).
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
    /// Every mapper parameter the run used (α, β, the variant's readings, the frame limit …;
    /// `mapper_model` and `r_star` among them), as in a scenario's `mapper:` section; `None` if
    /// no corner was reached. With `behavior` and `software_version`, a result can be traced to
    /// its settings without its log.
    #[serde(default)]
    pub mapper: Option<MapperParams>,
    /// The behaviour parameters the run used (the scenario's `behavior:` section over the
    /// defaults, `side` the circuit's).
    #[serde(default)]
    pub behavior: BehaviorParams,
    /// The distance from the wall the robot started at, metres, when the scenario's `Auto`
    /// start gives one that differs from `behavior.follow_distance` (the robot then starts off
    /// the line it follows); `None` otherwise (an `Auto` start without its own is the
    /// behaviour's, a `Pose` start has none).
    #[serde(default)]
    pub start_follow_distance: Option<f64>,
    /// The cornerbot version that made the result.
    #[serde(default)]
    pub software_version: String,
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

/// The distance from the wall a run of `scenario` with the behaviour `behavior` starts at,
/// metres, when its `Auto` start gives one that differs from `behavior.follow_distance` (it
/// starts off the line it follows); `None` otherwise: an `Auto` start without its own starts at
/// the behaviour's, a `Pose` start is explicit.
#[must_use]
pub fn start_follow_distance(scenario: &Scenario, behavior: &BehaviorParams) -> Option<f64> {
    match scenario.start_rule {
        StartPose::Auto {
            follow_distance, ..
        } if follow_distance != behavior.follow_distance => Some(follow_distance),
        _ => None,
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
    let mut robot: PhysicsRobot = scenario.physics_robot()?;
    let behavior = scenario_behavior(scenario, &params.behavior);
    let noise = scenario.noise.params();
    let edge = rms_edge(&circuit);
    let model = error_model(
        &noise,
        scenario.robot.wheels.base,
        edge,
        DriftDistances::of(&behavior, edge),
    );
    // Which mapper parameters, and whether r* comes from the world (module docs).
    let (mapper, r_star_from_world) = match (&params.mapper, &scenario.mapper) {
        (Some(p), _) => (p.clone(), false),
        (None, None) => (
            MapperParams {
                odometry: model,
                ..MapperParams::default()
            },
            true,
        ),
        // The file's settings, over the derived error model and r* unless it gives them.
        (None, Some(m)) => {
            let r_star = scenario.mapper_sets("r_star");
            let p = MapperParams {
                odometry: if scenario.mapper_sets("odometry") {
                    m.odometry
                } else {
                    model
                },
                r_star: if r_star {
                    m.r_star
                } else {
                    MapperParams::default().r_star
                },
                ..m.clone()
            };
            (p, !r_star)
        }
    };
    let world = ScoredWorld {
        circuit,
        start: scenario.start,
        // With the automatic start the robot leaves corner 0: misses count from there.
        leaves_corner_0: matches!(scenario.start_rule, StartPose::Auto { .. }),
    };
    let run = ScoredRunParams {
        behavior,
        mapper,
        r_star_from_world,
        extra_corners: params.extra_corners,
        max_laps: params.max_laps.or(scenario.limits.max_laps),
        max_time_s: None,
        max_frames: None,
        match_tolerance: params.match_tolerance,
        trajectory_hz: params.trajectory_hz,
    };
    let scored = match run_scored(&mut robot, &scenario.robot, &world, &run, observer) {
        Ok(r) => r,
        Err(RunError::Robot(e)) => return Err(PhysicsRunError::Physics(e)),
        Err(RunError::Behavior(e)) => return Err(PhysicsRunError::Behavior(e)),
        Err(RunError::Mapper(e)) => return Err(PhysicsRunError::Mapper(e)),
        Err(RunError::Params { field, reason }) => {
            return Err(PhysicsRunError::Params { field, reason })
        }
        Err(RunError::Observer(e)) => return Err(PhysicsRunError::Observer(e)),
    };
    let end = match scored.end {
        RunEnd::Closed => EndReason::Closed,
        RunEnd::LapLimit => EndReason::LapLimit,
        RunEnd::Stopped => EndReason::Stopped,
        // The physics back end ends its stream at the scenario's time limit.
        _ => EndReason::TimeLimit,
    };
    let mapper_params_used = scored.mapper.as_ref().map(|s| &s.params);
    let start_follow_distance = start_follow_distance(scenario, &behavior);

    Ok(PhysicsRunResult {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        noise: scenario.noise.name(),
        outcome: scored.outcome,
        end,
        accepted: scored.accepted,
        start_corner: scored.start_corner,
        hypotheses_made: scored.hypotheses_made,
        correct_made: scored.correct_made,
        corners_per_lap: scored.corners_per_lap,
        laps: scored.laps,
        corners: scored.corners,
        detection: scored.detection,
        edges: scored.edges,
        wall_contacts: scored.wall_contacts,
        contact_time_s: scored.contact_time_s,
        time_s: scored.time_s,
        distance_m: scored.distance_m,
        frames: scored.frames,
        mapper_model: mapper_params_used.map_or(model, |p| p.odometry),
        r_star: mapper_params_used.map(|p| p.r_star),
        mapper: mapper_params_used.cloned(),
        behavior,
        start_follow_distance,
        software_version: env!("CARGO_PKG_VERSION").into(),
        trajectory: scored.trajectory,
    })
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
