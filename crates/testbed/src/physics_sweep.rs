//! The Fig. 3 experiment through the physics pipeline: scenarios × noise profiles × runs, each run
//! a full [`run_physics`] (rapier2d robot → behaviours → mapper), in parallel with rayon.
//!
//! The noise profile plays the role of the paper's σ%: the rows of the table are profiles
//! (`paper:4` … `paper:16`, or `ideal`, `hard-floor`, `carpet`), the columns the scenarios, and a
//! cell counts the four loop-closing outcomes. Alongside, each cell keeps what only a physical run
//! has: corner detection precision and recall, odometry error per metre, time and distance to
//! close, wall contacts ([`PhysicsStats`]).
//!
//! Jobs are laid out scenario → profile → run. Run `r` of a scenario under a profile has the seed
//! [`physics_run_seed`] (sweep seed, scenario name, profile name, `r`) — never its place in a queue
//! — and results are gathered in job order, so the table does not depend on the thread count or
//! on sharding ([`crate::shard`]). The scenario file's own `seed` is replaced, and so is its
//! `noise`, except in the row [`NoiseRow::Own`], where every scenario keeps the noise its file
//! gives (e.g. a `Custom(…)` profile).
//!
//! With [`PhysicsSweepConfig::variants`], every mapper variant runs the whole table: jobs are
//! laid out variant → scenario → profile → run, and a cell's runs have the same seeds under
//! every variant (the seed never names the variant), so two variants see the same scenario and
//! noise and differ by the variant alone. Each variant's run is a run of its own, as the
//! mapper decides when a run stops. Without variants the layout and every output are as they
//! were before variants existed.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::parallel::map_in_order;
use serde::{Deserialize, Serialize};
/// The physics back end's noise profiles (the rows), re-exported for the command line.
pub use sim::physics::{NoiseParams, NoiseProfile};

use crate::physics_run::{
    run_physics, scenario_behavior, start_follow_distance, DetectionScore, EdgeErrors, EndReason,
    PhysicsRunError, PhysicsRunParams, PhysicsRunResult,
};
use crate::scenario::{Limits, PhysicsTiming, Scenario};
use crate::seed::{name_hash, run_seed};
use crate::sweep_log::{SweepLogError, SweepLogs};
use crate::{Outcome, OutcomeCounts, Variant};
use behaviors::BehaviorParams;
use mapper::MapperParams;

/// Where the bundled physics scenarios live, relative to the repository root.
pub const PHYSICS_SCENARIOS: &str = "scenarios/physics";

/// Seed of run `run` of `scenario` under the noise profile named `noise`.
#[must_use]
pub fn physics_run_seed(sweep_seed: u64, scenario: &str, noise: &str, run: u64) -> u64 {
    run_seed(sweep_seed, scenario, name_hash(noise), run)
}

/// A row of the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseRow {
    /// This profile for every scenario, whatever its file says.
    Profile(NoiseProfile),
    /// Every scenario under the noise its own file gives (row name [`NoiseRow::OWN`]).
    Own,
}

impl NoiseRow {
    /// The name of the [`NoiseRow::Own`] row.
    pub const OWN: &'static str = "own";

    /// The row's name: the profile's (`paper:8`, `carpet`, …) or `own`.
    #[must_use]
    pub fn name(&self) -> String {
        match self {
            NoiseRow::Profile(p) => p.name(),
            NoiseRow::Own => Self::OWN.into(),
        }
    }

    /// The profile a run of `scenario` in this row uses.
    #[must_use]
    pub fn for_scenario(&self, scenario: &Scenario) -> NoiseProfile {
        match self {
            NoiseRow::Profile(p) => *p,
            NoiseRow::Own => scenario.noise,
        }
    }
}

impl From<NoiseProfile> for NoiseRow {
    fn from(p: NoiseProfile) -> Self {
        NoiseRow::Profile(p)
    }
}

/// What to sweep.
#[derive(Clone, Debug)]
pub struct PhysicsSweepConfig {
    /// The scenarios (columns), in table order; their seed is replaced per run, and their noise
    /// except in the [`NoiseRow::Own`] row.
    pub scenarios: Vec<Scenario>,
    /// The rows.
    pub noises: Vec<NoiseRow>,
    /// Runs per cell.
    pub runs: u32,
    /// Sweep seed.
    pub seed: u64,
    /// Settings of every run (lap limit, behaviours, mapper, matching).
    pub params: PhysicsRunParams,
    /// Record every run to its own MCAP log ([`crate::sweep_log`]); `None`: no logs. The
    /// results are the same either way.
    pub logs: Option<SweepLogs>,
    /// Mapper variants to run side by side, each over every scenario's mapper settings
    /// ([`Variant::apply`]): the whole table once per variant, its cells and totals labelled
    /// with it, its logs named with it. Empty: the scenarios' settings as they are, unlabelled
    /// (`cornerbot` gives a single `--variant` as a mapper override instead, so that such a
    /// sweep's outputs stay as they were).
    pub variants: Vec<Variant>,
}

/// Why a physics sweep could not be done.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PhysicsSweepError {
    /// The sweep was asked to do nothing.
    #[error("nothing to sweep: {0}")]
    Empty(&'static str),
    /// More runs in all than [`MAX_TOTAL_RUNS`](crate::sweep::MAX_TOTAL_RUNS).
    #[error("{0} runs in all, more than the limit of {limit} runs a sweep", limit = crate::sweep::MAX_TOTAL_RUNS)]
    TooManyRuns(u64),
    /// Two scenarios share a name (names are part of every run seed and label the columns).
    #[error("two scenarios are named `{0}`; scenario names must differ")]
    DuplicateScenario(String),
    /// Two noise profiles share a name.
    #[error("the noise profile `{0}` is given twice")]
    DuplicateNoise(String),
    /// A variant is given twice (its grid would be the other's).
    #[error("the variant `{0}` is given twice")]
    DuplicateVariant(Variant),
    /// A variant's settings do not apply over a scenario's mapper settings.
    #[error("scenario {scenario}, variant {variant}: {source}")]
    Variant {
        /// Scenario name.
        scenario: String,
        /// The variant.
        variant: Variant,
        /// Why.
        source: crate::mapper_overrides::OverrideError,
    },
    /// A noise profile with invalid parameters.
    #[error("noise profile `{name}`: `{field}`: {reason}")]
    Noise {
        /// The profile.
        name: String,
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// One run failed.
    #[error("scenario {scenario}, noise {noise}{}, run {run} (seed {seed}): {source}", variant.map_or(String::new(), |v| format!(", variant {v}")))]
    Run {
        /// Scenario name.
        scenario: String,
        /// Noise profile name.
        noise: String,
        /// The variant, in a sweep of variants.
        variant: Option<Variant>,
        /// Run number within the cell.
        run: u32,
        /// The run's seed.
        seed: u64,
        /// The cause.
        source: Box<PhysicsRunError>,
    },
    /// [`SweepLogs::scenario_files`] does not name one file per scenario.
    #[error("the sweep's logs name {files} scenario files for {scenarios} scenarios")]
    LogFiles {
        /// Files named.
        files: usize,
        /// Scenarios swept.
        scenarios: usize,
    },
    /// Two runs would write the same log file (two scenario or profile names that differ only
    /// in characters a file name replaces).
    #[error("{}: two runs would write this log (scenario or profile names that differ only in characters replaced in file names); rename one", hal::source::shown(.0))]
    LogClash(PathBuf),
    /// A run's log could not be written.
    #[error("{}: {source}", hal::source::shown(path))]
    Log {
        /// The log.
        path: PathBuf,
        /// The cause.
        source: Box<SweepLogError>,
    },
}

/// What identifies a scenario in a sweep's header.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioInfo {
    /// Name (column label, part of every run seed).
    pub name: String,
    /// Its limits.
    pub limits: Limits,
    /// Its physics timing.
    pub physics: PhysicsTiming,
    /// The noise its file gives (what the `own` row runs it under).
    pub noise: NoiseProfile,
    /// The behaviour settings its runs use in place of [`PhysicsRunParams::behavior`]: the
    /// file's `behavior: (…)` section, fields it leaves out at their defaults, `side` the
    /// circuit's. Left out when the file has no such section. Without it a study that varies a
    /// behaviour setting per scenario could not be traced from its JSON to its settings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub behavior: Option<BehaviorParams>,
    /// The file's `mapper: (…)` section, fields it leaves out at their library defaults (unless
    /// [`PhysicsRunParams::mapper`] is set, its runs use it over the error model and r* they
    /// derive, see [`ScenarioInfo::mapper_fields`]). Left out when the file has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mapper: Option<MapperParams>,
    /// The top-level fields that section gives, sorted: the error model and r* stay derived
    /// unless `odometry` or `r_star` is among them. Left out when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mapper_fields: Vec<String>,
    /// The distance from the wall its runs start at, metres, when its file's `start:
    /// Auto(follow_distance: …)` differs from the follow distance of the behaviour its runs use
    /// (each run's `start_follow_distance` of `result.json`,
    /// [`crate::physics_run::start_follow_distance`]). Left out otherwise, as the start is then
    /// the behaviour's (or a `Pose`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_follow_distance: Option<f64>,
}

/// The line under a table's title (and a picture's) that says which mapper settings its runs
/// were given (each scenario's `mapper` section with the command line's `--beta`, `--mapper`,
/// … over it); `None` when none were given, so a default table is as before.
#[must_use]
pub fn mapper_settings_line(h: &PhysicsSweepHeader) -> Option<String> {
    if let Some(p) = &h.params.mapper {
        let s = crate::mapper_overrides::non_default_settings(p, &[]);
        return Some(format!("Mapper settings (every run): {}.", s.join(", ")));
    }
    let given: Vec<(&str, String)> = h
        .scenarios
        .iter()
        .filter_map(|s| {
            let set = scenario_mapper_settings(h, s);
            (!set.is_empty()).then(|| (s.name.as_str(), set.join(", ")))
        })
        .collect();
    Some(match given.as_slice() {
        [] => return None,
        [(_, only)] if h.scenarios.len() == 1 => format!("Mapper settings: {only}."),
        [(_, first), ..]
            if given.len() == h.scenarios.len() && given.iter().all(|(_, s)| s == first) =>
        {
            format!("Mapper settings (every scenario): {first}.")
        }
        _ => {
            let each: Vec<String> = given.iter().map(|(n, s)| format!("{n}: {s}")).collect();
            format!("Mapper settings: {}.", each.join("; "))
        }
    })
}

/// The mapper settings the runs of scenario `s` of `h` were given, as [`mapper_settings_line`]
/// names them (`beta = 0.999`, sorted by key); empty when none were (the defaults).
#[must_use]
pub fn scenario_mapper_settings(h: &PhysicsSweepHeader, s: &ScenarioInfo) -> Vec<String> {
    match (&h.params.mapper, &s.mapper) {
        (Some(p), _) => crate::mapper_overrides::non_default_settings(p, &[]),
        (None, Some(p)) => crate::mapper_overrides::given_settings(p, &s.mapper_fields),
        (None, None) => Vec::new(),
    }
}

/// The `mapper_settings` column of [`csv`] and `compare::csv`: `Some` of each scenario's
/// settings (in `h.scenarios` order, joined with `; `, empty for one at the defaults) when any
/// scenario has some, `None` when none has: then the CSV has no such column and is as it was
/// before the column existed.
#[must_use]
pub fn csv_mapper_settings(h: &PhysicsSweepHeader) -> Option<Vec<String>> {
    let each: Vec<String> = h
        .scenarios
        .iter()
        .map(|s| scenario_mapper_settings(h, s).join("; "))
        .collect();
    each.iter().any(|s| !s.is_empty()).then_some(each)
}

/// [`CSV_HEADER`], with the `mapper_settings` column last when `settings` is `Some`.
#[must_use]
pub fn csv_header(settings: Option<&[String]>) -> String {
    match settings {
        Some(_) => format!("{CSV_HEADER},mapper_settings\n"),
        None => format!("{CSV_HEADER}\n"),
    }
}

/// A physics sweep's description: what every shard must agree on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSweepHeader {
    /// Sweep seed.
    pub seed: u64,
    /// Runs per cell.
    pub runs: u32,
    /// The scenarios, in column order.
    pub scenarios: Vec<ScenarioInfo>,
    /// Noise profile names, in row order (`own`: each scenario's own, [`ScenarioInfo::noise`]).
    pub noises: Vec<String>,
    /// Their parameters (`null` for `own`).
    pub noise_params: Vec<Option<NoiseParams>>,
    /// Settings of every run.
    pub params: PhysicsRunParams,
    /// The mapper variants run side by side ([`PhysicsSweepConfig::variants`]), each over the
    /// mapper settings of `scenarios`; left out when none were.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variants: Vec<Variant>,
}

/// What the table needs of one physics run (a shard stores these).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsRunSummary {
    /// The run's seed.
    pub seed: u64,
    /// Loop-closing outcome.
    pub outcome: Outcome,
    /// Why the run ended.
    pub end: EndReason,
    /// Corner detection scores.
    pub detection: DetectionScore,
    /// Odometry error over the edges.
    pub edges: EdgeErrors,
    /// Distance between the true and the dead-reckoned position at the last trajectory sample,
    /// metres (`None` without a trajectory).
    pub final_drift_m: Option<f64>,
    /// Times the chassis began touching a wall.
    pub wall_contacts: u64,
    /// Time spent touching walls, seconds.
    pub contact_time_s: f64,
    /// Simulated time at the end, seconds.
    pub time_s: f64,
    /// True distance travelled, metres.
    pub distance_m: f64,
    /// Laps completed.
    pub laps: f64,
    /// Simulated time of acceptance, seconds (if a hypothesis was accepted).
    pub accepted_time_s: Option<f64>,
    /// True distance travelled by acceptance, metres.
    pub accepted_distance_m: Option<f64>,
}

impl From<&PhysicsRunResult> for PhysicsRunSummary {
    fn from(r: &PhysicsRunResult) -> Self {
        Self {
            seed: r.seed,
            outcome: r.outcome,
            end: r.end,
            detection: r.detection,
            edges: r.edges,
            final_drift_m: r
                .trajectory
                .last()
                .map(|p| (p.truth.x - p.odometry.x).hypot(p.truth.y - p.odometry.y)),
            wall_contacts: r.wall_contacts,
            contact_time_s: r.contact_time_s,
            time_s: r.time_s,
            distance_m: r.distance_m,
            laps: r.laps,
            accepted_time_s: r.accepted.map(|a| a.time_s),
            accepted_distance_m: r.accepted.map(|a| a.distance_m),
        }
    }
}

/// Statistics over a group of physics runs (a cell, a scenario, a profile, or everything).
///
/// Detection and odometry scores are pooled over the group's corners and edges (not averages of
/// per-run ratios), so runs with more corners weigh more.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsStats {
    /// Runs.
    pub runs: u32,
    /// Loop-closing outcomes.
    pub counts: OutcomeCounts,
    /// Percentage closed correctly.
    pub percent_correct: f64,
    /// Its 95 % Wilson interval.
    pub percent_correct_ci95: (f64, f64),
    /// Percentage that accepted an incorrect hypothesis.
    pub percent_false_alarm: f64,
    /// Corner events reported.
    pub detected: u32,
    /// Of them matched to the next true corner(s).
    pub correct_detections: u32,
    /// Unmatched or duplicate detections.
    pub spurious: u32,
    /// True corners passed undetected.
    pub missed: u32,
    /// Σ correct / Σ detected (1 when nothing was detected).
    pub precision: f64,
    /// Σ correct / Σ (correct + missed) (1 when nothing was due).
    pub recall: f64,
    /// Odometry error per metre: root mean square, over every scored edge, of the relative error
    /// of the measured edge length ((measured − true travel) / true travel, m per m).
    pub odometry_error_per_m: f64,
    /// Mean relative edge-length error (the bias), m per m.
    pub odometry_bias_per_m: f64,
    /// RMS heading-change error over the scored corners, degrees.
    pub turn_error_rms_deg: f64,
    /// Mean over runs of the dead-reckoning position error at the end divided by the distance
    /// travelled, m per m (`None` if no run had a trajectory).
    pub drift_per_m: Option<f64>,
    /// Runs that accepted a hypothesis (correctly or not).
    pub accepted: u32,
    /// Mean simulated time to a correct closing, seconds (over correct runs).
    pub mean_time_to_close_s: Option<f64>,
    /// Mean true distance travelled to a correct closing, metres (over correct runs).
    pub mean_distance_to_close_m: Option<f64>,
    /// Wall contacts per run.
    pub wall_contacts_per_run: f64,
    /// Time touching walls per run, seconds.
    pub contact_time_per_run_s: f64,
    /// Simulated time per run, seconds.
    pub mean_time_s: f64,
    /// True distance per run, metres.
    pub mean_distance_m: f64,
}

fn mean(sum: f64, n: usize) -> Option<f64> {
    (n > 0).then(|| sum / n as f64)
}

fn ratio(k: u32, n: u32) -> f64 {
    if n == 0 {
        1.0
    } else {
        f64::from(k) / f64::from(n)
    }
}

impl PhysicsStats {
    /// Statistics of `runs`, accumulated in the order given.
    #[must_use]
    pub fn of<'a>(runs: impl IntoIterator<Item = &'a PhysicsRunSummary>) -> Self {
        let mut counts = OutcomeCounts::default();
        let (mut detected, mut correct, mut spurious, mut missed) = (0u32, 0u32, 0u32, 0u32);
        let (mut edges, mut rel_sum, mut rel_sq) = (0u32, 0.0, 0.0);
        let (mut turns, mut turn_sq) = (0u32, 0.0);
        let (mut drift, mut drift_n) = (0.0, 0usize);
        let (mut close_t, mut close_d, mut close_n) = (0.0, 0.0, 0usize);
        let (mut accepted, mut contacts, mut contact_t) = (0u32, 0u64, 0.0);
        let (mut time, mut dist, mut n) = (0.0, 0.0, 0usize);
        for r in runs {
            n += 1;
            counts.add(r.outcome);
            detected += r.detection.detected;
            correct += r.detection.correct;
            spurious += r.detection.spurious;
            missed += r.detection.missed;
            let e = f64::from(r.edges.edges);
            edges += r.edges.edges;
            rel_sum += r.edges.mean_relative * e;
            rel_sq += r.edges.rms_relative.powi(2) * e;
            turns += r.edges.turns;
            turn_sq += r.edges.turn_rms_deg.powi(2) * f64::from(r.edges.turns);
            if let (Some(d), true) = (r.final_drift_m, r.distance_m > 0.0) {
                drift += d / r.distance_m;
                drift_n += 1;
            }
            if r.accepted_time_s.is_some() {
                accepted += 1;
            }
            if let (Outcome::Correct, Some(t), Some(d)) =
                (r.outcome, r.accepted_time_s, r.accepted_distance_m)
            {
                close_t += t;
                close_d += d;
                close_n += 1;
            }
            contacts += r.wall_contacts;
            contact_t += r.contact_time_s;
            time += r.time_s;
            dist += r.distance_m;
        }
        let (lo, hi) = counts.wilson_correct();
        let per_run = |x: f64| mean(x, n).unwrap_or(0.0);
        Self {
            runs: n as u32,
            counts,
            percent_correct: 100.0 * counts.fraction_correct(),
            percent_correct_ci95: (100.0 * lo, 100.0 * hi),
            percent_false_alarm: 100.0 * counts.fraction_incorrect(),
            detected,
            correct_detections: correct,
            spurious,
            missed,
            precision: ratio(correct, detected),
            recall: ratio(correct, correct + missed),
            odometry_error_per_m: mean(rel_sq, edges as usize).map_or(0.0, f64::sqrt),
            odometry_bias_per_m: mean(rel_sum, edges as usize).unwrap_or(0.0),
            turn_error_rms_deg: mean(turn_sq, turns as usize).map_or(0.0, f64::sqrt),
            drift_per_m: mean(drift, drift_n),
            accepted,
            mean_time_to_close_s: mean(close_t, close_n),
            mean_distance_to_close_m: mean(close_d, close_n),
            wall_contacts_per_run: per_run(contacts as f64),
            contact_time_per_run_s: per_run(contact_t),
            mean_time_s: per_run(time),
            mean_distance_m: per_run(dist),
        }
    }
}

/// One cell: a scenario under one noise profile (under one variant).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsCell {
    /// The variant, in a sweep of variants; left out otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// Scenario name.
    pub scenario: String,
    /// Noise profile name.
    pub noise: String,
    /// Statistics of the cell's runs.
    pub stats: PhysicsStats,
}

/// Totals over one scenario or one profile (of one variant), or over one variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsTotal {
    /// The variant, in a sweep of variants; left out otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub variant: Option<Variant>,
    /// The scenario or profile name.
    pub name: String,
    /// Statistics of its runs.
    pub stats: PhysicsStats,
}

/// Everything a physics sweep produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicsSweepResult {
    /// What was swept.
    pub header: PhysicsSweepHeader,
    /// Every cell, ordered (variant →) scenario → noise profile.
    pub cells: Vec<PhysicsCell>,
    /// Totals per scenario, in column order (per variant, then scenario).
    pub scenario_totals: Vec<PhysicsTotal>,
    /// Totals per noise profile, in row order (per variant, then profile).
    pub noise_totals: Vec<PhysicsTotal>,
    /// Totals over every run (of every variant).
    pub overall: PhysicsStats,
    /// Totals per variant, in the header's order (`name` the variant's); left out without
    /// variants.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub variant_totals: Vec<PhysicsTotal>,
}

impl PhysicsSweepResult {
    /// The table from every run's summary in job order ((variant →) scenario → profile → run).
    #[must_use]
    pub fn assemble(header: PhysicsSweepHeader, runs: &[PhysicsRunSummary]) -> Self {
        let (k, m, n) = (
            header.runs as usize,
            header.noises.len(),
            header.scenarios.len(),
        );
        // `None`: the one table of a sweep without variants.
        let variants: Vec<Option<Variant>> = if header.variants.is_empty() {
            vec![None]
        } else {
            header.variants.iter().copied().map(Some).collect()
        };
        let (mut cells, mut scenario_totals, mut noise_totals) =
            (Vec::new(), Vec::new(), Vec::new());
        let mut variant_totals = Vec::new();
        for (v, &variant) in variants.iter().enumerate() {
            let of_variant = &runs[v * n * m * k..(v + 1) * n * m * k];
            let cell_runs = |s: usize, p: usize| &of_variant[(s * m + p) * k..(s * m + p + 1) * k];
            for (s, info) in header.scenarios.iter().enumerate() {
                for (p, noise) in header.noises.iter().enumerate() {
                    cells.push(PhysicsCell {
                        variant,
                        scenario: info.name.clone(),
                        noise: noise.clone(),
                        stats: PhysicsStats::of(cell_runs(s, p)),
                    });
                }
            }
            scenario_totals.extend(header.scenarios.iter().enumerate().map(|(s, info)| {
                PhysicsTotal {
                    variant,
                    name: info.name.clone(),
                    stats: PhysicsStats::of((0..m).flat_map(|p| cell_runs(s, p))),
                }
            }));
            noise_totals.extend(
                header
                    .noises
                    .iter()
                    .enumerate()
                    .map(|(p, noise)| PhysicsTotal {
                        variant,
                        name: noise.clone(),
                        stats: PhysicsStats::of((0..n).flat_map(|s| cell_runs(s, p))),
                    }),
            );
            if let Some(v) = variant {
                variant_totals.push(PhysicsTotal {
                    variant,
                    name: v.name().to_string(),
                    stats: PhysicsStats::of(of_variant),
                });
            }
        }
        Self {
            overall: PhysicsStats::of(runs),
            header,
            cells,
            scenario_totals,
            noise_totals,
            variant_totals,
        }
    }

    /// The cell of a scenario and a profile (of the first variant, in a sweep of variants).
    #[must_use]
    pub fn cell(&self, scenario: &str, noise: &str) -> Option<&PhysicsCell> {
        self.cells
            .iter()
            .find(|c| c.scenario == scenario && c.noise == noise)
    }

    /// The cell of a scenario and a profile under `variant` (`None`: a sweep without variants).
    #[must_use]
    pub fn variant_cell(
        &self,
        variant: Option<Variant>,
        scenario: &str,
        noise: &str,
    ) -> Option<&PhysicsCell> {
        self.cells
            .iter()
            .find(|c| c.variant == variant && c.scenario == scenario && c.noise == noise)
    }

    /// The totals over `variant`'s runs (`None`: over every run, [`Self::overall`]).
    #[must_use]
    pub fn overall_of(&self, variant: Option<Variant>) -> &PhysicsStats {
        self.variant_totals
            .iter()
            .find(|t| variant.is_some() && t.variant == variant)
            .map_or(&self.overall, |t| &t.stats)
    }

    /// The tables of the result: `[None]` without variants, else each variant.
    #[must_use]
    pub fn tables(&self) -> Vec<Option<Variant>> {
        if self.header.variants.is_empty() {
            vec![None]
        } else {
            self.header.variants.iter().copied().map(Some).collect()
        }
    }
}

impl PhysicsSweepConfig {
    /// Total number of runs.
    #[must_use]
    pub fn total_runs(&self) -> u64 {
        (self.variants.len().max(1) as u64)
            .saturating_mul(self.scenarios.len() as u64)
            .saturating_mul(self.noises.len() as u64)
            .saturating_mul(u64::from(self.runs))
    }

    /// Check the sweep before any work.
    pub fn validate(&self) -> Result<(), PhysicsSweepError> {
        if self.scenarios.is_empty() {
            return Err(PhysicsSweepError::Empty("no scenarios"));
        }
        if self.noises.is_empty() {
            return Err(PhysicsSweepError::Empty("no noise profiles"));
        }
        if self.runs == 0 {
            return Err(PhysicsSweepError::Empty("no runs per cell"));
        }
        if self.total_runs() > crate::sweep::MAX_TOTAL_RUNS {
            return Err(PhysicsSweepError::TooManyRuns(self.total_runs()));
        }
        for (i, s) in self.scenarios.iter().enumerate() {
            if self.scenarios[..i].iter().any(|o| o.name == s.name) {
                return Err(PhysicsSweepError::DuplicateScenario(s.name.clone()));
            }
        }
        if let Some(logs) = &self.logs {
            if logs.scenario_files.len() != self.scenarios.len() {
                return Err(PhysicsSweepError::LogFiles {
                    files: logs.scenario_files.len(),
                    scenarios: self.scenarios.len(),
                });
            }
            let noise = self.noises[0].name();
            for (i, s) in self.scenarios.iter().enumerate() {
                let path = logs.path(&s.name, &noise, 0, self.runs);
                if self.scenarios[..i]
                    .iter()
                    .any(|o| logs.path(&o.name, &noise, 0, self.runs) == path)
                {
                    return Err(PhysicsSweepError::LogClash(path));
                }
            }
        }
        for (i, row) in self.noises.iter().enumerate() {
            let name = row.name();
            if self.noises[..i].iter().any(|o| o.name() == name) {
                return Err(PhysicsSweepError::DuplicateNoise(name));
            }
            if let Some(logs) = &self.logs {
                let path = logs.path(&self.scenarios[0].name, &name, 0, self.runs);
                if self.noises[..i]
                    .iter()
                    .any(|o| logs.path(&self.scenarios[0].name, &o.name(), 0, self.runs) == path)
                {
                    return Err(PhysicsSweepError::LogClash(path));
                }
            }
            // The `own` row runs each scenario's profile, checked when its file was loaded.
            if let NoiseRow::Profile(p) = row {
                if let Err((field, reason)) = p.params().validate() {
                    return Err(PhysicsSweepError::Noise {
                        name,
                        field,
                        reason,
                    });
                }
            }
        }
        for (i, &v) in self.variants.iter().enumerate() {
            if self.variants[..i].contains(&v) {
                return Err(PhysicsSweepError::DuplicateVariant(v));
            }
            // Checked once here rather than by the first run of each.
            for s in &self.scenarios {
                self.variant_scenario(s, Some(v))?;
            }
        }
        Ok(())
    }

    /// `base` under `variant` ([`Variant::apply`] over its mapper settings, as the override
    /// `variant=NAME` does); `base` itself for `None`.
    fn variant_scenario(
        &self,
        base: &Scenario,
        variant: Option<Variant>,
    ) -> Result<Scenario, PhysicsSweepError> {
        let Some(v) = variant else {
            return Ok(base.clone());
        };
        base.clone()
            .with_mapper_overrides(&[format!("variant={}", v.name())])
            .map_err(|source| PhysicsSweepError::Variant {
                scenario: base.name.clone(),
                variant: v,
                source,
            })
    }

    /// The sweep's description.
    #[must_use]
    pub fn header(&self) -> PhysicsSweepHeader {
        PhysicsSweepHeader {
            seed: self.seed,
            runs: self.runs,
            scenarios: self
                .scenarios
                .iter()
                .map(|s| ScenarioInfo {
                    name: s.name.clone(),
                    limits: s.limits,
                    physics: s.physics,
                    noise: s.noise,
                    behavior: s
                        .behavior
                        .as_ref()
                        .map(|_| scenario_behavior(s, &self.params.behavior)),
                    mapper: s.mapper.clone(),
                    mapper_fields: s.mapper_fields.clone(),
                    start_follow_distance: start_follow_distance(
                        s,
                        &scenario_behavior(s, &self.params.behavior),
                    ),
                })
                .collect(),
            noises: self.noises.iter().map(NoiseRow::name).collect(),
            noise_params: self
                .noises
                .iter()
                .map(|row| match row {
                    NoiseRow::Profile(p) => Some(p.params()),
                    NoiseRow::Own => None,
                })
                .collect(),
            params: self.params.clone(),
            variants: self.variants.clone(),
        }
    }

    /// Job `job`'s variant (`None` without variants), scenario (its index), profile and run
    /// number ((variant →) scenario → profile → run order).
    fn job(&self, job: u64) -> (Option<Variant>, usize, NoiseRow, u32) {
        let runs = u64::from(self.runs);
        let m = self.noises.len() as u64;
        let n = self.scenarios.len() as u64;
        let run = (job % runs) as u32;
        let row = self.noises[((job / runs) % m) as usize];
        let column = ((job / runs / m) % n) as usize;
        let variant = self.variants.get((job / runs / m / n) as usize).copied();
        (variant, column, row, run)
    }

    /// The log job `job` writes ([`crate::sweep_log`]), if the sweep records logs. `job` must
    /// be below [`Self::total_runs`].
    #[must_use]
    pub fn log_path(&self, job: u64) -> Option<PathBuf> {
        let logs = self.logs.as_ref()?;
        let (variant, column, row, run) = self.job(job);
        let scenario = &self.scenarios[column].name;
        Some(match variant {
            None => logs.path(scenario, &row.name(), run, self.runs),
            Some(v) => logs.variant_path(scenario, &row.name(), v.name(), run, self.runs),
        })
    }

    /// Do job `job` ((variant →) scenario → profile → run order). The seed does not depend on
    /// the variant: every variant runs the same scenario under the same noise.
    pub(crate) fn run_job(&self, job: u64) -> Result<PhysicsRunSummary, PhysicsSweepError> {
        let (variant, column, row, run) = self.job(job);
        let base = &self.scenarios[column];
        let seed = physics_run_seed(self.seed, &base.name, &row.name(), u64::from(run));
        let scenario = self
            .variant_scenario(base, variant)?
            .with_seed(seed)
            .with_noise(row.for_scenario(base));
        let result = match (&self.logs, self.log_path(job)) {
            (Some(logs), Some(path)) => logs
                .record_run(&path, &logs.scenario_files[column], &scenario, &self.params)
                .map_err(|e| PhysicsSweepError::Log {
                    path,
                    source: Box::new(e),
                })?,
            _ => run_physics(&scenario, &self.params),
        };
        result
            .map(|r| PhysicsRunSummary::from(&r))
            .map_err(|source| PhysicsSweepError::Run {
                scenario: base.name.clone(),
                noise: row.name(),
                variant,
                run,
                seed,
                source: Box::new(source),
            })
    }
}

/// Run a physics sweep. `progress` is called once per finished run, from worker threads.
pub fn run_physics_sweep(
    config: &PhysicsSweepConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<PhysicsSweepResult, PhysicsSweepError> {
    config.validate()?;
    // `validate` capped the total at `MAX_TOTAL_RUNS`, which fits a usize.
    let runs = map_in_order(config.total_runs() as usize, |job| {
        let r = config.run_job(job as u64);
        progress();
        r
    })?;
    Ok(PhysicsSweepResult::assemble(config.header(), &runs))
}

/// The header of [`csv`] and `compare::csv`: the scenario, the noise profile, then every
/// [`PhysicsStats`] field (ratios as the JSON has them: m per m, not %).
pub const CSV_HEADER: &str = "scenario,noise,runs,correct,incorrect,not_made,undecided,\
percent_correct,percent_correct_ci95_low,percent_correct_ci95_high,percent_false_alarm,\
detected,correct_detections,spurious,missed,precision,recall,odometry_error_per_m,\
odometry_bias_per_m,turn_error_rms_deg,drift_per_m,accepted,mean_time_to_close_s,\
mean_distance_to_close_m,wall_contacts_per_run,contact_time_per_run_s,mean_time_s,\
mean_distance_m";

/// One CSV row of `stats` (fields of [`CSV_HEADER`]; a statistic without a value is empty).
/// Numbers are written in full (Rust's shortest exact form), so the CSV holds what the JSON does.
#[must_use]
pub fn csv_row(scenario: &str, noise: &str, stats: &PhysicsStats) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    let c = &stats.counts;
    [
        crate::report::csv_field(scenario),
        crate::report::csv_field(noise),
        stats.runs.to_string(),
        c.correct.to_string(),
        c.incorrect.to_string(),
        c.not_made.to_string(),
        c.undecided.to_string(),
        stats.percent_correct.to_string(),
        stats.percent_correct_ci95.0.to_string(),
        stats.percent_correct_ci95.1.to_string(),
        stats.percent_false_alarm.to_string(),
        stats.detected.to_string(),
        stats.correct_detections.to_string(),
        stats.spurious.to_string(),
        stats.missed.to_string(),
        stats.precision.to_string(),
        stats.recall.to_string(),
        stats.odometry_error_per_m.to_string(),
        stats.odometry_bias_per_m.to_string(),
        stats.turn_error_rms_deg.to_string(),
        opt(stats.drift_per_m),
        stats.accepted.to_string(),
        opt(stats.mean_time_to_close_s),
        opt(stats.mean_distance_to_close_m),
        stats.wall_contacts_per_run.to_string(),
        stats.contact_time_per_run_s.to_string(),
        stats.mean_time_s.to_string(),
        stats.mean_distance_m.to_string(),
    ]
    .join(",")
}

/// One CSV row per cell (scenario × noise profile), in the JSON's order, with every statistic
/// of the cell ([`CSV_HEADER`]): the per-setting table a study plots from. When any scenario's
/// runs were given mapper settings, a last column `mapper_settings` says which, per row
/// ([`csv_mapper_settings`]), so that the files of a β study tell themselves apart.
/// A sweep of variants has a first column `variant`, the cell's; without variants there is no
/// such column.
#[must_use]
pub fn csv(result: &PhysicsSweepResult) -> String {
    csv_of(
        &result.header,
        result
            .cells
            .iter()
            .map(|c| (c.variant, c.scenario.as_str(), c.noise.as_str(), &c.stats)),
    )
}

/// The CSV of [`csv`] from its rows, `(variant, scenario, noise, stats)`: shared with
/// `compare::csv`, so that a comparison's file is that of its one-scenario sweep, with or
/// without variants.
pub(crate) fn csv_of<'a>(
    h: &PhysicsSweepHeader,
    rows: impl IntoIterator<Item = (Option<Variant>, &'a str, &'a str, &'a PhysicsStats)>,
) -> String {
    let settings = csv_mapper_settings(h);
    let labelled = !h.variants.is_empty();
    let mut out = csv_header(settings.as_deref());
    if labelled {
        out.insert_str(0, "variant,");
    }
    for (variant, scenario, noise, stats) in rows {
        if let (true, Some(v)) = (labelled, variant) {
            out.push_str(v.name());
            out.push(',');
        }
        out.push_str(&csv_row(scenario, noise, stats));
        if let Some(each) = &settings {
            let of = h.scenarios.iter().position(|s| s.name == scenario);
            out.push(',');
            out.push_str(&crate::report::csv_field(
                of.map_or("", |i| each[i].as_str()),
            ));
        }
        out.push('\n');
    }
    out
}

/// The markdown report: the Fig. 3 table (rows noise profiles, columns scenarios, cells
/// `correct/incorrect/not made[/undecided]`), then one line of physical scores per profile. A
/// sweep of variants has one such table per variant, then the variants side by side.
#[must_use]
pub fn markdown(result: &PhysicsSweepResult) -> String {
    let h = &result.header;
    let mut out = String::new();
    for variant in result.tables() {
        let _ = writeln!(
            out,
            "### Physics sweep{} — {} runs a cell, seed {}{}\n",
            variant.map_or(String::new(), |v| format!(", variant `{v}`")),
            h.runs,
            h.seed,
            h.params
                .max_laps
                .map_or(String::new(), |l| format!(", lap limit {l}"))
        );
        table(&mut out, result, variant);
    }
    if !h.variants.is_empty() {
        out.push_str(&variants_side_by_side(&result.variant_totals));
    }
    out.push_str(STATS_COLUMNS);
    out
}

/// The variants side by side, one row per variant total (% correct with its 95 % CI, % false
/// alarm, not made, undecided), under its heading: the end of [`markdown`] and of
/// `compare::markdown` for a run of several variants.
#[must_use]
pub fn variants_side_by_side(totals: &[PhysicsTotal]) -> String {
    let mut out = String::from("### Variants side by side\n\n");
    out.push_str(
        "| variant | % correct (95 % CI) | % false alarm | not made | undecided |\n\
         |---|---:|---:|---:|---:|\n",
    );
    for t in totals {
        let s = &t.stats;
        let _ = writeln!(
            out,
            "| `{}` | {:.2} ({:.2}–{:.2}) | {:.2} | {} | {} |",
            t.name,
            s.percent_correct,
            s.percent_correct_ci95.0,
            s.percent_correct_ci95.1,
            s.percent_false_alarm,
            s.counts.not_made,
            s.counts.undecided
        );
    }
    out.push('\n');
    out
}

/// One table of [`markdown`] after its title: the grid of `variant`'s cells (`None`: the
/// sweep's, without variants), then its profiles' physical scores.
fn table(out: &mut String, result: &PhysicsSweepResult, variant: Option<Variant>) {
    let h = &result.header;
    if let Some(line) = mapper_settings_line(h) {
        let _ = writeln!(out, "{line}\n");
    }
    out.push_str("| noise |");
    for s in &h.scenarios {
        let _ = write!(out, " {} |", s.name);
    }
    out.push_str(" **all** |\n|---|");
    for _ in &h.scenarios {
        out.push_str(":---:|");
    }
    out.push_str(":---:|\n");
    let noise_totals: Vec<&PhysicsTotal> = result
        .noise_totals
        .iter()
        .filter(|t| t.variant == variant)
        .collect();
    for (noise, total) in h.noises.iter().zip(&noise_totals) {
        let _ = write!(out, "| {noise} |");
        for s in &h.scenarios {
            let cell = result.variant_cell(variant, &s.name, noise);
            let _ = write!(
                out,
                " {} |",
                cell.map_or("–".into(), |c| c.stats.counts.cell())
            );
        }
        let _ = writeln!(
            out,
            " {} ({:.1} %) |",
            total.stats.counts.cell(),
            total.stats.percent_correct
        );
    }
    out.push_str("| **all** |");
    for t in result
        .scenario_totals
        .iter()
        .filter(|t| t.variant == variant)
    {
        let _ = write!(
            out,
            " {} ({:.1} %) |",
            t.stats.counts.cell(),
            t.stats.percent_correct
        );
    }
    let overall = result.overall_of(variant);
    let _ = writeln!(
        out,
        " {} ({:.1} %) |\n",
        overall.counts.cell(),
        overall.percent_correct
    );
    out.push_str(
        "Cells: correct / incorrect accepted / correct never made[ / undecided at the limit].\n\n",
    );
    out.push_str(&stats_table(
        "noise",
        noise_totals
            .iter()
            .map(|t| (t.name.as_str(), &t.stats))
            .chain(std::iter::once(("**overall**", overall))),
    ));
    out.push('\n');
}

/// What each column of [`stats_table`] means, printed under it (the JSON fields are those of
/// [`PhysicsStats`]).
pub const STATS_COLUMNS: &str = "c/i/n/u: correct / incorrect accepted / correct never made / \
undecided. Precision: detected corners matched to a true corner of the same type (within the \
match tolerance, 0.45 m by default) over all detected; recall: matched over the true corners \
passed. Odometry error: RMS relative error of the measured edge lengths, % (cm per m); bias: \
their mean; turn error: RMS error of the measured heading change at the corners; drift: \
dead-reckoning position error at the end over the distance travelled; time (simulated) and true \
distance to close: mean over correct closings; wall contacts and sim time: mean per run.\n";

/// A table of [`PhysicsStats`], one row per `(label, stats)`.
#[must_use]
pub fn stats_table<'a>(
    label: &str,
    rows: impl IntoIterator<Item = (&'a str, &'a PhysicsStats)>,
) -> String {
    stats_table_labelled(&[label], rows.into_iter().map(|(l, s)| ([l], s)))
}

/// A table of [`PhysicsStats`] with several label columns (`noise`, `variant`), one row per
/// `(labels, stats)`, each row giving one label per column.
#[must_use]
pub fn stats_table_labelled<'a, L: AsRef<[&'a str]>>(
    labels: &[&str],
    rows: impl IntoIterator<Item = (L, &'a PhysicsStats)>,
) -> String {
    let mut out = String::new();
    for label in labels {
        let _ = write!(out, "| {label} ");
    }
    out.push_str(
        "| runs | c/i/n/u | % correct (95 % CI) | precision | recall | odometry error (% per m) | bias (% per m) | turn error (° rms) | drift (% per m) | time to close (s) | distance to close (m) | wall contacts/run | sim time/run (s) |\n",
    );
    for _ in labels {
        out.push_str("|---");
    }
    out.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    let opt = |x: Option<f64>, scale: f64, digits: usize| {
        x.map_or("–".to_string(), |v| format!("{:.*}", digits, v * scale))
    };
    for (names, s) in rows {
        for name in names.as_ref() {
            let _ = write!(out, "| {name} ");
        }
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} ({:.1}–{:.1}) | {:.3} | {:.3} | {:.2} | {:+.2} | {:.2} | {} | {} | {} | {:.2} | {:.0} |",
            s.runs,
            s.counts.cell(),
            s.percent_correct,
            s.percent_correct_ci95.0,
            s.percent_correct_ci95.1,
            s.precision,
            s.recall,
            100.0 * s.odometry_error_per_m,
            100.0 * s.odometry_bias_per_m,
            s.turn_error_rms_deg,
            opt(s.drift_per_m, 100.0, 2),
            opt(s.mean_time_to_close_s, 1.0, 0),
            opt(s.mean_distance_to_close_m, 1.0, 1),
            s.wall_contacts_per_run,
            s.mean_time_s,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(outcome: Outcome, edges: u32, rms: f64) -> PhysicsRunSummary {
        PhysicsRunSummary {
            seed: 0,
            outcome,
            end: EndReason::Closed,
            detection: DetectionScore {
                detected: 10,
                correct: 9,
                spurious: 1,
                missed: 1,
                precision: 0.9,
                recall: 0.9,
            },
            edges: EdgeErrors {
                edges,
                mean_relative: rms,
                rms_relative: rms,
                max_abs_m: 0.0,
                turns: edges,
                turn_rms_deg: 2.0,
            },
            final_drift_m: Some(1.0),
            wall_contacts: 3,
            contact_time_s: 1.0,
            time_s: 100.0,
            distance_m: 20.0,
            laps: 2.0,
            accepted_time_s: (outcome == Outcome::Correct).then_some(50.0),
            accepted_distance_m: (outcome == Outcome::Correct).then_some(10.0),
        }
    }

    #[test]
    fn stats_pool_over_edges_and_corners() {
        let runs = [
            summary(Outcome::Correct, 1, 0.1),
            summary(Outcome::CorrectNeverMade, 3, 0.2),
        ];
        let s = PhysicsStats::of(&runs);
        assert_eq!(s.runs, 2);
        assert_eq!(s.counts.correct, 1);
        assert!((s.precision - 0.9).abs() < 1e-12 && (s.recall - 0.9).abs() < 1e-12);
        // Pooled: sqrt((1·0.01 + 3·0.04) / 4).
        assert!((s.odometry_error_per_m - (0.13f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!((s.odometry_bias_per_m - 0.7 / 4.0).abs() < 1e-12);
        assert!((s.turn_error_rms_deg - 2.0).abs() < 1e-12);
        assert_eq!(s.drift_per_m, Some(0.05));
        assert_eq!(s.mean_time_to_close_s, Some(50.0));
        assert_eq!(s.accepted, 1);
        assert!((s.wall_contacts_per_run - 3.0).abs() < 1e-12);
        // An empty group is well defined.
        let e = PhysicsStats::of(&[]);
        assert_eq!(e.runs, 0);
        assert_eq!((e.precision, e.recall), (1.0, 1.0));
        assert_eq!(e.mean_time_to_close_s, None);
    }

    #[test]
    fn seeds_differ_by_profile_and_run() {
        let a = physics_run_seed(1, "w1-room", "paper:8", 0);
        assert_eq!(a, physics_run_seed(1, "w1-room", "paper:8", 0));
        assert_ne!(a, physics_run_seed(1, "w1-room", "paper:10", 0));
        assert_ne!(a, physics_run_seed(1, "w1-room", "paper:8", 1));
        assert_ne!(a, physics_run_seed(1, "w2-l-room", "paper:8", 0));
    }
}
