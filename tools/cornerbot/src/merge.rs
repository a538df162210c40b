//! `cornerbot merge`: the part files of a sharded sweep or comparison into one table; and the
//! writing of part files and JSON results that the sharded commands share.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use testbed::shard::{merge, Merged, Part};
use testbed::{compare, physics_sweep, report};

use crate::cli::MergeArgs;

pub fn run(args: MergeArgs) -> Result<()> {
    let mut parts = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let part: Part = serde_json::from_str(&text).with_context(|| {
            format!(
                "{}: not a part file (written by `--shard K/N --json FILE`)",
                path.display()
            )
        })?;
        parts.push((path.display().to_string(), part));
    }
    let runs: usize = parts.iter().map(|(_, p)| p.len()).sum();
    let merged = merge(parts)?;
    eprintln!("merged {} parts, {runs} runs", args.parts.len());
    let (table, csv) = match &merged {
        Merged::Sweep(r) => (report::markdown(r), Some(report::csv(r))),
        Merged::PhysicsSweep(r) => (physics_sweep::markdown(r), None),
        Merged::Compare(r) => (compare::markdown(r), None),
    };
    // The JSON is the inner result, exactly what the unsharded command writes.
    let json_text = match &merged {
        Merged::Sweep(r) => serde_json::to_string_pretty(r)?,
        Merged::PhysicsSweep(r) => serde_json::to_string_pretty(r)?,
        Merged::Compare(r) => serde_json::to_string_pretty(r)?,
    };
    present(&table, &json_text, args.json.as_deref())?;
    if let Some(path) = &args.csv {
        let Some(csv) = csv else {
            bail!("--csv: only an idealised sweep has a CSV form");
        };
        std::fs::write(path, csv).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// Whether `--json` asks for standard output.
pub fn is_stdout(json: Option<&Path>) -> bool {
    json.is_some_and(|p| p.as_os_str() == "-")
}

/// Print `table` (unless the JSON goes to standard output) and write `json` (the result as
/// JSON text) if asked.
pub fn present(table: &str, json_text: &str, json: Option<&Path>) -> Result<()> {
    if !is_stdout(json) {
        crate::output::print(table)?;
    }
    if let Some(path) = json {
        write_json(path, json_text)?;
    }
    Ok(())
}

/// Write JSON text to `path` ("-": standard output), with a final newline.
pub fn write_json(path: &Path, json_text: &str) -> Result<()> {
    let text = format!("{json_text}\n");
    if path.as_os_str() == "-" {
        crate::output::print(&text)
    } else {
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        eprintln!("wrote {}", path.display());
        Ok(())
    }
}

/// The part file of a sharded run: `--shard` needs `--json`. Checked before any work.
pub fn part_path(json: Option<&PathBuf>) -> Result<&Path> {
    json.map(PathBuf::as_path)
        .context("--shard K/N needs --json FILE: the part file that `cornerbot merge` reads")
}
