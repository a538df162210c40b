//! `cornerbot sweep`: the Fig. 3 table.

use anyhow::{Context, Result};
use testbed::ideal_run::RunLimits;
use testbed::shard::run_sweep_shard;
use testbed::sweep::{run_sweep, SweepConfig};
use testbed::{report, world_files, Variant};

use crate::cli::SweepArgs;

pub fn run(args: SweepArgs) -> Result<()> {
    if args.physics {
        return crate::physics_sweep::run(args);
    }
    let bundled = world_files::bundled(world_files::PAPER_WORLDS);
    let paths = if args.worlds.is_empty() {
        vec![bundled.clone()]
    } else {
        args.worlds.clone()
    };
    let files = world_files::expand(&paths, &bundled)?;
    let worlds = world_files::load(&files)?;
    let variants = args
        .variant
        .iter()
        .map(|v| Variant::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)?;
    let mut base_params = mapper_overrides(&args.model.mapper)?;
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
    let pool = rayon_pool(args.batch.threads)?;
    if let Some(shard) = args.batch.shard {
        return run_shard(&config, shard, &args, &pool);
    }
    let bar = crate::progress::bar(config.total_runs(), "sweep", args.batch.quiet);
    let started = std::time::Instant::now();
    let result = pool.install(|| run_sweep(&config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed();

    if !crate::merge::is_stdout(args.batch.json.as_deref()) {
        crate::output::print(&report::markdown(&result))?;
    }
    eprintln!(
        "{} runs in {:.2} s ({} threads)",
        config.total_runs(),
        elapsed.as_secs_f64(),
        pool.current_num_threads()
    );
    if let Some(path) = &args.batch.json {
        crate::merge::write_json(path, &serde_json::to_string_pretty(&result)?)?;
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, report::csv(&result))
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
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
    let path = crate::merge::part_path(args.batch.json.as_ref())?;
    anyhow::ensure!(
        args.csv.is_none(),
        "--csv: a shard has no table; `cornerbot merge --csv` writes the merged one"
    );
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
    crate::merge::write_json(path, &serde_json::to_string_pretty(&part)?)
}

pub fn rayon_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        anyhow::ensure!(n > 0, "--threads must be at least 1");
        b = b.num_threads(n);
    }
    b.build().context("starting worker threads")
}

/// The default mapper settings with `--mapper KEY=VALUE` overrides applied. Keys the sweep and
/// trace set themselves per cell (error model, r*, the variant's η, dof and b.p.a. reading) are refused rather
/// than silently overwritten.
pub(crate) fn mapper_overrides(overrides: &[String]) -> Result<testbed::MapperParams> {
    let default = testbed::MapperParams::default();
    // Each override alone, through replay's own key resolution (aliases included): refuse it if
    // it moves a setting the cell sets.
    for given in overrides {
        let p = testbed::replay::apply_overrides(&default, std::slice::from_ref(given))?;
        let flag = if p.odometry != default.odometry {
            "--sigma and --turn-scale"
        } else if p.r_star != default.r_star {
            "--r-star"
        } else if p.eta != default.eta || p.dof != default.dof || p.bpa != default.bpa {
            "--variant"
        } else {
            continue;
        };
        let key = given.split_once('=').map_or(given.as_str(), |(k, _)| k);
        anyhow::bail!("--mapper {given}: {} is set by {flag} here", key.trim());
    }
    Ok(testbed::replay::apply_overrides(&default, overrides)?)
}
