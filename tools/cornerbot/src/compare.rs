//! `cornerbot compare`: one physics scenario under several noise profiles, side by side (and
//! under several mapper variants, each on the same seeds, with `--variant A,B`).

use anyhow::Result;
use testbed::compare::{markdown, run_compare, CompareConfig};
use testbed::physics_run::PhysicsRunParams;
use testbed::shard::{run_physics_sweep_shard, Part};

use crate::cli::CompareArgs;
use crate::merge::{part_output, present, write_json, Output};
use crate::physics_sweep::{load_scenarios, one_scenario, parse_rows};
use crate::sweep::{check_max_laps, check_runs};

pub fn run(args: CompareArgs) -> Result<()> {
    let file = one_scenario(&args.scenario, "compare")?;
    check_max_laps(args.max_laps)?;
    // As `sweep --physics` takes them: one variant is an override, so its outputs are those of
    // `--mapper variant=NAME`; several run side by side.
    let (overrides, variants) = crate::physics_sweep::variant_flags(&args.variant, &args.mapper)?;
    let scenario = crate::physics_sweep::with_mapper_overrides(
        load_scenarios(std::slice::from_ref(&file))?,
        std::slice::from_ref(&file),
        &overrides,
    )?
    .remove(0);
    let outputs = [
        ("--json", args.batch.json.as_deref()),
        ("--csv", args.csv.as_deref()),
        ("--svg", args.batch.svg.as_deref()),
    ];
    crate::files::check_outputs(
        &outputs,
        &crate::physics_sweep::scenario_inputs(
            std::slice::from_ref(&file),
            std::slice::from_ref(&scenario),
        ),
    )?;
    // Rows as `sweep --physics` takes them: `own` stays the row `own` (name and seeds), so it
    // neither turns into `custom` nor clashes with a named row that is the file's profile.
    let config = CompareConfig {
        scenario,
        noises: parse_rows(&args.noise)?,
        runs: args.runs,
        seed: args.seed,
        params: PhysicsRunParams {
            max_laps: args.max_laps,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants,
    };
    let total = config.as_sweep().total_runs();
    check_runs(args.runs, total)?;
    let (logs, _log_dir) = crate::physics_sweep::sweep_logs(
        &args.logs,
        &config.as_sweep(),
        std::slice::from_ref(&file),
        args.batch.shard,
        &outputs,
    )?;
    let config = CompareConfig { logs, ..config };
    let pool = crate::sweep::rayon_pool(args.batch.threads)?;
    let started = std::time::Instant::now();
    // Created before the runs, so that a bad path fails at once.
    let svg = crate::merge::svg_output(args.batch.svg.as_deref(), args.batch.shard.is_some())?;
    let csv = crate::merge::csv_output(args.csv.as_deref(), args.batch.shard.is_some())?;
    if let Some(shard) = args.batch.shard {
        let out = part_output(args.batch.json.as_ref())?;
        let bar = crate::progress::bar(shard.len(total), "compare shard", args.batch.quiet);
        let part =
            pool.install(|| run_physics_sweep_shard(&config.as_sweep(), shard, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        eprintln!(
            "{} physics runs in {:.2} s",
            part.runs.len(),
            started.elapsed().as_secs_f64()
        );
        return write_json(out, &serde_json::to_string_pretty(&Part::Compare(part))?);
    }
    // Created before the runs, so that a bad path fails at once.
    let json = Output::create_opt("--json", args.batch.json.as_deref())?;
    let bar = crate::progress::bar(total, "compare", args.batch.quiet);
    let result = pool.install(|| run_compare(&config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    eprintln!(
        "{total} physics runs in {:.2} s ({} threads)",
        started.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
    present(
        &markdown(&result),
        &serde_json::to_string_pretty(&result)?,
        json,
    )?;
    if let Some(out) = csv {
        out.write(&testbed::compare::csv(&result))?;
    }
    if let Some(out) = svg {
        out.write(&testbed::grid_svg::compare_grid(&result).to_svg())?;
    }
    Ok(())
}
