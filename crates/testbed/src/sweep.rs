//! The paper's Fig. 3 experiment as a sweep: worlds × σ% × runs (× variants), run in parallel with
//! rayon. Each run's seed depends only on (sweep seed, world name, σ%, run number) — see
//! [`crate::seed`] — and results are gathered in job order, so the table is identical whatever the
//! number of threads.

use std::path::PathBuf;

use crate::parallel::map_in_order;
use mapper::{MapperParams, OdometryModel};
use serde::{Deserialize, Serialize};
use sim::ideal::IdealNoise;
use world::Circuit;

use crate::ideal_run::{run_ideal, IdealRun, RunLimits};
use crate::seed::run_seed;
use crate::{Outcome, OutcomeCounts, TestbedError, Variant};

/// The most runs one sweep or comparison may have (all cells together; a shard counts the whole
/// sweep). `cornerbot` refuses more before any work, and so do [`run_sweep`]
/// ([`crate::TestbedError::TooManyRuns`]) and a physics sweep: the job list alone would take
/// gigabytes, and the runs days.
pub const MAX_TOTAL_RUNS: u64 = 10_000_000;

/// A world taking part in a sweep.
#[derive(Clone, Debug)]
pub struct SweepWorld {
    /// The world's name (from its file); also part of every run seed.
    pub name: String,
    /// Where it was loaded from, for the record.
    pub source: Option<PathBuf>,
    /// The ground-truth circumnavigation that is traversed.
    pub circuit: Circuit,
}

/// How the radius r* of eq. 6 is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RStar {
    /// From the world: `fraction` × the distance from v_0 to the nearest other corner of the same
    /// kind on the followed wall. The paper's r* is the radius of a ball around v_0 "within which
    /// no other structurally similar vertex can exist" (Sec. III-B); with fraction 0.5 every point
    /// of the ball is nearer v_0 than any other candidate.
    FromWorld {
        /// Fraction of the nearest same-kind distance (0 < fraction <= 1).
        fraction: f64,
    },
    /// A fixed radius in metres.
    Fixed(f64),
}

impl Default for RStar {
    fn default() -> Self {
        RStar::FromWorld { fraction: 0.5 }
    }
}

impl RStar {
    /// The radius for one world's circuit.
    #[must_use]
    pub fn for_circuit(self, circuit: &Circuit) -> f64 {
        match self {
            RStar::Fixed(r) => r,
            RStar::FromWorld { fraction } => fraction * nearest_same_kind(circuit),
        }
    }
}

/// Distance from the start corner to the nearest other corner of its kind (infinite if none).
#[must_use]
pub fn nearest_same_kind(circuit: &Circuit) -> f64 {
    let Some(start) = circuit.corners.first() else {
        return f64::INFINITY;
    };
    circuit.corners[1..]
        .iter()
        .filter(|c| c.kind == start.kind)
        .map(|c| (c.position[0] - start.position[0]).hypot(c.position[1] - start.position[1]))
        .fold(f64::INFINITY, f64::min)
}

/// What to sweep.
#[derive(Clone, Debug)]
pub struct SweepConfig {
    /// The worlds, in table order.
    pub worlds: Vec<SweepWorld>,
    /// Odometry error levels σ%, in percent of the measured length (Fig. 3 rows).
    pub sigmas: Vec<f64>,
    /// Runs per cell.
    pub runs: u32,
    /// Sweep seed.
    pub seed: u64,
    /// Mapper variants to run side by side (every variant sees the same noise).
    pub variants: Vec<Variant>,
    /// Mapper parameters other than the variant, r* and the error model (which follows σ%).
    pub base_params: MapperParams,
    /// How r* (eq. 6) is chosen for each world.
    pub r_star: RStar,
    /// Turn error as a multiple of σ%: σ_θ = turn_scale · σ% · |turn|, in the simulator and in the
    /// mapper's error model alike. 1 is the default reading of algorithm-notes.md; the Fig. 3
    /// caption only speaks of lengths, which is turn_scale = 0.
    pub turn_scale: f64,
    /// When a run gives up.
    pub limits: RunLimits,
}

impl SweepConfig {
    /// The paper's Fig. 3 protocol on `worlds`, with `cornerbot sweep`'s defaults: σ% 4, 6, …,
    /// 16, 10 runs a cell, seed 1, the `paper` variant, default mapper parameters, r* from each
    /// world ([`RStar::default`]), turn errors as large as length errors (turn_scale 1), 10 laps.
    /// On the bundled paper worlds this is the README's table. Change any field before
    /// [`run_sweep`]; it is checked there.
    ///
    /// ```
    /// use cornerbot_testbed::sweep::{run_sweep, SweepConfig, SweepWorld};
    /// use cornerbot_testbed::world::World;
    ///
    /// // A 4 m × 3 m room, given inline (a world file holds the same RON).
    /// let room = World::from_ron_str(
    ///     "World(name: \"room\", boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)])",
    ///     "room.ron",
    /// )
    /// .unwrap();
    /// let world = SweepWorld {
    ///     name: room.name.clone(),
    ///     source: None,
    ///     circuit: room.default_circuit().unwrap(),
    /// };
    /// let config = SweepConfig { sigmas: vec![4.0], runs: 5, ..SweepConfig::fig3(vec![world]) };
    /// let result = run_sweep(&config, &|| {}).unwrap();
    /// let cell = &result.cells[0];
    /// assert_eq!((cell.world.as_str(), cell.sigma_percent), ("room", 4.0));
    /// assert_eq!(cell.counts.total(), 5);
    /// assert_eq!(result.variant_totals[0].counts, cell.counts); // one cell: the total
    /// ```
    #[must_use]
    pub fn fig3(worlds: Vec<SweepWorld>) -> Self {
        Self {
            worlds,
            sigmas: vec![4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0],
            runs: 10,
            seed: 1,
            variants: vec![Variant::Paper],
            base_params: MapperParams::default(),
            r_star: RStar::default(),
            turn_scale: 1.0,
            limits: RunLimits::default(),
        }
    }

    /// Total number of runs.
    #[must_use]
    pub fn total_runs(&self) -> u64 {
        (self.worlds.len() as u64)
            .saturating_mul(self.sigmas.len() as u64)
            .saturating_mul(u64::from(self.runs))
            .saturating_mul(self.variants.len() as u64)
    }

    /// The mapper parameters of one cell: the mapper knows the robot's error model (the paper's
    /// assumption, Sec. I-B), so its odometry model is the simulated σ%.
    #[must_use]
    pub fn params_for(
        &self,
        world: &SweepWorld,
        variant: Variant,
        sigma_percent: f64,
    ) -> MapperParams {
        cell_params(
            &self.base_params,
            self.r_star,
            &world.circuit,
            variant,
            error_model(sigma_percent, self.turn_scale),
        )
    }
}

/// The simulated error of a cell: σ% of each length, `turn_scale` · σ% of each turn.
#[must_use]
pub fn error_model(sigma_percent: f64, turn_scale: f64) -> IdealNoise {
    IdealNoise {
        sigma_length: sigma_percent / 100.0,
        sigma_turn: turn_scale * sigma_percent / 100.0,
    }
}

/// The mapper parameters of a run: the variant applied to `base`, r* for the world, and the
/// simulated error model (the mapper knows the robot's error model, Sec. I-B).
#[must_use]
pub fn cell_params(
    base: &MapperParams,
    r_star: RStar,
    circuit: &Circuit,
    variant: Variant,
    noise: IdealNoise,
) -> MapperParams {
    let mut p = variant.apply(base.clone());
    p.odometry = OdometryModel {
        sigma_length: noise.sigma_length,
        sigma_turn: noise.sigma_turn,
        ..OdometryModel::paper(0.0)
    };
    let r = r_star.for_circuit(circuit);
    if r.is_finite() {
        p.r_star = r;
    }
    p
}

/// One Fig. 3 cell: a world at one σ% under one variant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Variant name.
    pub variant: Variant,
    /// World name.
    pub world: String,
    /// σ% of the cell.
    pub sigma_percent: f64,
    /// Outcome counts.
    pub counts: OutcomeCounts,
    /// Mean number of measurements (corner events) until the run ended.
    pub mean_steps: f64,
    /// Mean number of measurements until acceptance, over runs that accepted a hypothesis.
    pub mean_steps_to_accept: Option<f64>,
    /// Mean number of hypotheses made per run.
    pub mean_hypotheses: f64,
    /// Mean self-similarity (total entropy, bits) of what was seen when runs ended.
    pub mean_entropy_bits: f64,
}

/// Totals over a group of cells (one world, one variant, or everything).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Total {
    /// Variant name.
    pub variant: Variant,
    /// World name, or `None` for the whole variant.
    pub world: Option<String>,
    /// Outcome counts.
    pub counts: OutcomeCounts,
    /// Percentage of runs closed correctly.
    pub percent_correct: f64,
    /// 95 % Wilson interval of the percentage correct.
    pub percent_correct_ci95: (f64, f64),
    /// Percentage of runs that accepted an incorrect hypothesis (false alarms).
    pub percent_false_alarm: f64,
    /// 95 % Wilson interval of the false-alarm percentage.
    pub percent_false_alarm_ci95: (f64, f64),
    /// Mean self-similarity (total entropy, bits) of what was seen when runs ended.
    pub mean_entropy_bits: f64,
}

/// Everything a sweep produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// Sweep seed.
    pub seed: u64,
    /// Runs per cell.
    pub runs: u32,
    /// σ% rows.
    pub sigmas: Vec<f64>,
    /// World names, in column order.
    pub worlds: Vec<String>,
    /// Variants, in order.
    pub variants: Vec<Variant>,
    /// Lap limit after which an undecided run ends.
    pub max_laps: u32,
    /// The mapper parameters of the first world, variant and σ% (the rest differ only in r*, the
    /// variant and σ%).
    pub params: MapperParams,
    /// How r* was chosen.
    pub r_star: RStar,
    /// Turn error as a multiple of σ%.
    pub turn_scale: f64,
    /// r* of each world, metres, in world order.
    pub r_star_per_world: Vec<f64>,
    /// Every cell, ordered variant → world → σ%.
    pub cells: Vec<Cell>,
    /// Totals per variant and world.
    pub world_totals: Vec<Total>,
    /// Totals per variant.
    pub variant_totals: Vec<Total>,
}

/// What a cell's statistics need of one run. A shard of a sweep stores these (see
/// [`crate::shard`]), so that merged shards give exactly the unsharded [`SweepResult`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// How the run ended.
    pub outcome: Outcome,
    /// Corner events fed to the mapper.
    pub steps: u32,
    /// Hypotheses made.
    pub hypotheses_made: u32,
    /// Self-similarity (total entropy, bits) of what was seen when the run ended.
    pub entropy_bits: f64,
    /// The measurement at which a hypothesis was accepted, if one was.
    pub accepted_at_vertex: Option<u32>,
}

impl From<&IdealRun> for RunSummary {
    fn from(r: &IdealRun) -> Self {
        Self {
            outcome: r.outcome,
            steps: r.steps,
            hypotheses_made: r.hypotheses_made,
            entropy_bits: r.self_similarity.total_bits,
            accepted_at_vertex: r.accepted.map(|a| a.at_vertex),
        }
    }
}

/// One run of a sweep, by its place in the table.
pub(crate) struct Job {
    variant: usize,
    world: usize,
    sigma: usize,
    run: u32,
}

impl SweepConfig {
    /// Check the configuration and every parameter set once, before any work.
    pub(crate) fn validate(&self) -> Result<(), TestbedError> {
        if self.worlds.is_empty() {
            return Err(TestbedError::EmptySweep("no worlds"));
        }
        if self.sigmas.is_empty() {
            return Err(TestbedError::EmptySweep("no σ% values"));
        }
        if self.variants.is_empty() {
            return Err(TestbedError::EmptySweep("no variants"));
        }
        if self.runs == 0 {
            return Err(TestbedError::EmptySweep("no runs per cell"));
        }
        if self.limits.max_laps == 0 {
            // Every run would end before its first corner, scored as never made.
            return Err(TestbedError::EmptySweep("a lap limit of 0 laps"));
        }
        for (i, w) in self.worlds.iter().enumerate() {
            // Names label the columns and are part of every run seed.
            if self.worlds[..i].iter().any(|o| o.name == w.name) {
                return Err(TestbedError::DuplicateWorld(w.name.clone()));
            }
        }
        for (i, &v) in self.variants.iter().enumerate() {
            // A variant's totals are found by its name, so a second one would double them.
            if self.variants[..i].contains(&v) {
                return Err(TestbedError::DuplicateVariant(v));
            }
        }
        for (i, &s) in self.sigmas.iter().enumerate() {
            // A σ% given twice runs the same seeds again: a repeated row, counted twice in
            // every total (as the physics sweep refuses a profile given twice).
            if self.sigmas[..i].contains(&s) {
                return Err(TestbedError::DuplicateSigma(s));
            }
        }
        // The job list is allocated whole: a total past the cap would abort the process.
        if self.total_runs() > MAX_TOTAL_RUNS {
            return Err(TestbedError::TooManyRuns(self.total_runs()));
        }
        if let Some(s) = self.sigmas.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            // σ% = 0 would give the mapper's error model σ̂ = 0 (eq. 7 divides by it).
            return Err(TestbedError::BadSigma(*s));
        }
        for w in &self.worlds {
            for &v in &self.variants {
                for &s in &self.sigmas {
                    self.params_for(w, v, s)
                        .validate()
                        .map_err(TestbedError::Params)?;
                }
            }
        }
        Ok(())
    }

    /// Every run, laid out variant → world → σ% → run (the order of the cells).
    pub(crate) fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::with_capacity(self.total_runs() as usize);
        for variant in 0..self.variants.len() {
            for world in 0..self.worlds.len() {
                for sigma in 0..self.sigmas.len() {
                    for run in 0..self.runs {
                        jobs.push(Job {
                            variant,
                            world,
                            sigma,
                            run,
                        });
                    }
                }
            }
        }
        jobs
    }

    /// Do one run. Its seed depends on the run's identity only (see [`crate::seed`]).
    pub(crate) fn run_job(&self, job: &Job) -> Result<RunSummary, TestbedError> {
        let world = &self.worlds[job.world];
        let sigma = self.sigmas[job.sigma];
        let params = self.params_for(world, self.variants[job.variant], sigma);
        let seed = run_seed(
            self.seed,
            &world.name,
            (sigma * 100.0).round() as u64,
            u64::from(job.run),
        );
        run_ideal(
            &world.circuit,
            error_model(sigma, self.turn_scale),
            &params,
            seed,
            self.limits,
            None,
        )
        .map(|r| RunSummary::from(&r))
    }

    /// The result's description of the sweep, with no cells or totals yet.
    pub(crate) fn header(&self) -> SweepResult {
        SweepResult {
            seed: self.seed,
            runs: self.runs,
            sigmas: self.sigmas.clone(),
            worlds: self.worlds.iter().map(|w| w.name.clone()).collect(),
            variants: self.variants.clone(),
            max_laps: self.limits.max_laps,
            params: self.params_for(&self.worlds[0], self.variants[0], self.sigmas[0]),
            r_star: self.r_star,
            turn_scale: self.turn_scale,
            r_star_per_world: self
                .worlds
                .iter()
                .map(|w| self.params_for(w, self.variants[0], self.sigmas[0]).r_star)
                .collect(),
            cells: Vec::new(),
            world_totals: Vec::new(),
            variant_totals: Vec::new(),
        }
    }
}

/// Run a sweep. `progress` is called once per finished run, from worker threads.
pub fn run_sweep(
    config: &SweepConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepResult, TestbedError> {
    config.validate()?;
    let jobs = config.jobs();
    let results: Vec<RunSummary> = map_in_order(jobs.len(), |i| {
        let r = config.run_job(&jobs[i]);
        progress();
        r
    })?;
    Ok(assemble(config.header(), &results))
}

/// Fill in the cells and totals of `header` (from [`SweepConfig::header`]) from the summaries of
/// every run, in job order (variant → world → σ% → run).
pub(crate) fn assemble(mut header: SweepResult, results: &[RunSummary]) -> SweepResult {
    let runs = header.runs as usize;
    let per_variant = header.worlds.len() * header.sigmas.len();
    let mut cells = Vec::new();
    // Each cell is one contiguous chunk of runs.
    for (index, chunk) in results.chunks(runs.max(1)).enumerate() {
        let mut counts = OutcomeCounts::default();
        let mut steps = 0.0;
        let mut accept_steps = Vec::new();
        let mut hyps = 0.0;
        let mut entropy = 0.0;
        for r in chunk {
            counts.add(r.outcome);
            steps += f64::from(r.steps);
            hyps += f64::from(r.hypotheses_made);
            entropy += r.entropy_bits;
            if let Some(a) = r.accepted_at_vertex {
                accept_steps.push(f64::from(a));
            }
        }
        let k = chunk.len().max(1) as f64;
        let in_variant = index % per_variant.max(1);
        cells.push(Cell {
            variant: header.variants[index / per_variant.max(1)],
            world: header.worlds[in_variant / header.sigmas.len()].clone(),
            sigma_percent: header.sigmas[in_variant % header.sigmas.len()],
            counts,
            mean_steps: steps / k,
            mean_steps_to_accept: (!accept_steps.is_empty())
                .then(|| accept_steps.iter().sum::<f64>() / accept_steps.len() as f64),
            mean_hypotheses: hyps / k,
            mean_entropy_bits: entropy / k,
        });
    }

    let mut world_totals = Vec::new();
    let mut variant_totals = Vec::new();
    for &variant in &header.variants {
        let of_variant: Vec<&Cell> = cells.iter().filter(|c| c.variant == variant).collect();
        for w in &header.worlds {
            let group: Vec<&Cell> = of_variant
                .iter()
                .copied()
                .filter(|c| &c.world == w)
                .collect();
            world_totals.push(total(variant, Some(w.clone()), &group));
        }
        variant_totals.push(total(variant, None, &of_variant));
    }
    header.cells = cells;
    header.world_totals = world_totals;
    header.variant_totals = variant_totals;
    header
}

fn total(variant: Variant, world: Option<String>, cells: &[&Cell]) -> Total {
    let mut counts = OutcomeCounts::default();
    let mut entropy = 0.0;
    for c in cells {
        counts.merge(&c.counts);
        entropy += c.mean_entropy_bits * f64::from(c.counts.total());
    }
    let (lo, hi) = counts.wilson_correct();
    let (flo, fhi) = counts.wilson_incorrect();
    Total {
        variant,
        world,
        counts,
        percent_correct: 100.0 * counts.fraction_correct(),
        percent_correct_ci95: (100.0 * lo, 100.0 * hi),
        percent_false_alarm: 100.0 * counts.fraction_incorrect(),
        percent_false_alarm_ci95: (100.0 * flo, 100.0 * fhi),
        mean_entropy_bits: entropy / f64::from(counts.total().max(1)),
    }
}
