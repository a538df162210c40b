//! One scenario under several slip and noise profiles, side by side: odometry error per metre,
//! corner detection precision and recall, loop outcomes, time and distance to close, wall
//! contacts — one row per profile ([`PhysicsStats`]).
//!
//! A comparison is a physics sweep of one scenario ([`crate::physics_sweep`]), presented by
//! profile: its runs and seeds are those of the sweep's column for that scenario, so the two agree
//! and a comparison shards and merges the same way ([`crate::shard`]).

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::physics_run::PhysicsRunParams;
use crate::physics_sweep::{
    run_physics_sweep, stats_table, NoiseRow, PhysicsStats, PhysicsSweepConfig, PhysicsSweepError,
    PhysicsSweepHeader, PhysicsSweepResult, STATS_COLUMNS,
};
use crate::scenario::Scenario;
use crate::sweep_log::SweepLogs;

/// What to compare.
#[derive(Clone, Debug)]
pub struct CompareConfig {
    /// The scenario; its seed and noise are replaced per run.
    pub scenario: Scenario,
    /// The rows, in order: named profiles, or [`NoiseRow::Own`] for the scenario file's own
    /// profile (the row `own`, with the seeds of that row of `sweep --physics`).
    pub noises: Vec<NoiseRow>,
    /// Runs per profile.
    pub runs: u32,
    /// Seed of the comparison.
    pub seed: u64,
    /// Settings of every run.
    pub params: PhysicsRunParams,
    /// Record every run to its own MCAP log ([`crate::sweep_log`]; one scenario file).
    pub logs: Option<SweepLogs>,
}

impl CompareConfig {
    /// The comparison as a one-scenario physics sweep.
    #[must_use]
    pub fn as_sweep(&self) -> PhysicsSweepConfig {
        PhysicsSweepConfig {
            scenarios: vec![self.scenario.clone()],
            noises: self.noises.clone(),
            runs: self.runs,
            seed: self.seed,
            params: self.params.clone(),
            logs: self.logs.clone(),
            variants: Vec::new(),
        }
    }
}

/// One profile's row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareRow {
    /// Noise profile name.
    pub noise: String,
    /// Statistics of its runs.
    pub stats: PhysicsStats,
}

/// The comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareResult {
    /// Scenario name.
    pub scenario: String,
    /// What was run (a one-scenario physics sweep).
    pub header: PhysicsSweepHeader,
    /// One row per profile, in the order asked for.
    pub rows: Vec<CompareRow>,
}

impl CompareResult {
    /// Present a one-scenario physics sweep by profile.
    #[must_use]
    pub fn from_sweep(sweep: PhysicsSweepResult) -> Self {
        Self {
            scenario: sweep
                .header
                .scenarios
                .first()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            rows: sweep
                .noise_totals
                .into_iter()
                .map(|t| CompareRow {
                    noise: t.name,
                    stats: t.stats,
                })
                .collect(),
            header: sweep.header,
        }
    }
}

/// One CSV row per profile, with every statistic of its runs (the columns of
/// [`crate::physics_sweep::CSV_HEADER`]), and the `mapper_settings` column last when the runs
/// were given mapper settings ([`crate::physics_sweep::csv_mapper_settings`]).
#[must_use]
pub fn csv(result: &CompareResult) -> String {
    let settings = crate::physics_sweep::csv_mapper_settings(&result.header);
    let mut out = crate::physics_sweep::csv_header(settings.as_deref());
    for r in &result.rows {
        out.push_str(&crate::physics_sweep::csv_row(
            &result.scenario,
            &r.noise,
            &r.stats,
        ));
        if let Some(each) = &settings {
            out.push(',');
            out.push_str(&crate::report::csv_field(
                each.first().map_or("", String::as_str),
            ));
        }
        out.push('\n');
    }
    out
}

/// Run a comparison. `progress` is called once per finished run, from worker threads.
pub fn run_compare(
    config: &CompareConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<CompareResult, PhysicsSweepError> {
    run_physics_sweep(&config.as_sweep(), progress).map(CompareResult::from_sweep)
}

/// The markdown report: one row per profile.
#[must_use]
pub fn markdown(result: &CompareResult) -> String {
    let h = &result.header;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "### {} — {} runs a profile, seed {}{}\n",
        result.scenario,
        h.runs,
        h.seed,
        h.params
            .max_laps
            .map_or(String::new(), |l| format!(", lap limit {l}"))
    );
    if let Some(line) = crate::physics_sweep::mapper_settings_line(h) {
        let _ = writeln!(out, "{line}\n");
    }
    out.push_str(&stats_table(
        "noise",
        result.rows.iter().map(|r| (r.noise.as_str(), &r.stats)),
    ));
    out.push('\n');
    out.push_str(STATS_COLUMNS);
    out
}
