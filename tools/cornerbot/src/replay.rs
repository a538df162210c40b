//! `cornerbot replay LOG [--mapper KEY=VALUE …] [--svg FILE]`: reproduce a recorded run from its
//! frames (exit 1 on the first difference), or re-evaluate loop closing on its corner events;
//! `--svg` draws the belief curves of either.

use std::path::Path;

use anyhow::{bail, Result};
use testbed::hal::source::shown;
use testbed::replay::{
    reevaluate, replay_log, Partial, ReevaluationReport, ReplayLogError, ReplayOptions,
};

use crate::cli::ReplayArgs;

pub fn run(args: ReplayArgs) -> Result<()> {
    crate::log::not_a_folder(&args.log)?;
    if args.json {
        // The report names the log.
        crate::output::json_names(&args.log)?;
    }
    if let Some(svg) = &args.svg {
        crate::files::check_outputs(
            &[("--svg", Some(svg))],
            &[(args.log.as_path(), "the log".to_string())],
        )?;
    }
    if !args.mapper.is_empty() {
        let svg = |report: Option<&ReevaluationReport>| match (&args.svg, report) {
            (Some(svg), Some(report)) => belief_svg(svg, &args.log, report),
            _ => Ok(()),
        };
        let report = match reevaluate(&args.log, &args.mapper) {
            Ok(report) => report,
            Err(e) => {
                let drawn = svg(readable_part(&e));
                return Err(and_drawn(damaged(e, args.json), drawn));
            }
        };
        if args.json {
            crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
        } else {
            crate::output::print(&format!("{report}\n"))?;
        }
        return svg(Some(&report));
    }
    // The recorded corner events with the recorded parameters: the mapper is deterministic, so
    // these are the recorded curves (which the replay checks event by event).
    let svg = || match &args.svg {
        Some(svg) => match reevaluate(&args.log, &[]) {
            Ok(report) => belief_svg(svg, &args.log, &report),
            Err(e) => readable_part(&e).map_or(Ok(()), |r| belief_svg(svg, &args.log, r)),
        },
        None => Ok(()),
    };
    let report = match replay_log(&args.log, &ReplayOptions::default()) {
        Ok(report) => report,
        Err(e) => {
            let drawn = svg();
            return Err(and_drawn(damaged(e, args.json), drawn));
        }
    };
    if args.json {
        crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
    } else {
        crate::output::print(&format!("{report}\n"))?;
    }
    svg()?;
    if let Some(d) = &report.divergence {
        bail!("replay differs from the recording: {d}");
    }
    Ok(())
}

/// The error of a damaged log, and the chart's if it could not be written too: the log's
/// damage stays the error (the chart is extra), so its report is not lost to the chart's.
fn and_drawn(e: anyhow::Error, drawn: Result<()>) -> anyhow::Error {
    match drawn {
        Ok(()) => e,
        Err(svg) => e.context(format!("and --svg was not written: {svg:#}")),
    }
}

/// The re-evaluation of a damaged log's readable part, if the error carries one. A log whose
/// corner events cannot be re-evaluated at all draws nothing: its own error says why.
fn readable_part(e: &ReplayLogError) -> Option<&ReevaluationReport> {
    match e {
        ReplayLogError::Damaged {
            partial: Partial::Reevaluation(r),
            ..
        } => Some(r),
        _ => None,
    }
}

/// Draw the belief curves of `r` into `svg`.
fn belief_svg(svg: &Path, log: &Path, r: &ReevaluationReport) -> Result<()> {
    let name = log.file_name().map_or_else(
        || shown(log).to_string(),
        |n| shown(Path::new(n)).to_string(),
    );
    let with = if r.overrides.is_empty() {
        "the recorded parameters".to_owned()
    } else {
        r.overrides.join(" ")
    };
    let chart = r
        .belief
        .clone()
        .chart(&format!("{name} — belief with {with}"), r.params.beta)
        .to_svg();
    let mut folders = crate::files::MadeFolders::parents_of("--svg", svg)?;
    crate::files::write_whole(svg, |out| Ok(out.write_all(chart.as_bytes())?))?;
    folders.keep();
    eprintln!("wrote {}", shown(svg));
    Ok(())
}

/// With `--json`, what the readable part of a damaged log gave still goes to standard output
/// (as `{"damage": …, "partial": …}`); the error itself goes to standard error either way.
fn damaged(e: ReplayLogError, json: bool) -> anyhow::Error {
    if let (true, ReplayLogError::Damaged { error, partial }) = (json, &e) {
        let out = serde_json::json!({
            "damage": { "offset": error.offset(), "error": error.to_string() },
            "partial": partial,
        });
        let printed = serde_json::to_string_pretty(&out)
            .map_err(anyhow::Error::from)
            .and_then(|text| crate::output::print(&(text + "\n")));
        if let Err(p) = printed {
            return p.context(e.to_string());
        }
    }
    e.into()
}
