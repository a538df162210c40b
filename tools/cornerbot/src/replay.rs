//! `cornerbot replay LOG [--mapper KEY=VALUE …]`: reproduce a recorded run from its frames (exit 1
//! on the first difference), or re-evaluate loop closing on its corner events.

use anyhow::{bail, Result};
use testbed::replay::{reevaluate, replay_log, ReplayOptions};

use crate::cli::ReplayArgs;

pub fn run(args: ReplayArgs) -> Result<()> {
    if !args.mapper.is_empty() {
        let report = reevaluate(&args.log, &args.mapper)?;
        if args.json {
            crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
        } else {
            crate::output::print(&format!("{report}\n"))?;
        }
        return Ok(());
    }
    let report = replay_log(&args.log, &ReplayOptions::default())?;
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
