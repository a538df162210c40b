//! `cornerbot merge`: the part files of a sharded sweep or comparison into one table; and the
//! writing of part files and JSON results that the sharded commands share.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use testbed::hal::source::shown;
use testbed::shard::{merge, Merged, Part};
use testbed::{compare, grid_svg, physics_sweep, report};

use crate::cli::MergeArgs;

pub fn run(args: MergeArgs) -> Result<()> {
    check_outputs(&args)?;
    let svg = svg_output(args.svg.as_deref(), false)?;
    let mut parts = Vec::with_capacity(args.parts.len());
    let mut empty = Vec::new();
    for (i, path) in args.parts.iter().enumerate() {
        // Named here: the shard check would call the file a duplicate of itself.
        if args.parts[..i].contains(path) {
            bail!("{}: given twice", shown(&path));
        }
        let text = read_part(path)?;
        // A shard creates its part file before its runs and fills it at the end, so a killed
        // shard leaves it empty: collected, to name every such shard at once.
        if text.trim().is_empty() {
            empty.push(shown(&path).to_string());
            continue;
        }
        let part = Part::from_json(&text).with_context(|| {
            format!(
                "{}: not a part file (written by `--shard K/N --json FILE`){}",
                shown(&path),
                whole_result(&text)
            )
        })?;
        parts.push((shown(&path).to_string(), part));
    }
    if !empty.is_empty() {
        bail!(
            "{}: empty; a shard leaves its part file empty until it has finished (it was killed, \
             failed or is still running): run it again",
            empty.join(", ")
        );
    }
    let runs: usize = parts.iter().map(|(_, p)| p.len()).sum();
    let merged = merge(parts)?;
    eprintln!("merged {} parts, {runs} runs", args.parts.len());
    let (table, csv, grids) = match &merged {
        Merged::Sweep(r) => (
            report::markdown(r),
            report::csv(r),
            grid_svg::sweep_grids(r),
        ),
        Merged::PhysicsSweep(r) => (
            physics_sweep::markdown(r),
            physics_sweep::csv(r),
            grid_svg::physics_grids(r),
        ),
        Merged::Compare(r) => (
            compare::markdown(r),
            compare::csv(r),
            vec![grid_svg::compare_grid(r)],
        ),
    };
    // The JSON is the inner result, exactly what the unsharded command writes.
    let json_text = match &merged {
        Merged::Sweep(r) => serde_json::to_string_pretty(r)?,
        Merged::PhysicsSweep(r) => serde_json::to_string_pretty(r)?,
        Merged::Compare(r) => serde_json::to_string_pretty(r)?,
    };
    // Every output checked and opened before any is written: a refused --csv must not leave
    // the table and the JSON written behind it.
    let csv = match &args.csv {
        None => None,
        Some(path) => Some((Output::create("--csv", path)?, csv)),
    };
    present(
        &table,
        &json_text,
        Output::create_opt("--json", args.json.as_deref())?,
    )?;
    if let Some((out, csv)) = csv {
        out.write(&csv)?;
    }
    if let Some(out) = svg {
        out.write(&grid_svg::grids_svg(&grids))?;
    }
    Ok(())
}

/// For a file that is the `--json` of a whole (unsharded) command, which has nothing to merge:
/// what it is, after a separator; else nothing.
fn whole_result(text: &str) -> &'static str {
    let Ok(serde_json::Value::Object(top)) = serde_json::from_str(text) else {
        return "";
    };
    let has = |k: &str| top.contains_key(k);
    if has("kind") {
        ""
    } else if has("cells") && has("variant_totals") && !has("overall") {
        ": it is the whole result of an unsharded `sweep --json`, which needs no merge"
    } else if has("cells") && has("overall") {
        ": it is the whole result of an unsharded `sweep --physics --json`, which needs no merge"
    } else if has("rows") && has("scenario") {
        ": it is the whole result of an unsharded `compare --json`, which needs no merge"
    } else {
        ""
    }
}

/// Refuse an output that is one of the part files (the merged result would replace a shard's
/// work) or the file of another output, before any file is opened.
/// The text of the part file `path`. A folder, or a file that is not text (an MCAP log in the
/// part list), is named as not a part file rather than by the OS's or UTF-8's words alone.
fn read_part(path: &Path) -> Result<String> {
    let not_part = || {
        format!(
            "{}: not a part file (written by `--shard K/N --json FILE`)",
            shown(&path)
        )
    };
    if path.is_dir() {
        bail!("{}: it is a folder", not_part());
    }
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", shown(&path)))?;
    String::from_utf8(bytes).map_err(|e| {
        let what = if e.as_bytes().starts_with(b"\x89MCAP") {
            "it is an MCAP log"
        } else {
            "it is not text"
        };
        anyhow::anyhow!("{}: {what}", not_part())
    })
}

fn check_outputs(args: &MergeArgs) -> Result<()> {
    let parts: Vec<(&Path, String)> = args
        .parts
        .iter()
        .map(|p| (p.as_path(), "the part file".to_string()))
        .collect();
    crate::files::check_outputs(
        &[
            ("--json", args.json.as_deref()),
            ("--csv", args.csv.as_deref()),
            ("--svg", args.svg.as_deref()),
        ],
        &parts,
    )
}

/// An output file (or "-": standard output), opened before any work so that a bad path fails at
/// once rather than after every run; missing folders are made. An existing file keeps its
/// content until the new text is written whole (a full disk keeps it as it was), and a file
/// opened here but never written is removed again, with the folders made for it: a failed run
/// loses nothing and leaves nothing behind.
pub struct Output {
    path: PathBuf,
    file: Option<std::fs::File>,
    /// The file did not exist before (so it is removed if nothing is written).
    created: bool,
    /// Dropped after `file` (fields drop in order, after `Drop::drop` has removed the file).
    folders: crate::files::MadeFolders,
}

impl Output {
    /// Open `path` ("-": standard output) for writing, the value of `flag`.
    pub fn create(flag: &str, path: &Path) -> Result<Self> {
        if path.as_os_str() == "-" {
            return Ok(Self {
                path: path.to_owned(),
                file: None,
                created: false,
                folders: crate::files::MadeFolders::parents_of(flag, path)?,
            });
        }
        let folders = crate::files::MadeFolders::parents_of(flag, path)?;
        let created = std::fs::symlink_metadata(path).is_err();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .with_context(|| format!("{flag}: opening {} for writing", shown(&path)))?;
        Ok(Self {
            path: path.to_owned(),
            file: Some(file),
            created,
            folders,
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

    /// Replace the file's content with `text`, whole or not at all ([`crate::files::write_whole`]),
    /// and say so on standard error (or print it, for standard output). A device or FIFO is
    /// written in place, through the handle opened at the start (a FIFO's reader is already there).
    pub fn write(mut self, text: &str) -> Result<()> {
        use std::io::Write as _;
        let Some(file) = self.file.as_mut() else {
            return crate::output::print(text);
        };
        if file.metadata().is_ok_and(|m| m.is_file()) {
            crate::files::write_whole(&self.path, |w| Ok(w.write_all(text.as_bytes())?))?;
        } else {
            file.write_all(text.as_bytes())
                .and_then(|()| file.flush())
                .with_context(|| format!("writing {}", shown(&self.path)))?;
        }
        // Written: nothing for `drop` to remove.
        self.file = None;
        self.folders.keep();
        eprintln!("wrote {}", shown(&self.path));
        Ok(())
    }
}

impl Drop for Output {
    fn drop(&mut self) {
        // Opened for a run that then failed: do not leave an empty file behind.
        if self.file.take().is_some() && self.created {
            let _ = std::fs::remove_file(&self.path);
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

/// The `--svg` picture of a table, opened before any work. A picture is not printed, so "-" is
/// refused; so is `--svg` with `--shard`, whose part file has no table yet.
pub fn svg_output(path: Option<&Path>, sharded: bool) -> Result<Option<Output>> {
    let Some(path) = path else {
        return Ok(None);
    };
    if sharded {
        bail!("--svg: a shard has no table; `cornerbot merge --svg FILE` draws the merged one");
    }
    if path.as_os_str() == "-" {
        bail!("--svg: give a file name; a picture is not printed on standard output");
    }
    Output::create("--svg", path).map(Some)
}

/// The `--csv` file of a batch command, created before the runs; a shard has none.
pub fn csv_output(path: Option<&Path>, sharded: bool) -> Result<Option<Output>> {
    let Some(path) = path else {
        return Ok(None);
    };
    if sharded {
        bail!("--csv: a shard has no table; `cornerbot merge --csv FILE` writes the merged one");
    }
    Output::create("--csv", path).map(Some)
}

/// The part file of a sharded run: `--shard` needs `--json`. Created before any work.
pub fn part_output(json: Option<&PathBuf>) -> Result<Output> {
    let path =
        json.context("--shard K/N needs --json FILE: the part file that `cornerbot merge` reads")?;
    Output::create("--json", path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_never_written_loses_nothing_and_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("cornerbot-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // New file, never written (the run failed): removed again.
        let new = dir.join("new.json");
        drop(Output::create("--json", &new).unwrap());
        assert!(!new.exists());
        // An earlier result, never written over: kept as it was.
        let old = dir.join("old.json");
        std::fs::write(&old, "an earlier, longer result").unwrap();
        drop(Output::create("--json", &old).unwrap());
        assert_eq!(
            std::fs::read_to_string(&old).unwrap(),
            "an earlier, longer result"
        );
        // Written: replaced whole.
        Output::create("--json", &old)
            .unwrap()
            .write("new")
            .unwrap();
        assert_eq!(std::fs::read_to_string(&old).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
