//! `cornerbot sweep --physics`: the Fig. 3 table through the physics pipeline, rows noise
//! profiles, columns physics scenarios.

use std::path::{Path, PathBuf};

use anyhow::{bail, ensure, Context, Result};
use testbed::hal::source::shown;
use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::{
    markdown, run_physics_sweep, NoiseProfile, NoiseRow, PhysicsSweepConfig, PHYSICS_SCENARIOS,
};
use testbed::scenario::Scenario;
use testbed::shard::{run_physics_sweep_shard, Part, Shard};
use testbed::sweep_log::SweepLogs;
use testbed::{world_files, Variant};

use crate::cli::{LogCompression, LogDirArgs, SweepArgs};
use crate::files::MadeFolders;
use crate::merge::{part_output, present, write_json, Output};

pub fn run(args: SweepArgs) -> Result<()> {
    // Options of the idealised sweep only: refuse rather than ignore them, and say what to do
    // instead.
    let idealised_only = [
        (
            "--r-star",
            args.model.r_star != "auto",
            "with --physics r* comes from each world, unless the scenario file's `mapper: (…)` \
             section or --mapper r_star=M fixes it",
        ),
        (
            "--turn-scale",
            args.model.turn_scale != 1.0,
            "with --physics the mapper's error model follows each noise profile",
        ),
    ];
    if let Some((flag, _, why)) = idealised_only.iter().find(|(_, given, _)| *given) {
        bail!("{flag} applies to the idealised sweep only; {why}");
    }
    let files = if args.worlds.is_empty() {
        default_scenarios()?
    } else {
        crate::sweep::input_files(
            &args.worlds,
            &world_files::bundled(PHYSICS_SCENARIOS),
            world_files::FileKind::Scenario,
            "sweep --physics",
        )?
    };
    let (overrides, variants) = mapper_flags(&args)?;
    let scenarios = with_mapper_overrides(load_scenarios(&files)?, &files, &overrides)?;
    let outputs = [
        ("--json", args.batch.json.as_deref()),
        ("--csv", args.csv.as_deref()),
        ("--svg", args.batch.svg.as_deref()),
    ];
    crate::files::check_outputs(&outputs, &scenario_inputs(&files, &scenarios))?;
    crate::sweep::unique_names(
        "scenario",
        scenarios.iter().map(|s| s.name.as_str()).zip(files.iter()),
    )?;
    crate::sweep::check_max_laps(args.max_laps)?;
    let noises = match &args.noise {
        Some(names) => parse_rows(names)?,
        None => args
            .sigma
            .iter()
            .map(|&sigma_percent| {
                crate::sweep::check_physics_sigma("--sigma", sigma_percent)?;
                Ok(NoiseProfile::Paper { sigma_percent }.into())
            })
            .collect::<Result<_>>()?,
    };
    let config = PhysicsSweepConfig {
        scenarios,
        noises,
        runs: args.runs,
        seed: args.seed,
        params: PhysicsRunParams {
            max_laps: args.max_laps,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants,
    };
    crate::sweep::check_runs(args.runs, config.total_runs())?;
    let (logs, _log_dir) = sweep_logs(&args.logs, &config, &files, args.batch.shard, &outputs)?;
    let config = PhysicsSweepConfig { logs, ..config };
    let pool = crate::sweep::rayon_pool(args.batch.threads)?;
    let started = std::time::Instant::now();
    // Created before the runs, so that a bad path fails at once.
    let svg = crate::merge::svg_output(args.batch.svg.as_deref(), args.batch.shard.is_some())?;
    let csv = crate::merge::csv_output(args.csv.as_deref(), args.batch.shard.is_some())?;
    if let Some(shard) = args.batch.shard {
        let out = part_output(args.batch.json.as_ref())?;
        let bar = crate::progress::bar(
            shard.len(config.total_runs()),
            "physics shard",
            args.batch.quiet,
        );
        let part = pool.install(|| run_physics_sweep_shard(&config, shard, &|| bar.inc(1)))?;
        bar.finish_and_clear();
        report_time(part.runs.len() as u64, started, &pool);
        return write_json(
            out,
            &serde_json::to_string_pretty(&Part::PhysicsSweep(part))?,
        );
    }
    // Created before the runs, so that a bad path fails at once.
    let json = Output::create_opt("--json", args.batch.json.as_deref())?;
    let bar = crate::progress::bar(config.total_runs(), "physics sweep", args.batch.quiet);
    let result = pool.install(|| run_physics_sweep(&config, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    report_time(config.total_runs(), started, &pool);
    present(
        &markdown(&result),
        &serde_json::to_string_pretty(&result)?,
        json,
    )?;
    if let Some(out) = csv {
        out.write(&testbed::physics_sweep::csv(&result))?;
    }
    if let Some(out) = svg {
        out.write(&testbed::grid_svg::grids_svg(
            &testbed::grid_svg::physics_grids(&result),
        ))?;
    }
    Ok(())
}

fn report_time(runs: u64, started: std::time::Instant, pool: &rayon::ThreadPool) {
    eprintln!(
        "{runs} physics runs in {:.2} s ({} threads)",
        started.elapsed().as_secs_f64(),
        pool.current_num_threads()
    );
}

/// `scenarios/physics/w*.ron`: the physics versions of the paper worlds.
fn default_scenarios() -> Result<Vec<PathBuf>> {
    let bundled = world_files::bundled(PHYSICS_SCENARIOS);
    let all = world_files::expand(std::slice::from_ref(&bundled), &bundled)?;
    let paper: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| {
            p.file_stem().and_then(|s| s.to_str()).is_some_and(|s| {
                s.starts_with('w') && s[1..].starts_with(|c: char| c.is_ascii_digit())
            })
        })
        .collect();
    if paper.is_empty() {
        bail!("{PHYSICS_SCENARIOS}: no w*.ron scenario files (run from the repository root)");
    }
    Ok(paper)
}

/// Load the scenario file `file`; `doing` starts the error's first line (`loading scenario`). A
/// world file in a scenario's place (a first-day mistake: the two look alike) says so and names
/// the commands that take each, instead of only the parser's "expected `Scenario`, found `World`".
/// A scenario that loads is checked against what the robot can do
/// ([`testbed::world_check::scenario_warnings`]), each warning printed on standard error.
pub fn load_scenario(file: &std::path::Path, doing: &str) -> Result<Scenario> {
    let scenario = Scenario::load(file).map_err(|e| {
        let e = anyhow::Error::new(e);
        // Only on the error path: parsing the file again as a world costs nothing that matters.
        if testbed::hal::RobotSpec::load(file).is_ok() {
            e.context(format!(
                "{doing} {}: this is a robot description, not a scenario; a scenario names its \
                 robot's file in its `robot:` field (scenarios/physics/, or a bundled name such \
                 as w1-room)",
                shown(&file)
            ))
        } else if testbed::world::World::load(file).is_ok() {
            e.context(format!(
                "{doing} {}: this is a world file, not a scenario; `run`, `compare`, \
                 `sweep --physics` and `virtual-board` take a scenario file (scenarios/physics/, \
                 or a bundled name such as w1-room), which names its world, robot and noise; \
                 world files are for the idealised `sweep` and `trace`",
                shown(&file)
            ))
        } else {
            e.context(format!("{doing} {}", shown(&file)))
        }
    })?;
    // Before any run: corners the behaviours will not detect, or a lap longer than the time
    // limit, are otherwise found only at a run's end.
    for w in testbed::world_check::scenario_warnings(&scenario) {
        eprintln!("warning: {}: {w}", shown(&file));
    }
    Ok(scenario)
}

/// The one scenario file `given` names for `command`: a file, or a bundled scenario's name
/// (`corridor`, `w1-room`, …).
pub fn one_scenario(given: &std::path::Path, command: &str) -> Result<PathBuf> {
    let files = crate::sweep::input_files(
        &[given.to_path_buf()],
        &world_files::bundled(PHYSICS_SCENARIOS),
        world_files::FileKind::Scenario,
        command,
    )?;
    let n = files.len();
    // Named, as `trace` names a folder's worlds: a file of the folder that loads as no kind
    // is kept (its own error is reported when loaded), so the count may include it.
    let names = files
        .iter()
        .map(|f| shown(f).to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let [file]: [PathBuf; 1] = files.try_into().map_err(|_| {
        anyhow::anyhow!(
            "{}: {command} takes one scenario, this names {n} ({names}); name one of them",
            shown(&given)
        )
    })?;
    Ok(file)
}

/// The files `scenarios` (loaded from `files`) read, each with what it is: what no output may
/// replace ([`crate::files::check_outputs`]).
pub fn scenario_inputs<'a>(
    files: &'a [PathBuf],
    scenarios: &'a [Scenario],
) -> Vec<(&'a std::path::Path, String)> {
    let mut inputs = Vec::new();
    for (file, s) in files.iter().zip(scenarios) {
        inputs.push((file.as_path(), "the scenario file".to_string()));
        inputs.push((
            s.robot_path.as_path(),
            format!("the robot file of scenario {}", s.name),
        ));
        if let Some(w) = &s.world_path {
            inputs.push((
                w.as_path(),
                format!("the world file of scenario {}", s.name),
            ));
        }
    }
    inputs
}

/// The mapper overrides of `sweep --physics`: `--beta`, `--alpha` and one `--variant` as
/// `key=value`, then each `--mapper`; a key given both ways is refused (by `apply_overrides`).
/// Two or more `--variant`s are the variants to run side by side ([`variant_flags`]).
fn mapper_flags(args: &SweepArgs) -> Result<(Vec<String>, Vec<Variant>)> {
    let mut overrides = Vec::new();
    for (flag, key, value) in [
        ("--beta", "beta", args.model.beta),
        ("--alpha", "alpha", args.alpha),
    ] {
        if let Some(v) = value {
            // Checked here, so that the error names the flag given (NaN would not even parse
            // as a --mapper value).
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                bail!("{flag} {v}: expected a number with 0 < {key} < 1");
            }
            overrides.push(format!("{key}={v}"));
        }
    }
    let (more, variants) = variant_flags(&args.variant, &args.model.mapper)?;
    overrides.extend(more);
    Ok((overrides, variants))
}

/// `--variant` and `--mapper` of `sweep --physics` and `compare`: the mapper overrides (one
/// variant as `variant=NAME`, then each `--mapper`) and the variants to run side by side (the
/// second value). Two or more `--variant`s are those variants, and a `--mapper` key one of
/// them sets (`eta`, `dof`, `bpa`, `variant`) is refused: it would make them alike. One variant
/// stays an override, so that its outputs are as they always were.
pub fn variant_flags(given: &[String], mapper: &[String]) -> Result<(Vec<String>, Vec<Variant>)> {
    let mut overrides = Vec::new();
    let mut variants = Vec::new();
    match given {
        [] => {}
        [v] => overrides.push(format!("variant={v}")),
        several => {
            for (i, name) in several.iter().enumerate() {
                ensure!(
                    !name.trim().is_empty(),
                    "--variant: entry {} of {} is empty (a doubled or trailing comma?)",
                    i + 1,
                    several.len()
                );
                // As one variant's `variant=NAME` takes it (`renormalized` too).
                let v = testbed::mapper_overrides::variant_named(name)?;
                ensure!(!variants.contains(&v), "--variant: `{v}` is given twice");
                variants.push(v);
            }
            for setting in mapper {
                let key = setting.split_once('=').map_or("", |(k, _)| k);
                let key = testbed::replay::resolve_key(key);
                if matches!(key, "eta" | "dof" | "bpa" | "variant") {
                    bail!(
                        "--mapper {setting}: {key} is set by each --variant when several are run \
                         side by side; give the variants by --variant"
                    );
                }
            }
        }
    }
    overrides.extend(mapper.iter().cloned());
    Ok((overrides, variants))
}

/// Each scenario with `overrides` applied over its `mapper` section
/// ([`Scenario::with_mapper_overrides`]); an error names the scenario file.
pub fn with_mapper_overrides(
    scenarios: Vec<Scenario>,
    files: &[PathBuf],
    overrides: &[String],
) -> Result<Vec<Scenario>> {
    scenarios
        .into_iter()
        .zip(files)
        .map(|(s, f)| {
            s.with_mapper_overrides(overrides)
                .with_context(|| format!("scenario {}", shown(f)))
        })
        .collect()
}

pub fn load_scenarios(files: &[PathBuf]) -> Result<Vec<Scenario>> {
    files
        .iter()
        .map(|f| load_scenario(f, "loading scenario"))
        .collect()
}

/// A named noise profile of `--noise NAME`; `what_else` lists the other accepted names.
/// `paper:0` is no odometry noise ([`crate::sweep::check_physics_sigma`]).
pub fn noise_profile(name: &str, what_else: &str) -> Result<NoiseProfile> {
    if let Some(sigma) = name.strip_prefix("paper:") {
        let Ok(sigma_percent) = sigma.parse::<f64>() else {
            bail!(
                "--noise {name}: σ% must be a number of at least 0 (e.g. paper:8), not {sigma:?}"
            );
        };
        // Refused here rather than by the mapper after a sweep has started.
        crate::sweep::check_physics_sigma(&format!("--noise {name}"), sigma_percent)?;
    }
    NoiseProfile::from_name(name).with_context(|| {
        format!(
            "--noise: unknown profile {name:?} (expected one of {}, paper:<σ%>{what_else})",
            NoiseProfile::NAMES.join(", ")
        )
    })
}

/// `--noise` rows: profile names, or `own` for each scenario's own noise.
pub fn parse_rows(names: &[String]) -> Result<Vec<NoiseRow>> {
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            anyhow::ensure!(
                !n.trim().is_empty(),
                "--noise: entry {} of {} is empty (a doubled or trailing comma?)",
                i + 1,
                names.len()
            );
            if n.trim() == NoiseRow::OWN {
                return Ok(NoiseRow::Own);
            }
            let profile = noise_profile(n.trim(), ", or own for each scenario file's own noise")?;
            Ok(NoiseRow::Profile(profile))
        })
        .collect()
}

/// `--log-dir`: the sweep's logs ([`testbed::sweep_log`]), checked before any run — no log may
/// replace an input, an output or a file that is not an earlier log — and the folder made (kept
/// while the result lives: a command refused before its first run leaves none). Says first when
/// the logs may be large. `None` without `--log-dir`.
pub fn sweep_logs(
    args: &LogDirArgs,
    config: &PhysicsSweepConfig,
    files: &[PathBuf],
    shard: Option<Shard>,
    outputs: &[(&str, Option<&Path>)],
) -> Result<(Option<SweepLogs>, MadeFolders)> {
    let Some(dir) = &args.log_dir else {
        return Ok((None, MadeFolders::none()));
    };
    if dir.exists() && !dir.is_dir() {
        bail!("--log-dir {}: exists and is not a folder", shown(dir));
    }
    let logs = SweepLogs {
        dir: dir.clone(),
        scenario_files: files.to_vec(),
        compression: args.log_compression.into(),
        command_line: crate::observer::command_line()?,
    };
    let config = PhysicsSweepConfig {
        logs: Some(logs),
        ..config.clone()
    };
    // A clash of two file names is the sweep's own error, said before anything is checked.
    config.validate()?;
    let inputs = scenario_inputs(files, &config.scenarios);
    let mut others: Vec<(&Path, &str)> = inputs.iter().map(|(p, w)| (*p, w.as_str())).collect();
    others.extend(outputs.iter().filter_map(|(flag, p)| p.map(|p| (p, *flag))));
    let shard = shard.unwrap_or(Shard::WHOLE);
    let total = config.total_runs();
    for job in shard.jobs(total) {
        let path = config.log_path(job).expect("the config records logs");
        crate::files::check_log_target(&path, "--log-dir", &others)?;
    }
    let bytes: f64 = config
        .scenarios
        .iter()
        .map(|s| s.physics_config().max_log_bytes())
        .sum::<f64>()
        * f64::from(config.runs)
        * config.noises.len() as f64
        * config.variants.len().max(1) as f64
        * shard.len(total) as f64
        / total as f64;
    if bytes > crate::run::BIG_LOG_BYTES && args.log_compression == LogCompression::None {
        eprintln!(
            "note: --log-dir: {} logs of up to about {:.1} GB in all if every run goes on to \
             its limit (a run usually stops soon after it closes its loop: the bundled L-room's \
             log is 18 MB); --log-compression lz4 records about a quarter of that",
            shard.len(total),
            bytes / 1e9
        );
    }
    Ok((config.logs, MadeFolders::create("--log-dir", dir)?))
}
