//! One scenario under several slip and noise profiles, side by side: odometry error per metre,
//! corner detection precision and recall, loop outcomes, time and distance to close, wall
//! contacts — one row per profile ([`PhysicsStats`]).
//!
//! A comparison is a physics sweep of one scenario ([`crate::physics_sweep`]), presented by
//! profile: its runs and seeds are those of the sweep's column for that scenario, so the two agree
//! and a comparison shards and merges the same way ([`crate::shard`]).
//!
//! With [`CompareConfig::variants`], every mapper variant runs every profile on the same seeds
//! (as [`PhysicsSweepConfig::variants`]): one row per variant and profile, and the variants'
//! totals side by side. Without variants every output is as it was before variants existed.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::physics_run::PhysicsRunParams;
use crate::physics_sweep::{
    run_physics_sweep, stats_table, NoiseRow, PhysicsStats, PhysicsSweepConfig, PhysicsSweepError,
    PhysicsSweepHeader, PhysicsSweepResult, PhysicsTotal, STATS_COLUMNS,
};
use crate::scenario::Scenario;
use crate::sweep_log::SweepLogs;
use crate::Variant;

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
    /// Mapper variants to run side by side, each over the scenario's mapper settings
    /// ([`PhysicsSweepConfig::variants`]); empty: the scenario's settings, unlabelled.
    pub variants: Vec<Variant>,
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
            variants: self.variants.clone(),
        }
    }
}

/// One profile's row (of one variant).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareRow {
    /// The variant, in a comparison of variants; left out otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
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
    /// One row per profile, in the order asked for (per variant, then profile).
    pub rows: Vec<CompareRow>,
    /// Totals per variant over every profile, in the header's order (`name` the variant's);
    /// left out without variants.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variant_totals: Vec<PhysicsTotal>,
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
                    variant: t.variant,
                    noise: t.name,
                    stats: t.stats,
                })
                .collect(),
            header: sweep.header,
            variant_totals: sweep.variant_totals,
        }
    }
}

/// One CSV row per profile, with every statistic of its runs (the columns of
/// [`crate::physics_sweep::CSV_HEADER`]), and the `mapper_settings` column last when the runs
/// were given mapper settings ([`crate::physics_sweep::csv_mapper_settings`]); with variants, a
/// first column `variant` and one row per variant and profile. The file is that of
/// `sweep --physics` over the one scenario.
#[must_use]
pub fn csv(result: &CompareResult) -> String {
    crate::physics_sweep::csv_of(
        &result.header,
        result.rows.iter().map(|r| {
            (
                r.variant,
                result.scenario.as_str(),
                r.noise.as_str(),
                &r.stats,
            )
        }),
    )
}

/// Run a comparison. `progress` is called once per finished run, from worker threads.
pub fn run_compare(
    config: &CompareConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<CompareResult, PhysicsSweepError> {
    run_physics_sweep(&config.as_sweep(), progress).map(CompareResult::from_sweep)
}

/// The markdown report: one row per profile. With variants, one table with a `variant`
/// column, each profile's variants on adjacent rows (they ran on the same seeds, so a row
/// differs from the one above it by the variant alone), then the variants side by side.
#[must_use]
pub fn markdown(result: &CompareResult) -> String {
    let h = &result.header;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "### {} — {} runs a profile{}, seed {}{}\n",
        result.scenario,
        h.runs,
        if h.variants.is_empty() {
            ""
        } else {
            " and variant"
        },
        h.seed,
        h.params
            .max_laps
            .map_or(String::new(), |l| format!(", lap limit {l}"))
    );
    if let Some(line) = crate::physics_sweep::mapper_settings_line(h) {
        let _ = writeln!(out, "{line}\n");
    }
    if h.variants.is_empty() {
        out.push_str(&stats_table(
            "noise",
            result.rows.iter().map(|r| (r.noise.as_str(), &r.stats)),
        ));
        out.push('\n');
    } else {
        out.push_str(
            "A profile's runs have the same seeds under every variant: its rows differ by the \
             variant alone.\n\n",
        );
        let names: Vec<String> = h.variants.iter().map(|v| format!("`{v}`")).collect();
        let mut rows = Vec::new();
        for noise in &h.noises {
            for (v, name) in h.variants.iter().zip(&names) {
                if let Some(r) = result
                    .rows
                    .iter()
                    .find(|r| r.variant == Some(*v) && &r.noise == noise)
                {
                    rows.push(([r.noise.as_str(), name.as_str()], &r.stats));
                }
            }
        }
        out.push_str(&crate::physics_sweep::stats_table_labelled(
            &["noise", "variant"],
            rows,
        ));
        out.push('\n');
        out.push_str(&crate::physics_sweep::variants_side_by_side(
            &result.variant_totals,
        ));
    }
    out.push_str(STATS_COLUMNS);
    out
}
