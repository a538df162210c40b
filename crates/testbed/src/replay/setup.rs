//! How a recorded run was set up, as a replay needs it: the [`ReplaySetup`] read from the log's
//! metadata (behaviour parameters as older logs record them, too), the [`ReplayOptions`] that
//! change it, and the run parameters of a replay made of the two.

use std::path::Path;

use behaviors::BehaviorParams;
use hal::RobotSpec;
use mapper::MapperParams;
use runlog::{LogReader, ReadError, RunMetadata, Stamped};
use serde_json::Value;

use super::ReplayLogError;
use crate::record::{extra, MAPPER_START_SCHEMA, MAPPER_START_TOPIC};
use crate::robot_run::{MapperStart, RobotRunParams, StartVertex};

/// What a replay needs from a log besides its frames: how the run was set up.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplaySetup {
    /// The run's metadata.
    pub metadata: RunMetadata,
    /// The robot description (from the metadata's `robot` text).
    pub robot: RobotSpec,
    /// The behaviour parameters used (metadata `cornerbot.extra` key `behavior`).
    pub behavior: BehaviorParams,
    /// How the mapper was started (`None`: the run reached no corner).
    pub mapper: Option<Stamped<MapperStart>>,
}

impl ReplaySetup {
    /// Read the setup from `log`.
    pub fn from_log(log: &LogReader) -> Result<Self, ReplayLogError> {
        let mapper = log
            .json::<MapperStart>(MAPPER_START_TOPIC, Some(MAPPER_START_SCHEMA))
            .next();
        Self::from_parts(log.path(), log.metadata(), log.run_metadata(), mapper)
    }

    /// The setup from the log's metadata records, its run metadata (as read from them), and the
    /// first message on the mapper start channel (`None`: there is none).
    pub(super) fn from_parts(
        path: &Path,
        records: &[runlog::MetadataRecord],
        metadata: Result<RunMetadata, ReadError>,
        mapper: Option<Result<Stamped<MapperStart>, ReadError>>,
    ) -> Result<Self, ReplayLogError> {
        let path = path.to_owned();
        let run_offset = records
            .iter()
            .find(|m| m.name == runlog::metadata::RUN_RECORD)
            .map(|m| m.offset);
        let extra_offset = records
            .iter()
            .find(|m| m.name == runlog::metadata::EXTRA_RECORD)
            .map(|m| m.offset);
        // A `ReadError` names the file and the offset itself.
        let metadata = metadata.map_err(ReplayLogError::Open)?;
        if metadata.robot.trim().is_empty() {
            return Err(ReplayLogError::Setup {
                path,
                offset: run_offset,
                reason: "the log records no robot description (its metadata `robot` is empty); \
                         a recording made with `record::RecordSetup` (`for_robot_spec` for a \
                         description made in code) has it"
                    .into(),
            });
        }
        let robot = RobotSpec::from_ron_str(&metadata.robot, "metadata `robot`").map_err(|e| {
            ReplayLogError::Setup {
                path: path.clone(),
                offset: run_offset,
                reason: format!("the recorded robot description does not load: {e}"),
            }
        })?;
        let behavior = match metadata.extra.get(extra::BEHAVIOR) {
            Some(text) => recorded_behavior(text).map_err(|e| ReplayLogError::Setup {
                path: path.clone(),
                offset: extra_offset,
                reason: format!(
                    "metadata `cornerbot.extra` key `{}` is not behaviour parameters: {e}",
                    extra::BEHAVIOR
                ),
            })?,
            None => {
                return Err(ReplayLogError::Setup {
                    path,
                    offset: extra_offset,
                    reason: format!(
                        "metadata `cornerbot.extra` has no key `{}` (the behaviour parameters \
                         of the run); was it written by `testbed::record`?",
                        extra::BEHAVIOR
                    ),
                })
            }
        };
        let mapper = match mapper {
            None => None,
            Some(Ok(s)) => Some(s),
            Some(Err(e)) => return Err(ReplayLogError::Open(e)),
        };
        Ok(Self {
            metadata,
            robot,
            behavior,
            mapper,
        })
    }
}

/// Changes to a replay (to see whether a change of the software changes the run).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplayOptions {
    /// Behaviour parameters instead of the recorded ones.
    pub behavior: Option<BehaviorParams>,
    /// Mapper parameters instead of the recorded ones.
    pub mapper: Option<MapperParams>,
}

/// The run parameters of a replay of a run set up as `setup`, changed by `options`.
pub(super) fn run_params(setup: &ReplaySetup, options: &ReplayOptions) -> RobotRunParams {
    let (start, mapper) = match (&options.mapper, &setup.mapper) {
        (Some(p), s) => (
            s.as_ref()
                .map_or(StartVertex::FirstCorner, |s| s.value.start),
            p.clone(),
        ),
        (None, Some(s)) => (s.value.start, s.value.params.clone()),
        // The run reached no corner; a replay that does would need parameters: the defaults.
        (None, None) => (StartVertex::FirstCorner, MapperParams::default()),
    };
    RobotRunParams {
        behavior: options.behavior.unwrap_or(setup.behavior),
        mapper,
        start,
        extra_corners: None,
        max_time_s: None,
        max_frames: None,
    }
}

/// Behaviour parameters as a log records them. Logs written before the behaviours had
/// `drift_correction`, `drift_extrapolation`, `drift_from_settle` or `arc_split` ran without
/// them, so a record that does not mention one means `false`, not today's default, and those
/// logs still replay as they were recorded.
fn recorded_behavior(text: &str) -> Result<BehaviorParams, serde_json::Error> {
    let mut v: Value = serde_json::from_str(text)?;
    if let Value::Object(fields) = &mut v {
        for added_later in [
            "drift_correction",
            "drift_extrapolation",
            "drift_from_settle",
            "arc_split",
        ] {
            fields.entry(added_later).or_insert(Value::Bool(false));
        }
    }
    serde_json::from_value(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logs_from_before_drift_correction_replay_without_it() {
        let old = r#"{"side":"Right","speed":0.18}"#;
        let b = super::recorded_behavior(old).unwrap();
        assert!(!b.drift_correction && !b.drift_extrapolation);
        let before_extrapolation = r#"{"drift_correction":true}"#;
        let b = super::recorded_behavior(before_extrapolation).unwrap();
        assert!(b.drift_correction && !b.drift_extrapolation && !b.drift_from_settle);
        let before_settle = r#"{"drift_correction":true,"drift_extrapolation":true}"#;
        let b = super::recorded_behavior(before_settle).unwrap();
        assert!(b.drift_extrapolation && !b.drift_from_settle && !b.arc_split);
        let new = serde_json::to_string(&BehaviorParams::default()).unwrap();
        assert_eq!(
            super::recorded_behavior(&new).unwrap(),
            BehaviorParams::default()
        );
        assert!(super::recorded_behavior("[1]").is_err());
    }
}
