//! `cornerbot replay LOG [--mapper KEY=VALUE …]`: reproduce a recorded run from its frames (exit 1
//! on the first difference), or re-evaluate loop closing on its corner events.

use anyhow::{bail, Result};
use testbed::replay::{reevaluate, replay_log, ReplayLogError, ReplayOptions};

use crate::cli::ReplayArgs;

pub fn run(args: ReplayArgs) -> Result<()> {
    if args.json {
        // The report names the log.
        crate::output::json_names(&args.log)?;
    }
    if !args.mapper.is_empty() {
        let report = reevaluate(&args.log, &args.mapper).map_err(|e| damaged(e, args.json))?;
        if args.json {
            crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
        } else {
            crate::output::print(&format!("{report}\n"))?;
        }
        return Ok(());
    }
    let report =
        replay_log(&args.log, &ReplayOptions::default()).map_err(|e| damaged(e, args.json))?;
    if args.json {
        crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
    } else {
        crate::output::print(&format!("{report}\n"))?;
    }
    if let Some(d) = &report.divergence {
        bail!("replay differs from the recording: {d}");
    }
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
