//! `cornerbot sweep`: the Fig. 3 table.

use std::path::PathBuf;

use anyhow::{bail, ensure, Context, Result};
use testbed::hal::source::shown;
use testbed::ideal_run::RunLimits;
use testbed::shard::run_sweep_shard;
use testbed::sweep::{run_sweep, SweepConfig, MAX_TOTAL_RUNS};
use testbed::world_files::FileKind;
use testbed::{report, world_files, Variant};

use crate::cli::SweepArgs;
use crate::merge::Output;

pub fn run(args: SweepArgs) -> Result<()> {
    if args.physics {
        return crate::physics_sweep::run(args);
    }
    if args.logs.log_dir.is_some() {
        bail!(
            "--log-dir records physics runs (add --physics); the idealised sweep's runs have no \
             frames to log (`cornerbot trace` writes one run's mapper events)"
        );
    }
    let bundled = world_files::bundled(world_files::PAPER_WORLDS);
    let paths = if args.worlds.is_empty() {
        vec![bundled.clone()]
    } else {
        args.worlds.clone()
    };
    let files = input_files(&paths, &bundled, FileKind::World, "sweep")?;
    let worlds = load_worlds(&files)?;
    let inputs: Vec<_> = files
        .iter()
        .map(|f| (f.as_path(), "the world file".to_string()))
        .collect();
    crate::files::check_outputs(
        &[
            ("--json", args.batch.json.as_deref()),
            ("--csv", args.csv.as_deref()),
            ("--svg", args.batch.svg.as_deref()),
        ],
        &inputs,
    )?;
    unique_names(
        "world",
        worlds.iter().map(|w| w.name.as_str()).zip(files.iter()),
    )?;
    check_max_laps(args.max_laps)?;
    for &s in &args.sigma {
        check_sigma(s)?;
    }
    let variants = if args.variant.is_empty() {
        vec![Variant::Paper]
    } else {
        args.variant
            .iter()
            .map(|v| testbed::mapper_overrides::variant_named(v))
            .collect::<Result<Vec<_>, _>>()?
    };
    let mut base_params = mapper_overrides(
        &args.model.mapper,
        &[
            ("alpha", "--alpha", args.alpha.is_some()),
            ("beta", "--beta", args.model.beta.is_some()),
        ],
    )?;
    if let Some(b) = args.model.beta {
        base_params.beta = b;
    }
    if let Some(a) = args.alpha {
        base_params.alpha = a;
    }
    let config = SweepConfig {
        worlds,
        sigmas: args.sigma.clone(),
        runs: args.runs,
        seed: args.seed,
        variants,
        base_params,
        r_star: crate::cli::parse_r_star(&args.model.r_star).map_err(anyhow::Error::msg)?,
        turn_scale: args.model.turn_scale,
        limits: RunLimits {
            max_laps: args.max_laps.unwrap_or(RunLimits::default().max_laps),
        },
    };
    check_runs(args.runs, config.total_runs())?;
    let pool = rayon_pool(args.batch.threads)?;
    // Created before the runs, so that a bad path fails at once.
    let svg = crate::merge::svg_output(args.batch.svg.as_deref(), args.batch.shard.is_some())?;
    if let Some(shard) = args.batch.shard {
        return run_shard(&config, shard, &args, &pool);
    }
    let json = Output::create_opt("--json", args.batch.json.as_deref())?;
    let csv = Output::create_opt("--csv", args.csv.as_deref())?;
    let bar = crate::progress::bar(config.total_runs(), "sweep", args.batch.quiet);
    let started = std::time::Instant::now();
    let result = pool.install(|| run_sweep(&config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed();

    if !json.as_ref().is_some_and(Output::is_stdout) {
        crate::output::print(&report::markdown(&result))?;
    }
    eprintln!(
        "{} runs in {:.2} s ({} threads)",
        config.total_runs(),
        elapsed.as_secs_f64(),
        pool.current_num_threads()
    );
    if let Some(out) = json {
        crate::merge::write_json(out, &serde_json::to_string_pretty(&result)?)?;
    }
    if let Some(out) = csv {
        out.write(&report::csv(&result))?;
    }
    if let Some(out) = svg {
        out.write(&testbed::grid_svg::grids_svg(
            &testbed::grid_svg::sweep_grids(&result),
        ))?;
    }
    Ok(())
}

/// One shard of the idealised sweep, written as a part file for `cornerbot merge`.
fn run_shard(
    config: &SweepConfig,
    shard: testbed::shard::Shard,
    args: &SweepArgs,
    pool: &rayon::ThreadPool,
) -> Result<()> {
    anyhow::ensure!(
        args.csv.is_none(),
        "--csv: a shard has no table; `cornerbot merge --csv` writes the merged one"
    );
    let out = crate::merge::part_output(args.batch.json.as_ref())?;
    let bar = crate::progress::bar(
        shard.len(config.total_runs()),
        "sweep shard",
        args.batch.quiet,
    );
    let started = std::time::Instant::now();
    let part = pool.install(|| run_sweep_shard(config, shard, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    eprintln!(
        "shard {shard}: {} of {} runs in {:.2} s ({} threads)",
        part.runs.len(),
        config.total_runs(),
        started.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    let part = testbed::shard::Part::Sweep(part);
    crate::merge::write_json(out, &serde_json::to_string_pretty(&part)?)
}

pub fn rayon_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        anyhow::ensure!(n > 0, "--threads must be at least 1");
        b = b.num_threads(n);
    }
    b.build().context("starting worker threads")
}

/// The default mapper settings with `--mapper KEY=VALUE` overrides applied together and validated
/// once. Keys the sweep and trace set themselves per cell (error model, r*, the variant's η, dof
/// and b.p.a. reading) are refused whatever their value, and so is a key that `flags` (key, flag,
/// whether the flag was given) says was also given by its own flag.
pub(crate) fn mapper_overrides(
    overrides: &[String],
    flags: &[(&str, &str, bool)],
) -> Result<testbed::MapperParams> {
    for given in overrides {
        // No `=`: apply_overrides says what is wrong.
        let Some((key, _)) = given.split_once('=') else {
            continue;
        };
        let key = testbed::replay::resolve_key(key);
        let flag = match key {
            "odometry" => "--sigma and --turn-scale",
            k if k.starts_with("odometry.") => "--sigma and --turn-scale",
            "r_star" => "--r-star",
            "eta" | "dof" | "bpa" | "variant" => "--variant",
            _ => {
                if let Some((_, flag, _)) = flags.iter().find(|(k, _, on)| *on && *k == key) {
                    bail!("--mapper {given}: {key} is also given by {flag}; give it one way");
                }
                continue;
            }
        };
        bail!("--mapper {given}: {key} is set by {flag} here");
    }
    Ok(testbed::replay::apply_overrides(
        &testbed::MapperParams::default(),
        overrides,
    )?)
}

/// Check `--runs`: at least 1, and at most [`MAX_TOTAL_RUNS`] runs in all (`total`).
pub(crate) fn check_runs(runs: u32, total: u64) -> Result<()> {
    ensure!(runs > 0, "--runs must be at least 1");
    ensure!(
        total <= MAX_TOTAL_RUNS,
        "--runs {runs}: {total} runs in all, more than the limit of {MAX_TOTAL_RUNS} runs a \
         command (the whole sweep counts, also with --shard)"
    );
    Ok(())
}

/// Largest `--max-laps`: 100 times the default. An undecided run goes on to the limit, so
/// 4·10⁹ laps would not end in any useful time.
pub(crate) const MAX_LAPS: u32 = 1000;

/// Check `--max-laps`: a limit of 0 would end every run before its first corner, and a huge one
/// would not end an undecided run in any useful time.
pub(crate) fn check_max_laps(max_laps: Option<u32>) -> Result<()> {
    ensure!(max_laps != Some(0), "--max-laps must be at least 1");
    if let Some(laps) = max_laps {
        ensure!(
            laps <= MAX_LAPS,
            "--max-laps {laps}: at most {MAX_LAPS} laps"
        );
    }
    Ok(())
}

pub(crate) use testbed::scenario::MAX_SIGMA_PERCENT;

/// Check one `--sigma` value: the mapper's error model needs 0 < σ ≤ 10 (σ% ≤ 1000).
pub(crate) fn check_sigma(sigma_percent: f64) -> Result<()> {
    // The idealised simulator gives the mapper its own σ% as the error model; a physics run
    // derives a floored one from its noise, so there σ% 0 is fine (`check_physics_sigma`).
    ensure!(
        sigma_percent != 0.0,
        "--sigma 0: σ% must be > 0 here: the idealised simulator gives the mapper σ% itself as \
         its error model, and the mapper divides by it (eq. 7). For noise-free runs use the \
         physics pipeline, whose error model has a floor: `sweep --physics --sigma 0` \
         or `--noise paper:0` (the `ideal` profile's physics)"
    );
    ensure!(
        sigma_percent.is_finite() && sigma_percent > 0.0 && sigma_percent <= MAX_SIGMA_PERCENT,
        "--sigma: σ% must be a finite number > 0 and at most {MAX_SIGMA_PERCENT} (the mapper's \
         error model takes σ up to 10 times the length), got {sigma_percent}"
    );
    Ok(())
}

/// σ% of a physics run (`--sigma` with `--physics`, `--noise paper:<σ%>`): 0 is no odometry
/// noise, the `ideal` profile's physics and error model under the name `paper:0`.
pub(crate) fn check_physics_sigma(what: &str, sigma_percent: f64) -> Result<()> {
    ensure!(
        sigma_percent.is_finite() && sigma_percent >= 0.0,
        "{what}: σ% must be a number of at least 0 (0: noise-free, as the ideal profile) and at \
         most {MAX_SIGMA_PERCENT}, got {}",
        testbed::hal::source::num(sigma_percent)
    );
    ensure!(
        sigma_percent <= MAX_SIGMA_PERCENT,
        "{what}: σ% must be at most {MAX_SIGMA_PERCENT} (the mapper's error model takes σ up to \
         10 times the length), got {}",
        testbed::hal::source::num(sigma_percent)
    );
    Ok(())
}

/// Refuse two worlds (or scenarios) of the same name, naming both files: names label the
/// columns and are part of every run seed, so the two columns would be indistinguishable.
pub(crate) fn unique_names<'a>(
    what: &str,
    named: impl Iterator<Item = (&'a str, &'a PathBuf)>,
) -> Result<()> {
    let named: Vec<_> = named.collect();
    for (i, (name, file)) in named.iter().enumerate() {
        if let Some((_, first)) = named[..i].iter().find(|(n, _)| n == name) {
            let same = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
            if same(first) == same(file) {
                bail!("{}: given twice (the {what} `{name}`)", shown(&file));
            }
            bail!(
                "{} and {} both name the {what} `{name}`; {what} names must differ",
                shown(&first),
                shown(&file)
            );
        }
    }
    Ok(())
}

/// The files of kind `want` that `paths` name for `command` ([`world_files::expand_taking`]):
/// each file a folder holds of another kind is skipped with a note on standard error, so that a
/// folder keeping scenarios beside their worlds serves `sweep` and `sweep --physics` alike.
pub fn input_files(
    paths: &[PathBuf],
    bundled: &std::path::Path,
    want: FileKind,
    command: &str,
) -> Result<Vec<PathBuf>> {
    let found = world_files::expand_taking(paths, bundled, want).map_err(|e| {
        // A folder of the other kind is a first-day mistake (the bundled folders look alike):
        // say which commands take which.
        let hint = match (&e, want) {
            (testbed::TestbedError::OnlyOtherKinds { .. }, FileKind::Scenario) => Some(
                "`run`, `compare`, `sweep --physics` and `virtual-board` take scenario files \
                 (scenarios/physics/, or a bundled name such as w1-room); world files are for \
                 the idealised `sweep` and `trace`",
            ),
            (testbed::TestbedError::OnlyOtherKinds { .. }, FileKind::World) => Some(
                "the idealised `sweep` and `trace` take world files (scenarios/paper/, or a \
                 bundled name such as w1); scenario files are for `sweep --physics`, `compare` \
                 and `run`",
            ),
            _ => None,
        };
        match hint {
            Some(hint) => anyhow::anyhow!("{e}; {hint}"),
            None => anyhow::Error::new(e),
        }
    })?;
    for (file, kind) in &found.skipped {
        eprintln!(
            "note: {}: skipped, {} ({command} takes {})",
            shown(file),
            kind.described(),
            want.plural()
        );
    }
    Ok(found.files)
}

/// [`world_files::load`]; a scenario file given as a world (a first-day mistake: the two look
/// alike) says so and names the commands that take each, instead of only the parser's
/// "expected `World`, found `Scenario`".
pub fn load_worlds(files: &[PathBuf]) -> Result<Vec<testbed::sweep::SweepWorld>> {
    world_files::load(files).map_err(|e| {
        let e = anyhow::Error::new(e);
        // Only on the error path: which file failed, and is it a scenario?
        let scenario = files.iter().find(|f| {
            testbed::world::World::load(f).is_err() && testbed::scenario::Scenario::load(f).is_ok()
        });
        match scenario {
            Some(f) => e.context(format!(
                "{}: this is a scenario file, not a world; the idealised `sweep` and `trace` take \
                 world files (scenarios/paper/, or a bundled name such as w1); for scenarios use \
                 `sweep --physics`, `compare` or `run`",
                shown(f)
            )),
            None => e,
        }
    })
}
