//! Scenario files: one physics run described in RON — which world, which robot, which noise, which
//! seed, how long — read in two phases (ripgrep style): [`ScenarioFile`] mirrors the file, and
//! [`Scenario::from_ron_str`] validates it into a [`Scenario`] holding the loaded world, robot
//! description, noise, seed, limits and start pose. Every failure names the file, the line and
//! column, and the reason.
//!
//! # Format
//! ```ron
//! Scenario(
//!     name: "corridor",                       // optional, default: the world's name
//!     description: "…",                       // optional
//!     world: File("../paper/w5-corridor-loop.ron"),   // required; or Inline(World(name: …, boundary: […]))
//!     robot: "assets/robots/paper.ron",       // optional, this is the default
//!     noise: HardFloor,                       // required: Ideal | Paper(sigma_percent: 8.0) | HardFloor
//!                                             //   | Carpet | Custom((slip_sigma: 0.01, …))
//!     seed: 1,                                // optional, default 0
//!     limits: (max_time_s: 1800.0, max_laps: 3),  // optional, defaults 600 s, no lap limit
//!     physics: (physics_hz: 100, frame_period_us: 20000), // optional, these are the defaults
//!     circuit: (wall: Boundary, corner: 0, side: Right), // optional, default: the world's
//!     start: Auto(follow_distance: 0.20, setback: 0.25),  // optional, or Pose(x:, y:, heading_deg:)
//!                                             //   (follow_distance left out: the behaviour's)
//!     mapper: (alpha: 0.99),                  // optional mapper parameters
//!     behavior: (drift_correction: false),    // optional behaviour parameters (`side` is the
//!                                             //   circuit's, whatever is written here)
//! )
//! ```
//! Fields that may be left unset (`name`, `robot`, `circuit`, `mapper`, `behavior`,
//! `limits.max_laps`) need no `Some(…)` (RON's `implicit_some` is on; `Some(…)` is accepted
//! too); the others with a default (`seed`, `limits`, `physics`, `start`) take the plain value.
//! Windows line endings and a leading UTF-8 byte order mark are accepted.
//!
//! # Fields of the sections
//! The scenario and every section reject unknown fields, and a field left out of a section keeps
//! its default. Units: metres, seconds, degrees where the name says `_deg`.
//! - `limits: (…)`: `max_time_s` (simulated seconds, > 0, default 600) and `max_laps` (> 0,
//!   default none). `max_time_s` must give at least one sensor frame and at most
//!   [`sim::physics::MAX_FRAMES`] (5·10^7: 10^6 s at 50 Hz, a log of about 39 GB) and
//!   [`sim::physics::MAX_STEPS`] physics steps (10^9: 10^6 s at 1 kHz), so that a typo cannot
//!   mean hours of work and a log that fills the disk.
//! - `physics: (…)`: `physics_hz` (physics steps per second, ≥ 100, dividing 1 000 000 µs,
//!   default 100) and `frame_period_us` (time between sensor frames, µs, a whole number of physics
//!   steps within 1000…255000 (the board's 1–255 ms), default 20000: 50 Hz frames).
//! - `circuit: (…)`: `wall` (`Boundary`, or `Island(i)`), `corner` (index of the start vertex
//!   on that wall), `side` (`Left` or `Right`: which side of the robot the followed wall is on); see
//!   `crates/world/FORMAT.md`.
//! - `start:` `Auto(follow_distance: m, setback: m)` (both > 0, each may be left out: then
//!   `follow_distance` is the behaviour's, `behavior: (follow_distance: …)` or its default 0.20,
//!   and `setback` 0.25) or `Pose(x: m, y: m, heading_deg: degrees counter-clockwise from +x,
//!   within ±360)`.
//! - `noise: Custom((…))` ([`sim::physics::NoiseParams`], `crates/sim/src/physics/noise.rs`):
//!   `wheel_scale_sigma`, `base_scale_sigma`, `slip_sigma`, `distance_sigma_percent`,
//!   `sensor_voltage_sigma`, `sensor_gain_sigma` (each ≥ 0, default 0) and
//!   `scale_resample_distance` (> 0, default 2 m). The named profiles' values are in that file.
//!   A profile so noisy that the mapper's error model derived from it is out of the mapper's
//!   range (e.g. a turn σ over 10 rad) is refused at `noise`.
//! - `mapper: (…)` ([`MapperParams`], `crates/mapper/src/params.rs`): `alpha`, `beta`, `r_star`,
//!   `odometry`, `eta` (`paper`, `renormalised`), `dof` (`n`, `n_minus_one`), `bpa`
//!   (`mass_conserving`, `printed`), `max_frame`, `nth_lap`. E.g. the variant
//!   `printed-bpa-n-minus-1` is `mapper: (bpa: printed, dof: n_minus_one)`. JSON outputs (logs,
//!   traces, sweeps) spell these two `n-minus-one` and `mass-conserving`; both spellings are read.
//! - `behavior: (…)` ([`BehaviorParams`], `crates/behaviors/src/params.rs`, each field with its
//!   default and meaning): `follow_distance`, `speed`, `approach_speed`, … `drift_correction`,
//!   `arc_split`. Besides each field's range, settings that cannot work on the scenario's robot
//!   are refused ([`BehaviorParams::check_for_robot`]): `interior_distance` must exceed
//!   `follow_distance` (raise the two together), and the diagonal ranger must see the followed
//!   wall nearer than `lost_reading` (with the paper robot, `follow_distance` below 0.368 m). The
//!   defaults are tuned at 0.20 m; at 0.30 m and beyond some worlds detect spurious corners.
//!
//! # Mapper settings
//! `mapper: (…)` changes only the fields it gives; the rest keep their library defaults. A
//! physics run derives the mapper's error model (`odometry`) from the noise profile and r* from
//! the world; those stay derived unless the section gives `odometry` (then taken whole, every
//! field not given at its default) or `r_star`.
//!
//! [`Scenario::with_mapper_overrides`] (the `--mapper KEY=VALUE`, `--beta`, … options of `run`,
//! `compare` and `sweep --physics`) changes fields over that section as if the file gave them,
//! so a study of β needs no copies of the scenario files. `odometry.*` can be changed this way
//! only where the file gives `odometry`: elsewhere the error model is derived per run.
//!
//! # Where referenced files are looked for
//! A relative `world: File(…)` or `robot:` path is tried relative to the scenario file's
//! directory first, then relative to each of that directory's parents in turn, nearest first
//! (so the default `assets/robots/paper.ron` is found at the workspace root from
//! `scenarios/physics/`). Absolute paths are taken as they are. A path found nowhere is an error
//! that lists where it was looked for. A scenario kept outside the checkout must therefore name
//! its robot (e.g. by absolute path), or the default is not found.
//!
//! # Start pose
//! `Auto` (the default) puts the robot on the wall leaving the circuit's start vertex, `setback`
//! metres past the vertex, `follow_distance` metres (axle midpoint to wall) from the wall on the
//! free side, heading along it ([`sim::physics::default_start_pose`]). `Pose` gives it
//! explicitly. Either way the chassis must lie in free space, clear of every wall. An `Auto`
//! start that is not (an acute start corner, a wall shorter than the chassis) is refused naming
//! the wall it overlaps, the start corner's angle, and the nearest setback that clears it, or
//! that none does.
//!
//! # What a world asks of the robot
//! A scenario that loads may still ask what the physics robot cannot do: corners outside the
//! angles its behaviours detect (a hexagon's 120°, a 30° wedge), or a lap longer than
//! `max_time_s` allows, or a robot the behaviour settings do not suit (side rangers reading the
//! wall inside their fold-back, a chassis that strikes it turning in place, diagonals that see
//! the wall ahead before the corner is detected: `docs/own-robot.md`).
//! [`crate::world_check::scenario_warnings`] says so, and the `cornerbot`
//! commands print it when they load the scenario, before any run.
//!
//! Unless `Auto` gives its own `follow_distance`, the robot starts at the distance its
//! behaviour follows the wall at (`behavior: (follow_distance: …)`, else 0.20 m), so a scenario
//! that moves the robot off the wall moves its start with it. One that gives both, different, is
//! accepted (it starts off its line and converges to it, e.g. to study that), and its run says
//! so: [`crate::physics_run::PhysicsRunResult::start_follow_distance`] (`result.json`).

use std::fmt;
use std::path::{Path, PathBuf};

use behaviors::BehaviorParams;
use hal::source::{shown, Location, Seg, SourceError};
use hal::{Pose2, RobotSpec};
use mapper::MapperParams;
use ron::value::RawValue;
use serde::{Deserialize, Serialize};
use sim::physics::{
    default_start_pose, start_blocked, BuildError, NoiseProfile, PhysicsConfig, PhysicsRobot,
};
use world::{StartSpec, World, WorldError};

use crate::mapper_overrides::OverrideError;

/// The robot description used when a scenario names none.
pub const DEFAULT_ROBOT: &str = "assets/robots/paper.ron";

/// Where the world comes from.
#[derive(Debug, Deserialize)]
pub enum WorldSource<'a> {
    /// A world file, relative to the scenario file (see the module docs for the search rule).
    File(PathBuf),
    /// A world written inline, in the world file format.
    #[serde(borrow)]
    Inline(&'a RawValue),
}

/// Run limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Simulated time after which the run ends, seconds (> 0).
    pub max_time_s: f64,
    /// Laps of the circuit after which the run ends (> 0); `None`: no lap limit. Enforced by
    /// the runner, which knows the ground truth.
    pub max_laps: Option<u32>,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_time_s: 600.0,
            max_laps: None,
        }
    }
}

/// Physics timing.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsTiming {
    /// Physics steps per second (≥ 100, dividing 1 000 000 µs).
    pub physics_hz: u32,
    /// Time between sensor frames, microseconds (a whole number of physics steps).
    pub frame_period_us: u32,
}

impl Default for PhysicsTiming {
    fn default() -> Self {
        let d = PhysicsConfig::default();
        Self {
            physics_hz: d.physics_hz,
            frame_period_us: d.frame_period_us,
        }
    }
}

/// How the start pose is chosen, its follow distance resolved ([`Scenario::start_rule`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum StartPose {
    /// Near the circuit's start vertex, following the wall (see the module docs).
    Auto {
        /// Axle midpoint to the followed wall, metres (> 0).
        follow_distance: f64,
        /// Distance past the start vertex along the wall, metres (> 0).
        setback: f64,
    },
    /// An explicit pose.
    Pose {
        /// x of the axle midpoint, metres.
        x: f64,
        /// y of the axle midpoint, metres.
        y: f64,
        /// Heading, degrees counter-clockwise from +x.
        heading_deg: f64,
    },
}

/// The `start:` field as written ([`ScenarioFile::start`]): [`StartPose`], but `Auto`'s
/// `follow_distance` may be left out, and then is the behaviour's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
// A misspelt field (`setbak`) would otherwise be dropped silently and its default used.
#[serde(deny_unknown_fields)]
pub enum StartRule {
    /// As [`StartPose::Auto`]; `follow_distance: None`: the behaviour's `follow_distance` (the
    /// scenario's `behavior:` section, else its default, 0.20 m).
    Auto {
        /// Axle midpoint to the followed wall, metres (> 0), if given.
        #[serde(default)]
        follow_distance: Option<f64>,
        /// Distance past the start vertex along the wall, metres (> 0).
        #[serde(default = "default_setback")]
        setback: f64,
    },
    /// As [`StartPose::Pose`].
    Pose {
        /// x of the axle midpoint, metres.
        x: f64,
        /// y of the axle midpoint, metres.
        y: f64,
        /// Heading, degrees counter-clockwise from +x.
        heading_deg: f64,
    },
}

impl StartRule {
    /// The rule with `Auto`'s follow distance filled in from the behaviour's, `behavior_follow`
    /// metres, when the file leaves it out.
    #[must_use]
    pub fn resolve(self, behavior_follow: f64) -> StartPose {
        match self {
            StartRule::Auto {
                follow_distance,
                setback,
            } => StartPose::Auto {
                follow_distance: follow_distance.unwrap_or(behavior_follow),
                setback,
            },
            StartRule::Pose { x, y, heading_deg } => StartPose::Pose { x, y, heading_deg },
        }
    }
}

fn default_setback() -> f64 {
    0.25
}

impl Default for StartRule {
    fn default() -> Self {
        StartRule::Auto {
            follow_distance: None,
            setback: default_setback(),
        }
    }
}

/// The scenario file as written (phase one).
#[derive(Debug, Deserialize)]
#[serde(rename = "Scenario", deny_unknown_fields)]
pub struct ScenarioFile<'a> {
    /// Name; default: the world's.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// The world.
    #[serde(borrow)]
    pub world: WorldSource<'a>,
    /// Robot description file; default [`DEFAULT_ROBOT`].
    #[serde(default)]
    pub robot: Option<PathBuf>,
    /// Noise profile or inline parameters.
    pub noise: NoiseProfile,
    /// Seed of the run's random generator.
    #[serde(default)]
    pub seed: u64,
    /// Run limits.
    #[serde(default)]
    pub limits: Limits,
    /// Physics timing.
    #[serde(default)]
    pub physics: PhysicsTiming,
    /// The wall loop followed; default: the world's `start`.
    #[serde(default)]
    pub circuit: Option<StartSpec>,
    /// Start pose rule.
    #[serde(default)]
    pub start: StartRule,
    /// Mapper parameters, if the scenario sets any.
    #[serde(default)]
    pub mapper: Option<MapperParams>,
    /// Behaviour parameters, if the scenario sets any.
    #[serde(default)]
    pub behavior: Option<BehaviorParams>,
}

/// A validated scenario (phase two): everything a physics run needs, loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The world.
    pub world: World,
    /// The world file, if the world is not inline.
    pub world_path: Option<PathBuf>,
    /// The wall loop followed.
    pub circuit: StartSpec,
    /// The robot description.
    pub robot: RobotSpec,
    /// Where it was loaded from.
    pub robot_path: PathBuf,
    /// Noise profile.
    pub noise: NoiseProfile,
    /// Seed.
    pub seed: u64,
    /// Run limits.
    pub limits: Limits,
    /// Physics timing.
    pub physics: PhysicsTiming,
    /// How the start pose was asked for; an `Auto` start's `follow_distance` left out of the
    /// file is here the behaviour's (the scenario's `behavior:` section, else its default).
    pub start_rule: StartPose,
    /// The start pose (checked: the chassis is in free space).
    pub start: Pose2,
    /// Mapper parameters, if set. Fields the file leaves out have their library defaults here;
    /// [`Scenario::mapper_sets`] says which the file gave.
    pub mapper: Option<MapperParams>,
    /// The top-level `mapper` fields the file gives (`beta`, `odometry`, …), sorted. A physics
    /// run keeps the error model and r* it derives from the noise profile and the world unless
    /// the file gives `odometry` or `r_star` itself.
    pub mapper_fields: Vec<String>,
    /// Behaviour parameters, if set (they take the place of the run's).
    pub behavior: Option<BehaviorParams>,
}

/// A file and, when known, a place in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Place {
    /// The file as named, as [`shown`] shows it.
    pub file: String,
    /// Line and column.
    pub location: Option<Location>,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some(l) => write!(f, "{}:{l}", self.file),
            None => f.write_str(&self.file),
        }
    }
}

/// Why a scenario did not load.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The scenario file itself: syntax, unknown field, bad value, missing file, blocked start.
    #[error(transparent)]
    Invalid(SourceError),
    /// The world (file or inline) does not load. `at` is the `world` field of the scenario; the
    /// world error names its own file and place.
    #[error("{at}: world: {source}")]
    World {
        /// The scenario's `world` field.
        at: Place,
        /// The world's error.
        source: Box<WorldError>,
    },
    /// The robot description does not load (its error names its own file and place).
    #[error("{at}: robot: {source}")]
    Robot {
        /// The scenario's `robot` field (or the file's start, for the default robot).
        at: Place,
        /// The description's error.
        source: SourceError,
    },
}

/// Find a referenced file by the rule of the module docs; `Err` lists the places tried.
pub fn resolve(base_dir: &Path, path: &Path) -> Result<PathBuf, Vec<PathBuf>> {
    if path.is_absolute() {
        return if path.is_file() {
            Ok(path.to_path_buf())
        } else {
            Err(vec![path.to_path_buf()])
        };
    }
    let base = if base_dir.is_absolute() {
        base_dir.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|cwd| cwd.join(base_dir))
            .unwrap_or_else(|_| base_dir.to_path_buf())
    };
    let mut tried = Vec::new();
    for dir in base.ancestors() {
        let candidate = dir.join(path);
        if candidate.is_file() {
            return Ok(candidate);
        }
        tried.push(candidate);
    }
    Err(tried)
}

fn not_found(what: &str, path: &Path, tried: &[PathBuf]) -> String {
    if let Some(dir) = tried.iter().find(|p| p.is_dir()) {
        return format!(
            "{what} file `{}`: {} is a directory, not a file",
            shown(path),
            shown(dir)
        );
    }
    let first = tried
        .first()
        .map(|p| shown(p).to_string())
        .unwrap_or_default();
    let last = tried
        .last()
        .map(|p| shown(p).to_string())
        .unwrap_or_default();
    if tried.len() > 1 {
        format!(
            "{what} file `{}` not found (looked in {} places, from {first} up to {last})",
            shown(path),
            tried.len()
        )
    } else {
        format!("{what} file `{}` not found ({first})", shown(path))
    }
}

/// The top-level field names of a scenario text's `mapper` section (already parsed once as a
/// scenario, so it is valid RON). Should the untyped parse see it otherwise, every field counts
/// as given: the file's values are then used whole, as they were before fields were told apart.
fn mapper_fields(text: &str) -> Vec<String> {
    let all = || {
        ["odometry", "r_star"]
            .iter()
            .map(|s| (*s).to_owned())
            .collect()
    };
    let Ok(ron::Value::Map(top)) = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str::<ron::Value>(text)
    else {
        return all();
    };
    let key = |v: &ron::Value| match v {
        ron::Value::String(s) => Some(s.clone()),
        _ => None,
    };
    let Some(ron::Value::Map(mapper)) = top
        .iter()
        .find(|(k, _)| key(k).as_deref() == Some("mapper"))
        .map(|(_, v)| v)
    else {
        return all();
    };
    let mut fields: Vec<String> = mapper.keys().filter_map(key).collect();
    fields.sort();
    fields
}

/// Shift a position in an inline world (relative to its text) to the scenario file.
fn shift(pos: &mut world::SourcePos, base: Location) {
    if pos.line == 1 {
        pos.col += base.col - 1;
    }
    pos.line += base.line - 1;
}

/// The largest σ% a run can model: the mapper's error model is σ% of each length and takes at
/// most 10 times the length (`odometry.sigma_length` ≤ 10).
pub const MAX_SIGMA_PERCENT: f64 = 1000.0;

impl Scenario {
    /// Read, parse and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = hal::source::read_text(path)
            .map_err(|e| ScenarioError::Invalid(SourceError::io(path, &e)))?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::from_ron_str(&text, &shown(path).to_string(), dir)
    }

    /// Parse and validate a scenario from text; `origin` names it in errors, referenced files are
    /// looked for from `base_dir` (the scenario file's directory).
    pub fn from_ron_str(
        text: &str,
        origin: &str,
        base_dir: &Path,
    ) -> Result<Scenario, ScenarioError> {
        let text = hal::source::strip_bom(text);
        let file: ScenarioFile<'_> = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| ScenarioError::Invalid(SourceError::from_ron(origin, &e)))?;
        let invalid = |path: &[Seg<'_>], reason: String| {
            ScenarioError::Invalid(SourceError::at_path(origin, text, path, reason))
        };
        let place = |path: &[Seg<'_>]| Place {
            file: origin.to_string(),
            location: hal::source::locate(text, path),
        };

        // World.
        let (world, world_path) = match &file.world {
            WorldSource::File(p) => {
                let found = resolve(base_dir, p).map_err(|tried| {
                    invalid(&[Seg::Field("world")], not_found("world", p, &tried))
                })?;
                let world = World::load(&found).map_err(|source| ScenarioError::World {
                    at: place(&[Seg::Field("world")]),
                    source: Box::new(source),
                })?;
                (world, Some(found))
            }
            WorldSource::Inline(raw) => {
                let inner = raw.get_ron();
                let offset = (inner.as_ptr() as usize).saturating_sub(text.as_ptr() as usize);
                let base = Location::of_offset(text, offset);
                let world = World::from_ron_str(inner, origin).map_err(|mut source| {
                    match &mut source {
                        WorldError::Syntax { pos, .. } => shift(pos, base),
                        WorldError::Invalid { pos: Some(pos), .. } => shift(pos, base),
                        _ => {}
                    }
                    ScenarioError::World {
                        at: place(&[Seg::Field("world")]),
                        source: Box::new(source),
                    }
                })?;
                (world, None)
            }
        };

        // Robot.
        let robot_ref = file
            .robot
            .clone()
            .unwrap_or_else(|| PathBuf::from(DEFAULT_ROBOT));
        let robot_path = resolve(base_dir, &robot_ref).map_err(|tried| {
            let mut why = not_found("robot", &robot_ref, &tried);
            if file.robot.is_none() {
                // The file names no robot, so say where the path came from and the way out.
                let bundled = Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../..")
                    .join(DEFAULT_ROBOT)
                    .canonicalize()
                    .map_or_else(
                        |_| format!("/path/to/cornerbot/{DEFAULT_ROBOT}"),
                        |p| p.display().to_string(),
                    );
                why.push_str(&format!(
                    "; the file gives no `robot:`, so the default was looked for \
                     (name one, e.g. `robot: \"{bundled}\"`)"
                ));
            }
            invalid(&[Seg::Field("robot")], why)
        })?;
        let robot = RobotSpec::load(&robot_path).map_err(|source| ScenarioError::Robot {
            at: place(&[Seg::Field("robot")]),
            source,
        })?;

        // Noise.
        if let Err((field, reason)) = file.noise.params().validate() {
            let field = match file.noise {
                NoiseProfile::Paper { .. } => "sigma_percent",
                _ => field,
            };
            return Err(invalid(&[Seg::Field("noise"), Seg::Field(field)], reason));
        }
        if let NoiseProfile::Paper { sigma_percent } = file.noise {
            if sigma_percent > MAX_SIGMA_PERCENT {
                return Err(invalid(
                    &[Seg::Field("noise"), Seg::Field("sigma_percent")],
                    format!(
                        "must be at most {MAX_SIGMA_PERCENT} (σ = 10 × the length), got {sigma_percent}"
                    ),
                ));
            }
        }

        // Limits and timing.
        let limits = file.limits;
        if !(limits.max_time_s.is_finite() && limits.max_time_s > 0.0) {
            return Err(invalid(
                &[Seg::Field("limits"), Seg::Field("max_time_s")],
                format!(
                    "max_time_s must be a positive number of seconds, got {}",
                    limits.max_time_s
                ),
            ));
        }
        if limits.max_laps == Some(0) {
            return Err(invalid(
                &[Seg::Field("limits"), Seg::Field("max_laps")],
                "max_laps must be at least 1 (or None)".into(),
            ));
        }
        let scenario_config = PhysicsConfig {
            physics_hz: file.physics.physics_hz,
            frame_period_us: file.physics.frame_period_us,
            max_time_s: limits.max_time_s,
            noise: file.noise.params(),
            seed: file.seed,
            ..PhysicsConfig::default()
        };
        if let Err((field, reason)) = scenario_config.validate() {
            // `max_time_s` (its bounds in frames and steps) is the `limits` section's.
            let section = if field == "max_time_s" {
                "limits"
            } else {
                "physics"
            };
            return Err(invalid(&[Seg::Field(section), Seg::Field(field)], reason));
        }

        // Mapper.
        if let Some(m) = &file.mapper {
            m.validate()
                .map_err(|e| invalid(&[Seg::Field("mapper")], e.to_string()))?;
        }

        // Behaviours.
        if let Some(b) = &file.behavior {
            b.validate()
                .map_err(|e| invalid(&[Seg::Field("behavior")], e.to_string()))?;
        }

        // Circuit and start.
        let circuit = file.circuit.unwrap_or(world.start);
        if let Err(e) = world.circuit(&circuit) {
            return Err(if file.circuit.is_some() {
                // The place is this file's `circuit:`; the world error would call it the world's
                // `start`, so give only what is wrong with it.
                let why = match &e {
                    world::WorldError::Invalid { problem, .. } => problem.to_string(),
                    other => other.to_string(),
                };
                invalid(
                    &[Seg::Field("circuit")],
                    format!("{why}, in world `{}`", world.name),
                )
            } else {
                invalid(
                    &[Seg::Field("world")],
                    format!("the world's default circuit: {e}"),
                )
            });
        }
        let start_written = hal::source::find(text, &[Seg::Field("start")]).is_some();
        let start_error = |why: String| {
            if start_written {
                invalid(&[Seg::Field("start")], why)
            } else {
                invalid(&[Seg::Field("world")], format!("default start pose: {why}"))
            }
        };
        // Left out, the start's distance from the wall is the one the behaviour follows at, so
        // that the robot does not begin by steering to another.
        let start_rule = file
            .start
            .resolve(file.behavior.unwrap_or_default().follow_distance);
        let start = match start_rule {
            StartPose::Auto {
                follow_distance,
                setback,
            } => {
                for (name, v) in [("follow_distance", follow_distance), ("setback", setback)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(invalid(
                            &[Seg::Field("start"), Seg::Field(name)],
                            format!("{name} must be a positive number of metres, got {v}"),
                        ));
                    }
                }
                default_start_pose(&world, &circuit, follow_distance, setback)
                    .map_err(|e| start_error(e.to_string()))?
            }
            StartPose::Pose { x, y, heading_deg } => {
                // At 1e300° the heading in radians swamps every turn added to it, and the robot
                // "turns" without its heading changing.
                if heading_deg.abs() > hal::spec::MAX_HEADING_DEG {
                    return Err(invalid(
                        &[Seg::Field("start"), Seg::Field("heading_deg")],
                        format!(
                            "heading_deg must be within ±{} degrees, got {}",
                            hal::spec::MAX_HEADING_DEG,
                            hal::source::num(heading_deg)
                        ),
                    ));
                }
                Pose2::new(x, y, heading_deg.to_radians())
            }
        };
        if let Some(why) = start_blocked(&world, &robot.chassis, start) {
            let why = match start_rule {
                StartPose::Auto {
                    follow_distance,
                    setback,
                } => why + &auto_start_hint(&world, &circuit, &robot, follow_distance, setback),
                StartPose::Pose { .. } => why,
            };
            return Err(start_error(why));
        }

        // Behaviour settings that cannot work on this robot (on the circuit's side), refused
        // here rather than found as a run that never detects a corner.
        {
            let side = match circuit.side {
                world::Side::Left => behaviors::Side::Left,
                world::Side::Right => behaviors::Side::Right,
            };
            let behavior = BehaviorParams {
                side,
                ..file.behavior.unwrap_or_default()
            };
            if let Err(e) = behavior.check_for_robot(&robot) {
                return Err(if file.behavior.is_some() {
                    invalid(&[Seg::Field("behavior")], e.to_string())
                } else {
                    invalid(
                        &[Seg::Field("robot")],
                        format!("the default behaviour settings do not suit this robot: {e}"),
                    )
                });
            }
        }

        // The mapper's error model is derived from the noise (`physics_run::error_model`);
        // refuse here, at the noise, a profile whose model the mapper rejects, rather than in
        // the first run of a sweep.
        let gives_odometry =
            file.mapper.is_some() && mapper_fields(text).iter().any(|f| f == "odometry");
        if let (false, Ok(c)) = (gives_odometry, world.circuit(&circuit)) {
            let behavior = file.behavior.unwrap_or_default();
            let edge = crate::physics_run::rms_edge(&c);
            let odometry = crate::physics_run::error_model(
                &file.noise.params(),
                robot.wheels.base,
                edge,
                crate::physics_run::DriftDistances::of(&behavior, edge),
            );
            MapperParams {
                odometry,
                ..MapperParams::default()
            }
            .validate()
            .map_err(|e| {
                invalid(
                    &[Seg::Field("noise")],
                    format!("too much noise for the mapper's error model derived from it: {e}"),
                )
            })?;
        }

        Ok(Scenario {
            name: file.name.unwrap_or_else(|| world.name.clone()),
            description: file.description,
            world,
            world_path,
            circuit,
            robot,
            robot_path,
            noise: file.noise,
            seed: file.seed,
            limits,
            physics: file.physics,
            start_rule,
            start,
            mapper_fields: file
                .mapper
                .as_ref()
                .map(|_| mapper_fields(text))
                .unwrap_or_default(),
            mapper: file.mapper,
            behavior: file.behavior,
        })
    }

    /// Whether the file's `mapper` section gives the field `name` (top level).
    pub fn mapper_sets(&self, name: &str) -> bool {
        self.mapper_fields.iter().any(|f| f == name)
    }

    /// The same scenario with mapper parameters changed by `overrides` (`key=value`, as
    /// [`apply_overrides`](crate::mapper_overrides::apply_overrides)) over its `mapper`
    /// section, or over the defaults if it has none, as if the file gave those fields (module
    /// docs, "Mapper settings"): `r_star=M` fixes r* instead of deriving it from the world. An
    /// `odometry.*` key is refused unless the file gives `odometry`, since otherwise each run
    /// derives the error model from its noise profile. No overrides: the scenario unchanged.
    pub fn with_mapper_overrides(mut self, overrides: &[String]) -> Result<Self, OverrideError> {
        if overrides.is_empty() {
            return Ok(self);
        }
        let mut fields = self.mapper_fields.clone();
        for given in overrides {
            // A malformed one (no `=`) is left to apply_overrides, which says what is wrong.
            let Some((key, _)) = given.split_once('=') else {
                continue;
            };
            let key = crate::mapper_overrides::resolve_key(key);
            let top = key.split('.').next().unwrap_or(key);
            if top == "odometry" && !self.mapper_sets("odometry") {
                return Err(OverrideError {
                    given: given.clone(),
                    reason: "the mapper's error model is derived from each run's noise \
                             profile; to fix it, give `mapper: (odometry: (…))` in the scenario \
                             file (then --mapper can change its fields)"
                        .into(),
                });
            }
            match top {
                // A named variant sets these three (crate::variant::Variant::apply).
                "variant" => fields.extend(["eta", "dof", "bpa"].map(String::from)),
                _ => fields.push(top.to_owned()),
            }
        }
        let base = self.mapper.clone().unwrap_or_default();
        let params =
            crate::mapper_overrides::apply_overrides(&base, overrides).map_err(|mut e| {
                // A combination refused may be the file's doing (`nth_lap.window=1` over its
                // `min_count: 2`): say what the overrides were applied over.
                if !self.mapper_fields.is_empty() && e.reason.contains("is invalid") {
                    e.reason += &format!(
                        " (over the scenario file's `mapper` section, which gives {})",
                        self.mapper_fields.join(", ")
                    );
                }
                e
            })?;
        self.mapper = Some(params);
        fields.sort();
        fields.dedup();
        self.mapper_fields = fields;
        Ok(self)
    }

    /// The same scenario with another seed (for repeated runs and sweeps).
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The same scenario with another noise profile (for comparisons).
    #[must_use]
    pub fn with_noise(mut self, noise: NoiseProfile) -> Self {
        self.noise = noise;
        self
    }

    /// The physics back end's settings for this scenario.
    pub fn physics_config(&self) -> PhysicsConfig {
        PhysicsConfig {
            physics_hz: self.physics.physics_hz,
            frame_period_us: self.physics.frame_period_us,
            max_time_s: self.limits.max_time_s,
            noise: self.noise.params(),
            seed: self.seed,
            ..PhysicsConfig::default()
        }
    }

    /// Build the physics back end at the start pose.
    pub fn physics_robot(&self) -> Result<PhysicsRobot, BuildError> {
        PhysicsRobot::new(&self.world, &self.robot, self.start, &self.physics_config())
    }
}

/// Why an automatic start is blocked and what clears it, appended to [`start_blocked`]'s reason:
/// where the rule put the robot (which wall, the corner's angle) and the clear setback nearest
/// the one given (5 cm steps up to 5 m), or that none is (a wall shorter than the chassis, a
/// corner too sharp). An own world's acute or short-walled start corner otherwise gave only
/// "overlaps the wall from vertex 2 to vertex 0", which does not say that the setback is the
/// cure.
fn auto_start_hint(
    world: &World,
    spec: &StartSpec,
    robot: &RobotSpec,
    follow_distance: f64,
    setback: f64,
) -> String {
    let Ok(c) = world.circuit(spec) else {
        return String::new();
    };
    let (Some(v0), Some(v1)) = (c.corners.first(), c.corners.get(1 % c.len().max(1))) else {
        return String::new();
    };
    let turn = v0.turn.abs().to_degrees();
    let angle = match v0.kind {
        hal::CornerKind::Interior => 180.0 - turn,
        hal::CornerKind::Exterior => 180.0 + turn,
    };
    let num = hal::source::num;
    // A chassis wider than twice the follow distance overlaps the followed wall wherever it
    // starts: no setback or corner helps, only a larger follow distance.
    let half_width = 0.5 * robot.chassis.width;
    if half_width >= follow_distance {
        let clear = (half_width * 100.0).floor() / 100.0 + 0.01;
        return format!(
            "; the robot `{}` is {} m wide, so {} m from the wall (axle to wall) its side is \
             past the wall wherever it starts: follow farther, e.g. `behavior: \
             (follow_distance: {clear:.2}, interior_distance: {:.2})` or more \
             (docs/own-robot.md)",
            robot.name,
            num(robot.chassis.width),
            num(follow_distance),
            clear + 0.02,
        );
    }
    let mut s = format!(
        "; the automatic start is {} m along the wall from vertex {} to vertex {} ({:.2} m \
         long), {} m from it, and the corner at vertex {} is {angle:.0}°",
        num(setback),
        v0.vertex,
        v1.vertex,
        v1.edge_in,
        num(follow_distance),
        v0.vertex,
    );
    // The clear setback nearest the one given (the larger of two as near): 5 cm steps up to
    // 5 m or the wall's end, whichever is first.
    let clear = (1..=100u32)
        .map(|k| f64::from(k * 5) / 100.0)
        .take_while(|&b| b < v1.edge_in)
        .filter(|&b| {
            default_start_pose(world, spec, follow_distance, b)
                .is_ok_and(|p| start_blocked(world, &robot.chassis, p).is_none())
        })
        .min_by(|a, b| {
            (a - setback)
                .abs()
                .total_cmp(&(b - setback).abs())
                .then(b.total_cmp(a))
        });
    let others = "another `circuit: (corner: …)` or an explicit `start: Pose(x: …, y: …, \
                  heading_deg: …)`";
    match clear {
        Some(b) => {
            s += &format!(
                ": `start: Auto(setback: {})` clears it (or choose {others})",
                num(b)
            );
        }
        None => {
            s += &format!(
                ": no setback along this wall clears it (the wall is too short or the corner \
                 too sharp for the chassis at that distance); choose {others}"
            );
        }
    }
    s
}
