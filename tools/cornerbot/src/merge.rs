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
    present(
        &table,
        &json_text,
        Output::create_opt("--json", args.json.as_deref())?,
    )?;
    if let Some(path) = &args.csv {
        let Some(csv) = csv else {
            bail!("--csv: only an idealised sweep has a CSV form");
        };
        Output::create("--csv", path)?.write(&csv)?;
    }
    Ok(())
}

/// An output file (or "-": standard output), created before any work so that a bad path fails
/// at once rather than after every run.
pub struct Output {
    path: PathBuf,
    file: Option<std::fs::File>,
}

impl Output {
    /// Create `path` ("-": standard output), the value of `flag`.
    pub fn create(flag: &str, path: &Path) -> Result<Self> {
        let file = if path.as_os_str() == "-" {
            None
        } else {
            Some(
                std::fs::File::create(path)
                    .with_context(|| format!("{flag}: creating {}", path.display()))?,
            )
        };
        Ok(Self {
            path: path.to_owned(),
            file,
        })
    }

    /// [`Output::create`] for an optional flag.
    pub fn create_opt(flag: &str, path: Option<&Path>) -> Result<Option<Self>> {
        path.map(|p| Self::create(flag, p)).transpose()
    }

    /// Whether this is standard output.
    pub fn is_stdout(&self) -> bool {
        self.file.is_none()
    }

    /// Write `text` and say so on standard error (unless it went to standard output).
    pub fn write(self, text: &str) -> Result<()> {
        use std::io::Write as _;
        match self.file {
            None => crate::output::print(text),
            Some(mut file) => {
                file.write_all(text.as_bytes())
                    .and_then(|()| file.flush())
                    .with_context(|| format!("writing {}", self.path.display()))?;
                eprintln!("wrote {}", self.path.display());
                Ok(())
            }
        }
    }
}

/// Print `table` (unless the JSON goes to standard output) and write `json_text` (the result
/// as JSON text) if asked.
pub fn present(table: &str, json_text: &str, json: Option<Output>) -> Result<()> {
    if !json.as_ref().is_some_and(Output::is_stdout) {
        crate::output::print(table)?;
    }
    if let Some(out) = json {
        write_json(out, json_text)?;
    }
    Ok(())
}

/// Write JSON text, with a final newline.
pub fn write_json(out: Output, json_text: &str) -> Result<()> {
    out.write(&format!("{json_text}\n"))
}

/// The part file of a sharded run: `--shard` needs `--json`. Created before any work.
pub fn part_output(json: Option<&PathBuf>) -> Result<Output> {
    let path =
        json.context("--shard K/N needs --json FILE: the part file that `cornerbot merge` reads")?;
    Output::create("--json", path)
}
