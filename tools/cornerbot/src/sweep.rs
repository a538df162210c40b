//! `cornerbot sweep`: the Fig. 3 table.

use anyhow::{Context, Result};
use testbed::ideal_run::RunLimits;
use testbed::sweep::{run_sweep, SweepConfig};
use testbed::{report, world_files, Variant};

use crate::cli::SweepArgs;

pub fn run(args: SweepArgs) -> Result<()> {
    let files = world_files::expand(&args.worlds, world_files::PAPER_WORLDS.as_ref())?;
    let worlds = world_files::load(&files)?;
    let variants = args
        .variant
        .iter()
        .map(|v| Variant::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(anyhow::Error::msg)?;
    let mut base_params = testbed::MapperParams::default();
    if let Some(b) = args.beta {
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
        r_star: crate::cli::parse_r_star(&args.r_star).map_err(anyhow::Error::msg)?,
        turn_scale: args.turn_scale,
        limits: RunLimits {
            max_laps: args.max_laps,
        },
    };
    let pool = rayon_pool(args.threads)?;
    let bar = crate::progress::bar(config.total_runs(), "sweep", args.quiet);
    let started = std::time::Instant::now();
    let result = pool.install(|| run_sweep(&config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed();

    crate::output::print(&report::markdown(&result))?;
    eprintln!(
        "{} runs in {:.2} s ({} threads)",
        config.total_runs(),
        elapsed.as_secs_f64(),
        pool.current_num_threads()
    );
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&result)?;
        std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, report::csv(&result))
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

pub fn rayon_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        anyhow::ensure!(n > 0, "--threads must be at least 1");
        b = b.num_threads(n);
    }
    b.build().context("starting worker threads")
}
