//! Recording a run: [`RunRecorder`] is a [`RunObserver`] that writes everything the control loop
//! does to an MCAP log with [`runlog::Recorder`] — raw frames, commands, corner events, mapper
//! events, the odometry pose and frame tree, ground truth when the back end has it, the world's
//! walls once at the start, the map at every corner — after the run's metadata (scenario text,
//! robot description, seed, software version, command line) and the scenario, robot and world
//! files as attachments. It only reads what the loop gives it, so a run's results are the same
//! with or without it.
//!
//! # What a replay needs, beyond runlog's channels (see `crates/runlog/FORMAT.md`)
//! - Metadata record `cornerbot.extra`, key [`extra::BEHAVIOR`]: the behaviour parameters used
//!   (JSON, `side` resolved), and for physics runs [`extra::PHYSICS_RUN_PARAMS`] and
//!   [`extra::NOISE`].
//! - Channel [`MAPPER_START_TOPIC`] (schema [`MAPPER_START_SCHEMA`]): one message when the mapper
//!   is created, a [`MapperStart`] — v_0's rule and kind and the mapper parameters (decided at
//!   v_0 in physics runs, where r* comes from the world).

use std::path::{Path, PathBuf};

use behaviors::{BehaviorParams, Step};
use hal::gp2d12::ReadingTable;
use hal::{CornerEvent, Pose2, Reading, RobotSpec, SensorFrame, Truth};
use mapper::{Mapper, MapperEvent};
use runlog::foxglove::LogLevel;
use runlog::scene::{HypothesisView, MapView, VertexView};
use runlog::{
    ChunkPolicy, Compression, FileAttachment, Point2, RecordError, Recorder, RecorderConfig,
    RunMetadata, Segment, SensorMount,
};

use crate::physics_run::{scenario_behavior, PhysicsRunParams};
use crate::robot_run::{MapperStart, ObserverError, RunObserver};
use crate::scenario::Scenario;

/// Topic of the mapper's start message.
pub const MAPPER_START_TOPIC: &str = "/cornerbot/mapper_start";
/// Schema name of the mapper's start message.
pub const MAPPER_START_SCHEMA: &str = "cornerbot.MapperStart";
/// JSON Schema of the mapper's start message (a [`MapperStart`]).
pub const MAPPER_START_SCHEMA_JSON: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"cornerbot.MapperStart","description":"How the mapper was started: v_0's rule and kind, and the mapper parameters (testbed::robot_run::MapperStart).","type":"object","properties":{"start":{"description":"\"first_corner\" or {\"known\": kind}"},"start_kind":{"enum":["interior","exterior"]},"params":{"type":"object","description":"mapper::MapperParams"}},"required":["start","start_kind","params"]}"#;

/// Keys of the `cornerbot.extra` metadata record written by [`RecordSetup`].
pub mod extra {
    /// Behaviour parameters used (JSON `behaviors::BehaviorParams`, side resolved).
    pub const BEHAVIOR: &str = "behavior";
    /// Physics run parameters (JSON `PhysicsRunParams`), physics runs only.
    pub const PHYSICS_RUN_PARAMS: &str = "physics_run_params";
    /// Noise profile name, physics runs only.
    pub const NOISE: &str = "noise";
}

/// Why a recording could not be set up.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordSetupError {
    /// A file to describe or attach could not be read.
    #[error("{}: {source}", hal::source::shown(path))]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A file to attach has a name that is not valid UTF-8: an attachment's name is UTF-8 text
    /// (MCAP), and a name with U+FFFD in place of its bytes would name another file.
    #[error(
        "{}: the name is not valid UTF-8, so the log cannot record it (attachment names \
         are UTF-8 text); rename it, or record no log",
        hal::source::shown(path)
    )]
    NotUtf8 {
        /// The file.
        path: PathBuf,
    },
    /// A robot description given in code ([`RecordSetup::for_robot_spec`]) is invalid, so a
    /// replay could not read it back from the log.
    #[error("robot description `{name}`: {reason}")]
    Robot {
        /// The description's name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// Parameters could not be written as JSON.
    #[error("{what}: {source}")]
    Json {
        /// What was being written.
        what: &'static str,
        /// serde_json's error.
        source: serde_json::Error,
    },
}

/// Everything a [`RunRecorder`] needs at the start.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSetup {
    /// Metadata (with the `cornerbot.extra` keys of [`extra`]).
    pub metadata: RunMetadata,
    /// Files carried in the log.
    pub attachments: Vec<FileAttachment>,
    /// The robot description (sensor mounts, ADC conversion for the scans).
    pub robot: RobotSpec,
    /// The world's walls, drawn once at the start (empty: none known, e.g. on the board).
    pub walls: Vec<Segment>,
    /// Chunking and flushing.
    pub chunk_policy: ChunkPolicy,
    /// How the log's chunks are compressed (default none: [`RecorderConfig::compression`]).
    pub compression: Compression,
    /// Record the Foxglove views of the robot (`/tf`, `/odom`, `/ground_truth`, `/scan/*`) on
    /// every n-th frame (≥ 1; 1: every frame). The project channels — frames, commands, corner
    /// and mapper events — are always recorded in full. Default [`DEFAULT_VIEW_PERIOD`].
    pub view_period: u32,
}

/// Default [`RecordSetup::view_period`]: the views at 10 Hz for 50 Hz frames, smooth in
/// Foxglove; they are ~60 % of a log's bytes (writing them costs the writer thread, not the
/// run: 5 Hz views record no faster).
pub const DEFAULT_VIEW_PERIOD: u32 = 5;

fn read_text(path: &Path) -> Result<String, RecordSetupError> {
    std::fs::read_to_string(path).map_err(|source| RecordSetupError::Io {
        path: path.to_owned(),
        source,
    })
}

/// `path` relative to the working directory when it is under it (shorter, and the same on every
/// machine for a checkout-relative run), else as it is; `.` and `dir/..` taken out either way
/// (`scenarios/physics/../paper/w1-room.ron` → `scenarios/paper/w1-room.ron`), unless that names
/// another file (`dir` is a symbolic link, so `..` leaves its target): then the file's real path.
fn display_name(path: &Path) -> Result<String, RecordSetupError> {
    let mut name = crate::world_files::lexically_clean(path);
    let mut cwd = std::env::current_dir().ok();
    if let Ok(real) = std::fs::canonicalize(path) {
        if std::fs::canonicalize(&name).ok().as_ref() != Some(&real) {
            name = real;
            cwd = cwd.and_then(|c| c.canonicalize().ok());
        }
    }
    let name = cwd
        .and_then(|cwd| {
            name.strip_prefix(crate::world_files::lexically_clean(&cwd))
                .ok()
                .map(Path::to_path_buf)
        })
        .unwrap_or(name);
    name.to_str()
        .map(str::to_owned)
        .ok_or_else(|| RecordSetupError::NotUtf8 {
            path: path.to_owned(),
        })
}

fn json<T: serde::Serialize>(what: &'static str, v: &T) -> Result<String, RecordSetupError> {
    serde_json::to_string(v).map_err(|source| RecordSetupError::Json { what, source })
}

impl RecordSetup {
    /// The setup of a physics run of `scenario`, loaded from `scenario_file`: its text, the robot
    /// description and world file it references, `params`, and the caller's `command_line`.
    pub fn for_scenario_file(
        scenario_file: &Path,
        scenario: &Scenario,
        params: &PhysicsRunParams,
        command_line: Vec<String>,
    ) -> Result<Self, RecordSetupError> {
        let text = read_text(scenario_file)?;
        Self::for_scenario(
            &display_name(scenario_file)?,
            text,
            scenario,
            params,
            command_line,
        )
    }

    /// As [`Self::for_scenario_file`], for scenario text already read; `name` names its
    /// attachment.
    pub fn for_scenario(
        name: &str,
        scenario_text: String,
        scenario: &Scenario,
        params: &PhysicsRunParams,
        command_line: Vec<String>,
    ) -> Result<Self, RecordSetupError> {
        let robot_text = read_text(&scenario.robot_path)?;
        let mut attachments = vec![
            FileAttachment::ron(name, scenario_text.clone()),
            FileAttachment::ron(display_name(&scenario.robot_path)?, robot_text.clone()),
        ];
        if let Some(w) = &scenario.world_path {
            attachments.push(FileAttachment::ron(display_name(w)?, read_text(w)?));
        }
        let behavior = scenario_behavior(scenario, &params.behavior);
        let metadata = RunMetadata {
            backend: "sim".into(),
            scenario_name: scenario.name.clone(),
            scenario: scenario_text,
            robot_name: scenario.robot.name.clone(),
            robot: robot_text,
            seed: scenario.seed,
            software_version: env!("CARGO_PKG_VERSION").into(),
            command_line,
            extra: [
                (extra::BEHAVIOR, json("behaviour parameters", &behavior)?),
                (
                    extra::PHYSICS_RUN_PARAMS,
                    json("physics run parameters", params)?,
                ),
                (extra::NOISE, scenario.noise.name()),
            ]
            .into_iter()
            .map(|(k, v)| (k.to_owned(), v))
            .collect(),
        };
        let walls = scenario
            .world
            .walls()
            .map(|(a, b)| Segment {
                a: Point2::new(a[0], a[1]),
                b: Point2::new(b[0], b[1]),
            })
            .collect();
        Ok(Self {
            metadata,
            attachments,
            robot: scenario.robot.clone(),
            walls,
            chunk_policy: ChunkPolicy::default(),
            compression: Compression::None,
            view_period: DEFAULT_VIEW_PERIOD,
        })
    }

    /// The setup of a run on another back end (`backend`: `board`, `virtual-board`, …) with the
    /// robot description `robot` read from `robot_file` and the behaviour parameters `behavior`.
    pub fn for_robot(
        backend: &str,
        robot_file: &Path,
        robot: &RobotSpec,
        behavior: &BehaviorParams,
        command_line: Vec<String>,
    ) -> Result<Self, RecordSetupError> {
        let robot_text = read_text(robot_file)?;
        let attachment = FileAttachment::ron(display_name(robot_file)?, robot_text.clone());
        Self::robot_setup(
            backend,
            robot,
            robot_text,
            vec![attachment],
            behavior,
            command_line,
        )
    }

    /// As [`Self::for_robot`], for a robot description made in code (`RobotSpec::paper()`, a
    /// modified copy) rather than read from a file: the log records it as RON text, which is
    /// what [`crate::replay`] reads back, and attaches no file. Refused if `robot` does not
    /// validate (a replay could not load it).
    pub fn for_robot_spec(
        backend: &str,
        robot: &RobotSpec,
        behavior: &BehaviorParams,
        command_line: Vec<String>,
    ) -> Result<Self, RecordSetupError> {
        let refused = |reason: String| RecordSetupError::Robot {
            name: robot.name.clone(),
            reason,
        };
        let robot_text = ron::ser::to_string_pretty(robot, ron::ser::PrettyConfig::default())
            .map_err(|e| refused(e.to_string()))?;
        // Checked as a replay will read it.
        match RobotSpec::from_ron_str(&robot_text, "the robot description") {
            Ok(back) if back == *robot => {}
            Ok(_) => return Err(refused("it does not read back as written".into())),
            Err(e) => return Err(refused(e.to_string())),
        }
        Self::robot_setup(
            backend,
            robot,
            robot_text,
            Vec::new(),
            behavior,
            command_line,
        )
    }

    fn robot_setup(
        backend: &str,
        robot: &RobotSpec,
        robot_text: String,
        attachments: Vec<FileAttachment>,
        behavior: &BehaviorParams,
        command_line: Vec<String>,
    ) -> Result<Self, RecordSetupError> {
        Ok(Self {
            metadata: RunMetadata {
                backend: backend.into(),
                robot_name: robot.name.clone(),
                robot: robot_text,
                software_version: env!("CARGO_PKG_VERSION").into(),
                command_line,
                extra: [(
                    extra::BEHAVIOR.to_owned(),
                    json("behaviour parameters", behavior)?,
                )]
                .into(),
                ..RunMetadata::default()
            },
            attachments,
            robot: robot.clone(),
            walls: Vec::new(),
            chunk_policy: ChunkPolicy::default(),
            compression: Compression::None,
            view_period: DEFAULT_VIEW_PERIOD,
        })
    }
}

/// Records a run (see the [module docs](self)). Call [`RunRecorder::finish`] after the run to
/// write the log's index and see any error; dropping it finishes the file best-effort.
pub struct RunRecorder {
    rec: Recorder,
    /// `robot.readings` of each ranger, tabulated per ADC count (drawn as the scans).
    readings: Vec<ReadingTable>,
    walls: Option<Vec<Segment>>,
    /// Odometry pose at the last frame (the frame a corner event fires on comes first).
    odometry: Pose2,
    /// Odometry pose at v_0: the map's vertices are drawn in `odom` from there.
    map_origin: Option<Pose2>,
    view_period: u32,
    /// Frames until the next one with views (0: this one).
    until_view: u32,
}

impl RunRecorder {
    /// Create (truncate) the log at `path` and write the metadata and attachments.
    pub fn create(path: impl AsRef<Path>, setup: RecordSetup) -> Result<Self, RecordError> {
        let RecordSetup {
            metadata,
            attachments,
            robot,
            walls,
            chunk_policy,
            compression,
            view_period,
        } = setup;
        let config = RecorderConfig {
            metadata,
            attachments,
            sensors: SensorMount::all_from(&robot),
            mapper_schema: None,
            chunk_policy,
            compression,
        };
        let readings = robot
            .sensors
            .iter()
            .map(|s| ReadingTable::new(&s.calibration, &robot.adc))
            .collect();
        Ok(Self {
            rec: Recorder::create(path, config)?,
            readings,
            walls: (!walls.is_empty()).then_some(walls),
            odometry: Pose2::default(),
            map_origin: None,
            view_period: view_period.max(1),
            until_view: 0,
        })
    }

    /// Write which true corner each corner event is ([`crate::corner_truth`]), once the run is
    /// scored; call it before [`finish`](Self::finish).
    pub fn record_corner_truth(
        &mut self,
        truth: &crate::corner_truth::CornerTruth,
    ) -> Result<(), RecordError> {
        self.rec
            .record_metadata(runlog::metadata::CORNER_TRUTH_RECORD, truth.to_record())
    }

    /// Write the summary and index; the log is complete.
    pub fn finish(self) -> Result<(), RecordError> {
        self.rec.finish().map(drop)
    }

    fn record_map(&mut self, t_ns: u64, mapper: &Mapper) -> Result<(), RecordError> {
        let origin = self.map_origin.unwrap_or_default();
        let map = mapper.map();
        let vertices = map
            .vertices()
            .iter()
            .map(|v| {
                let [x, y] = origin.transform_point([v.pose.mean[0], v.pose.mean[1]]);
                VertexView {
                    position: Point2::new(x, y),
                    // v_0's kind is always known here (the mapper is started with it).
                    kind: v
                        .kind
                        .or(mapper.start_kind())
                        .unwrap_or(hal::CornerKind::Interior),
                }
            })
            .collect();
        let edges = map
            .edges()
            .iter()
            .map(|e| (e.from.index(), e.to.index()))
            .collect();
        let hypotheses = mapper
            .hypotheses()
            .iter()
            .map(|h| HypothesisView {
                index: h.hypothesis.0,
                vertex: h.vertex.index(),
                same_as: 0,
                belief: h.bel,
            })
            .collect();
        let accepted = mapper.accepted().map(|a| HypothesisView {
            index: a.hypothesis.0,
            vertex: a.vertex.index(),
            same_as: 0,
            belief: a.belief,
        });
        let view = MapView {
            frame_id: runlog::topic::frame::ODOM.to_owned(),
            vertices,
            edges,
            hypotheses,
            accepted,
        };
        self.rec.record_map(t_ns, &view)
    }
}

/// A one-line description of the mapper events worth a `/log` line (decisions, not evidence).
fn log_line(event: &MapperEvent) -> Option<(LogLevel, String)> {
    Some(match event {
        MapperEvent::HypothesisMade {
            hypothesis,
            vertex,
            mahalanobis2,
            initial_support,
            ..
        } => (
            LogLevel::Info,
            format!(
                "hypothesis {hypothesis} made at v{}: d² = {mahalanobis2:.3}, m({{H}}) = {initial_support:.3}",
                vertex.0
            ),
        ),
        MapperEvent::Rejected {
            hypothesis, vertex, ..
        } => (
            LogLevel::Info,
            format!("hypothesis {hypothesis} rejected at v{}", vertex.0),
        ),
        MapperEvent::Merged { from, into, vertex } => (
            LogLevel::Info,
            format!("hypothesis {from} merged into {into} at v{}", vertex.0),
        ),
        MapperEvent::Dropped {
            hypothesis, vertex, ..
        } => (
            LogLevel::Warning,
            format!("hypothesis {hypothesis} dropped at v{} (frame limit)", vertex.0),
        ),
        MapperEvent::Accepted {
            hypothesis,
            vertex,
            at_vertex,
            belief,
        } => (
            LogLevel::Info,
            format!(
                "loop closed: {hypothesis} accepted at v{} (v{} = v0), Bel = {belief:.4}",
                at_vertex.0, vertex.0
            ),
        ),
        MapperEvent::InputRejected { index, reason } => (
            LogLevel::Error,
            format!("corner event #{index} ignored: {reason}"),
        ),
        _ => return None,
    })
}

impl RunObserver for RunRecorder {
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &SensorFrame,
        step: &Step,
        odometry: &Pose2,
        truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        if let Some(walls) = self.walls.take() {
            self.rec.record_walls(t_ns, &walls)?;
        }
        self.odometry = *odometry;
        self.rec.record_step(t_ns, frame, &step.command)?;
        if self.until_view == 0 {
            self.until_view = self.view_period - 1;
            let truth_pose = truth.map(|t| t.pose);
            // `/tf`, `/odom` and `/ground_truth`.
            self.rec.record_poses(t_ns, odometry, truth_pose.as_ref())?;
            let mut readings = [Reading::OutOfRange; hal::NUM_RANGERS];
            for ((r, table), &count) in readings.iter_mut().zip(&self.readings).zip(&frame.ranges) {
                *r = table.get(count);
            }
            self.rec.record_readings(t_ns, &readings)?;
        } else {
            self.until_view -= 1;
        }
        if let Some(kind) = step.detected {
            self.rec.record_log(
                t_ns,
                LogLevel::Debug,
                "behaviors",
                &format!("{kind:?} corner detected; manoeuvre starts"),
            )?;
        }
        Ok(())
    }

    fn corner(&mut self, t_ns: u64, event: &CornerEvent) -> Result<(), ObserverError> {
        self.rec.record_corner(t_ns, event)?;
        self.rec.record_log(
            t_ns,
            LogLevel::Info,
            "behaviors",
            &format!(
                "corner event: {:?}, edge {:.3} m, turn {:.1}°",
                event.kind,
                event.path_length,
                event.heading_change.to_degrees()
            ),
        )?;
        Ok(())
    }

    fn mapper_started(&mut self, t_ns: u64, start: &MapperStart) -> Result<(), ObserverError> {
        self.rec.record_json(
            MAPPER_START_TOPIC,
            MAPPER_START_SCHEMA,
            MAPPER_START_SCHEMA_JSON,
            t_ns,
            start,
        )?;
        self.map_origin = Some(self.odometry);
        self.rec.record_log(
            t_ns,
            LogLevel::Info,
            "mapper",
            &format!(
                "mapper started: v0 is a {:?} corner, alpha {}, beta {}, r* {:.3} m",
                start.start_kind, start.params.alpha, start.params.beta, start.params.r_star
            ),
        )?;
        Ok(())
    }

    fn mapper(
        &mut self,
        t_ns: u64,
        mapper: &Mapper,
        events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        for e in events {
            self.rec.record_mapper(t_ns, e)?;
        }
        for (level, line) in events.iter().filter_map(log_line) {
            self.rec.record_log(t_ns, level, "mapper", &line)?;
        }
        self.record_map(t_ns, mapper)?;
        Ok(())
    }
}
