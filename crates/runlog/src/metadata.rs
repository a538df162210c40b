//! What a log says about its run — scenario, robot, seed, software version, command line — as
//! MCAP metadata records, and the files it carries as MCAP attachments.
//!
//! Record `cornerbot.run` holds the keys of [`RunMetadata`] (see [`keys`]); record
//! `cornerbot.extra` holds [`RunMetadata::extra`]. Both are always written, once, at creation. A
//! scored simulated run adds [`CORNER_TRUTH_RECORD`] at its end.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Name of the metadata record with the run's description.
pub const RUN_RECORD: &str = "cornerbot.run";
/// Name of the metadata record with free-form extra keys.
pub const EXTRA_RECORD: &str = "cornerbot.extra";
/// Version of this log layout (`format_version` key); bumped when a channel changes meaning.
pub const FORMAT_VERSION: &str = "1";
/// Name of the metadata record that a scored simulated run writes at its end, after its
/// messages: which true corner each corner event is (FORMAT.md). With it a re-evaluation
/// (`cornerbot replay LOG --mapper …`) scores its own decision as correct or a false alarm.
pub const CORNER_TRUTH_RECORD: &str = "cornerbot.corner_truth";

/// Keys of the `cornerbot.run` metadata record.
pub mod keys {
    /// Layout version, [`super::FORMAT_VERSION`].
    pub const FORMAT_VERSION: &str = "format_version";
    /// Back end: `sim`, `ideal`, `replay`, `board`, …
    pub const BACKEND: &str = "backend";
    /// Scenario name.
    pub const SCENARIO_NAME: &str = "scenario_name";
    /// Scenario file text (RON).
    pub const SCENARIO: &str = "scenario";
    /// Robot description name.
    pub const ROBOT_NAME: &str = "robot_name";
    /// Robot description text (RON).
    pub const ROBOT: &str = "robot";
    /// Seed of the run's random generator, decimal.
    pub const SEED: &str = "seed";
    /// Version of the software that wrote the log.
    pub const SOFTWARE_VERSION: &str = "software_version";
    /// Command line, a JSON array of strings.
    pub const COMMAND_LINE: &str = "command_line";
    /// Every key, in the order written.
    pub const ALL: [&str; 9] = [
        FORMAT_VERSION,
        BACKEND,
        SCENARIO_NAME,
        SCENARIO,
        ROBOT_NAME,
        ROBOT,
        SEED,
        SOFTWARE_VERSION,
        COMMAND_LINE,
    ];
}

/// The description of a run, written as the `cornerbot.run` and `cornerbot.extra` records.
///
/// Everything needed to run the same software on the same data again, besides the channels.
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunMetadata {
    /// Back end: `sim`, `ideal`, `replay`, `board`, …
    pub backend: String,
    /// Scenario name.
    pub scenario_name: String,
    /// Scenario file text.
    pub scenario: String,
    /// Robot description name.
    pub robot_name: String,
    /// Robot description text.
    pub robot: String,
    /// Seed of the run's random generator.
    pub seed: u64,
    /// Version of the software that wrote the log (e.g. `CARGO_PKG_VERSION` plus a git hash).
    pub software_version: String,
    /// The command line, one argument per element.
    pub command_line: Vec<String>,
    /// Anything else worth keeping, written as the `cornerbot.extra` record.
    pub extra: BTreeMap<String, String>,
}

impl RunMetadata {
    /// The `cornerbot.run` record's key-value pairs.
    pub fn run_record(&self) -> BTreeMap<String, String> {
        let command_line =
            serde_json::to_string(&self.command_line).unwrap_or_else(|_| "[]".to_owned());
        [
            (keys::FORMAT_VERSION, FORMAT_VERSION.to_owned()),
            (keys::BACKEND, self.backend.clone()),
            (keys::SCENARIO_NAME, self.scenario_name.clone()),
            (keys::SCENARIO, self.scenario.clone()),
            (keys::ROBOT_NAME, self.robot_name.clone()),
            (keys::ROBOT, self.robot.clone()),
            (keys::SEED, self.seed.to_string()),
            (keys::SOFTWARE_VERSION, self.software_version.clone()),
            (keys::COMMAND_LINE, command_line),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect()
    }

    /// Rebuild from the two records' key-value pairs; `Err` names the missing or bad key.
    pub fn from_records(
        run: &BTreeMap<String, String>,
        extra: Option<&BTreeMap<String, String>>,
    ) -> Result<Self, String> {
        let get = |key: &str| {
            run.get(key)
                .cloned()
                .ok_or_else(|| format!("key `{key}` is missing"))
        };
        let version = get(keys::FORMAT_VERSION)?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "format_version is `{version}`, this reader knows `{FORMAT_VERSION}`"
            ));
        }
        let seed = get(keys::SEED)?;
        let seed = seed
            .parse()
            .map_err(|_| format!("key `seed` is `{seed}`, not an unsigned integer"))?;
        let command_line = get(keys::COMMAND_LINE)?;
        let command_line = serde_json::from_str(&command_line)
            .map_err(|e| format!("key `command_line` is not a JSON array of strings: {e}"))?;
        Ok(RunMetadata {
            backend: get(keys::BACKEND)?,
            scenario_name: get(keys::SCENARIO_NAME)?,
            scenario: get(keys::SCENARIO)?,
            robot_name: get(keys::ROBOT_NAME)?,
            robot: get(keys::ROBOT)?,
            seed,
            software_version: get(keys::SOFTWARE_VERSION)?,
            command_line,
            extra: extra.cloned().unwrap_or_default(),
        })
    }
}

/// One metadata record as read from a log: its name, entries and byte offset.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MetadataRecord {
    /// Record name, e.g. `cornerbot.run`.
    pub name: String,
    /// Key-value pairs.
    pub entries: BTreeMap<String, String>,
    /// Byte offset of the record in the file.
    pub offset: u64,
}

/// A file carried in the log (the scenario file, the robot description, …).
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FileAttachment {
    /// File name, e.g. `scenarios/paper/square.ron`.
    pub name: String,
    /// Media type, e.g. [`FileAttachment::RON`].
    pub media_type: String,
    /// Contents.
    pub data: Vec<u8>,
}

impl FileAttachment {
    /// Media type of RON files.
    pub const RON: &'static str = "text/x-ron";

    /// A RON text file.
    pub fn ron(name: impl Into<String>, text: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            media_type: Self::RON.to_owned(),
            data: text.into().into_bytes(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_record_round_trips() {
        let meta = RunMetadata {
            backend: "sim".into(),
            scenario_name: "square".into(),
            scenario: "(world: \"square\")".into(),
            robot_name: "paper".into(),
            robot: "(wheel_base: 0.15)".into(),
            seed: u64::MAX,
            software_version: "0.1.0".into(),
            command_line: vec!["cornerbot".into(), "run".into(), "a b\"c".into()],
            extra: [("k".to_owned(), "v".to_owned())].into(),
        };
        let back = RunMetadata::from_records(&meta.run_record(), Some(&meta.extra)).unwrap();
        assert_eq!(back, meta);
    }

    #[test]
    fn missing_key_is_named() {
        let mut rec = RunMetadata::default().run_record();
        rec.remove(keys::SEED);
        let err = RunMetadata::from_records(&rec, None).unwrap_err();
        assert!(err.contains("`seed`"), "{err}");
    }
}
