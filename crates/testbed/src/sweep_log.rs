//! Recording every run of a physics sweep or comparison to its own MCAP log
//! ([`PhysicsSweepConfig::logs`](crate::physics_sweep::PhysicsSweepConfig::logs)), as
//! `cornerbot run` records one: the same metadata, channels and attachments, and the corner
//! truth record at the end, so that each log replays, and `replay LOG --mapper …` scores its
//! re-evaluation (a β study over a whole sweep's runs).
//!
//! Run `r` of scenario `S` under profile `P` is written to
//! `DIR/<S>_<P>_run<r>.mcap` ([`SweepLogs::path`]): names with anything but ASCII letters,
//! digits, `.`, `-` and `+` have it replaced by `-` (`paper:8` → `paper-8`), and `r` has as many
//! digits as the largest run number (at least two), so the files sort in run order. A sweep of
//! several mapper variants names the variant `V` too, `DIR/<S>_<P>_<V>_run<r>.mcap`
//! ([`SweepLogs::variant_path`]). The name
//! depends only on the run, never on the thread that ran it or the shard it fell in, so
//! sharded sweeps write the same files as the unsharded one. Each log is byte-identical for the
//! same scenario, seed and command line (the command line is recorded in it).

use std::path::{Path, PathBuf};

use runlog::{Compression, RecordError};

use crate::corner_truth::CornerTruth;
use crate::physics_run::{
    run_physics_observed, PhysicsRunError, PhysicsRunParams, PhysicsRunResult,
};
use crate::record::{RecordSetup, RecordSetupError, RunRecorder};
use crate::scenario::Scenario;

/// Where and how a sweep records its runs (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepLogs {
    /// The folder of the logs; it must exist (the command line creates it).
    pub dir: PathBuf,
    /// The file each scenario of the sweep was loaded from, in the order of its scenarios: its
    /// text is recorded and attached, as by `cornerbot run`.
    pub scenario_files: Vec<PathBuf>,
    /// How each log's chunks are compressed.
    pub compression: Compression,
    /// The command line recorded in every log.
    pub command_line: Vec<String>,
}

/// Why a run's log could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepLogError {
    /// The recording could not be set up (a file to record could not be read).
    #[error(transparent)]
    Setup(#[from] RecordSetupError),
    /// The log could not be created or written.
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// `name` as part of a file name: ASCII letters, digits, `.`, `-` and `+` kept, anything else
/// `-`.
#[must_use]
pub fn file_part(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+') {
                c
            } else {
                '-'
            }
        })
        .collect()
}

impl SweepLogs {
    /// The log of run `run` (of `runs` per cell) of scenario `scenario` under profile `noise`
    /// (module docs).
    #[must_use]
    pub fn path(&self, scenario: &str, noise: &str, run: u32, runs: u32) -> PathBuf {
        let width = runs.saturating_sub(1).to_string().len().max(2);
        self.dir.join(format!(
            "{}_{}_run{run:0width$}.mcap",
            file_part(scenario),
            file_part(noise)
        ))
    }

    /// The log of run `run` of scenario `scenario` under profile `noise` and the mapper
    /// variant `variant`, in a sweep of several variants: `DIR/<S>_<P>_<V>_run<r>.mcap`.
    #[must_use]
    pub fn variant_path(
        &self,
        scenario: &str,
        noise: &str,
        variant: &str,
        run: u32,
        runs: u32,
    ) -> PathBuf {
        let width = runs.saturating_sub(1).to_string().len().max(2);
        self.dir.join(format!(
            "{}_{}_{}_run{run:0width$}.mcap",
            file_part(scenario),
            file_part(noise),
            file_part(variant)
        ))
    }

    /// Run `scenario` (already given its run's seed and noise) recorded to `path`, the
    /// scenario loaded from `file`. The log is finished whatever the run's outcome, so nothing
    /// recorded is lost; a run that failed gives its own error, a log that could not be written
    /// (while the run went well) the log's.
    pub(crate) fn record_run(
        &self,
        path: &Path,
        file: &Path,
        scenario: &Scenario,
        params: &PhysicsRunParams,
    ) -> Result<Result<PhysicsRunResult, PhysicsRunError>, SweepLogError> {
        let mut setup =
            RecordSetup::for_scenario_file(file, scenario, params, self.command_line.clone())?;
        setup.compression = self.compression;
        let mut recorder = RunRecorder::create(path, setup)?;
        let result = run_physics_observed(scenario, params, &mut recorder);
        let truth = match &result {
            // A sweep's run ends by its rules (a killed sweep writes no record).
            Ok(r) => recorder
                .record_corner_truth(&CornerTruth::of(&r.corners, r.corners_per_lap as usize)),
            Err(_) => Ok(()),
        };
        let finished = truth.and(recorder.finish());
        match (result, finished) {
            (Ok(_), Err(e)) => Err(e.into()),
            (result, _) => Ok(result),
        }
    }
}
