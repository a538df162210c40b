//! `cornerbot trace`: one run, every mapper event as JSON lines, and the belief chart.

use std::path::PathBuf;

use anyhow::{Context, Result};
use testbed::hal::source::shown;
use testbed::ideal_run::RunLimits;
use testbed::trace::{trace_ideal_to, TraceError, TraceSpec};
use testbed::{world_files, Outcome};

use crate::cli::TraceArgs;

pub fn run(args: TraceArgs) -> Result<()> {
    let files = crate::sweep::input_files(
        std::slice::from_ref(&args.world),
        &world_files::bundled(world_files::PAPER_WORLDS),
        world_files::FileKind::World,
        "trace",
    )?;
    // A folder of several worlds would trace its last one, unasked.
    if files.len() != 1 {
        anyhow::bail!(
            "{}: trace takes one world, this folder holds {} ({}); name one of them",
            shown(&args.world),
            files.len(),
            files
                .iter()
                .map(|f| shown(f).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let world = crate::sweep::load_worlds(&files)?
        .pop()
        .context("no world loaded")?;
    let variant = testbed::mapper_overrides::variant_named(&args.variant)?;
    crate::sweep::check_sigma(args.sigma)?;
    crate::sweep::check_max_laps(Some(args.max_laps))?;
    let mut params = crate::sweep::mapper_overrides(
        &args.model.mapper,
        &[("beta", "--beta", args.model.beta.is_some())],
    )?;
    if let Some(b) = args.model.beta {
        params.beta = b;
    }
    let spec = TraceSpec {
        world: &world.name,
        circuit: &world.circuit,
        sigma_percent: args.sigma,
        turn_scale: args.model.turn_scale,
        variant,
        base_params: params.clone(),
        r_star: crate::cli::parse_r_star(&args.model.r_star).map_err(anyhow::Error::msg)?,
        seed: args.seed,
        limits: RunLimits {
            max_laps: args.max_laps,
        },
    };

    let out_dir = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "out/trace-{}-sigma{}-seed{}",
            crate::run::folder_part(&world.name),
            args.sigma,
            args.seed
        ))
    });
    let json = args
        .json
        .clone()
        .unwrap_or_else(|| out_dir.join("trace.jsonl"));
    let svg = args
        .svg
        .clone()
        .unwrap_or_else(|| out_dir.join("belief.svg"));
    crate::files::check_outputs(
        &[("--json", Some(&json)), ("--svg", Some(&svg))],
        &files
            .iter()
            .map(|f| (f.as_path(), "the world file".to_string()))
            .collect::<Vec<_>>(),
    )?;
    // Made before the run, so that a bad path fails at once; a failed run leaves none behind.
    let _folders = [
        crate::files::MadeFolders::parents_of("--json", &json)?,
        crate::files::MadeFolders::parents_of("--svg", &svg)?,
    ];
    // The lines are written as the run produces them, so a long trace is not held in memory.
    let (result, curves) = if json.as_os_str() == "-" {
        trace_ideal_to(&spec, crate::output::QuietStdout::new()).map_err(|e| match e {
            TraceError::Write(e) => anyhow::Error::new(e).context(crate::output::STDOUT),
            run => run.into(),
        })?
    } else {
        // Whole or not at all: a trace cut by a full disk would end early yet look complete.
        crate::files::write_whole(&json, |out| {
            trace_ideal_to(&spec, out).map_err(|e| match e {
                TraceError::Write(e) => e.into(),
                run => run.into(),
            })
        })?
    };
    let title = format!(
        "{} — σ% = {}, seed {}, variant {}",
        world.name, args.sigma, args.seed, variant
    );
    let chart = curves.chart(&title, params.beta).to_svg();
    crate::files::write_whole(&svg, |out| Ok(out.write_all(chart.as_bytes())?))?;

    let r = &result;
    // Said on standard error once the files are written; a full or closed standard error
    // loses the summary, not the trace (`eprint!` ignores the error).
    use std::fmt::Write as _;
    let mut err = String::new();
    writeln!(
        err,
        "world {} ({} corners a lap), σ% {}, seed {}",
        world.name, r.corners_per_lap, args.sigma, args.seed
    )?;
    writeln!(err, "outcome: {}", describe(r.outcome))?;
    if let Some(a) = r.accepted {
        writeln!(
            err,
            "accepted H{0} (v{0} = v0) at measurement {1} with Bel = {2:.4}; v{0} is true corner {3}",
            a.vertex, a.at_vertex, a.belief, a.true_corner
        )?;
    }
    writeln!(
        err,
        "{} measurements, {} made",
        r.steps,
        match r.hypotheses_made {
            1 => "1 hypothesis".to_owned(),
            n => format!("{n} hypotheses"),
        }
    )?;
    if json.as_os_str() != "-" {
        writeln!(err, "wrote {}", shown(&json))?;
    }
    writeln!(err, "wrote {}", shown(&svg))?;
    eprint!("{err}");
    Ok(())
}

fn describe(o: Outcome) -> &'static str {
    match o {
        Outcome::Correct => "correct loop closing",
        Outcome::IncorrectAccepted => "incorrect hypothesis accepted (false alarm)",
        Outcome::CorrectNeverMade => "correct hypothesis never made",
        Outcome::Undecided => "undecided at the lap limit",
    }
}
