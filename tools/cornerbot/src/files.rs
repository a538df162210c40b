//! Guards for the files a command writes: the folders made for them, is this the same file as
//! that one, may this existing file be replaced, and writing a file whole or not at all.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use testbed::hal::source::shown;

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// The folders made for an output: every output option (`--out`, `--log`, `--log-dir`,
/// `--json`, `--csv`, `--svg`, `-o`) makes the missing folders of its path, as `mkdir -p`
/// would. Dropped, this removes those of them that are still empty, deepest first, so a command
/// refused or failed before it wrote anything leaves no empty folders behind; a folder with
/// anything in it (an output, a log, a file a user put there meanwhile) is kept, so removing
/// never loses data.
#[must_use = "dropped at once, it removes the folders it made"]
pub struct MadeFolders(Vec<PathBuf>);

impl MadeFolders {
    /// No folders (nothing was made).
    pub fn none() -> Self {
        Self(Vec::new())
    }

    /// Make the folder `dir` (the value of `flag`) and its missing parents. A folder that cannot
    /// be made (a file in its place, no permission) is an error naming it.
    pub fn create(flag: &str, dir: &Path) -> Result<Self> {
        Self::make(flag, dir, dir)
    }

    /// Make the missing folders of the file `path` (the value of `flag`; "-", standard output,
    /// has none).
    pub fn parents_of(flag: &str, path: &Path) -> Result<Self> {
        match path.parent().filter(|d| !d.as_os_str().is_empty()) {
            Some(dir) if path.as_os_str() != "-" => Self::make(flag, path, dir),
            _ => Ok(Self::none()),
        }
    }

    fn make(flag: &str, named: &Path, dir: &Path) -> Result<Self> {
        let mut missing = Vec::new();
        let mut existing = None;
        for d in dir.ancestors().filter(|d| !d.as_os_str().is_empty()) {
            if d.symlink_metadata().is_ok() {
                existing = Some(d);
                break;
            }
            missing.push(d);
        }
        if let Some(d) = existing.filter(|d| !d.is_dir()) {
            if d == named {
                bail!("{flag} {}: exists and is not a folder", shown(&named));
            }
            bail!(
                "{flag} {}: {} exists and is not a folder",
                shown(&named),
                shown(&d)
            );
        }
        let mut made = Self::none();
        for d in missing.into_iter().rev() {
            match std::fs::create_dir(d) {
                Ok(()) => made.0.insert(0, d.to_path_buf()),
                // Made meanwhile (another shard writing beside this one): not ours to remove.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && d.is_dir() => {}
                Err(e) => {
                    return Err(anyhow::Error::new(e).context(format!(
                        "{flag} {}: cannot create the folder {}",
                        shown(&named),
                        shown(&d)
                    )))
                }
            }
        }
        Ok(made)
    }

    /// Keep the folders whatever they hold (the command has written what it was for).
    pub fn keep(&mut self) {
        self.0.clear();
    }
}

impl Drop for MadeFolders {
    fn drop(&mut self) {
        for d in &self.0 {
            // Fails, harmlessly, on a folder that is not empty.
            if std::fs::remove_dir(d).is_err() {
                break;
            }
        }
    }
}

/// `path` made absolute and free of `.`, `..` and symlinks as far as it exists, so two spellings
/// of one file compare equal even before the file is created.
fn identity(path: &Path) -> PathBuf {
    use std::path::Component;
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let mut resolved = PathBuf::new();
    for part in absolute.components() {
        match part {
            Component::CurDir => {}
            // `resolved` has its symlinks resolved, so dropping its last part is going up.
            Component::ParentDir => {
                resolved.pop();
            }
            other => {
                resolved.push(other);
                if let Ok(real) = resolved.canonicalize() {
                    resolved = real;
                }
            }
        }
    }
    resolved
}

/// Whether `a` and `b` name the same file: the same resolved path, or (both existing) the same
/// device and inode, which also catches hard links.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return (ma.dev(), ma.ino()) == (mb.dev(), mb.ino());
        }
    }
    identity(a) == identity(b)
}

/// Refuse, before any file is opened, an output (each `(flag, path)`; "-", standard output, is
/// not a file) that is one of the command's inputs (each `(path, what it is)`, e.g. "the world
/// file") or the file of an earlier output: `sweep W.ron --json W.ron` would replace the world
/// it reads, and `--json F --csv F` would keep only the last.
pub fn check_outputs(outputs: &[(&str, Option<&Path>)], inputs: &[(&Path, String)]) -> Result<()> {
    let outputs: Vec<(&str, &Path)> = outputs
        .iter()
        .filter_map(|&(flag, path)| Some((flag, path?)))
        .filter(|(_, path)| path.as_os_str() != "-")
        .collect();
    for (i, &(flag, path)) in outputs.iter().enumerate() {
        // Said before any work, not when the result is written at the end.
        if path.is_dir() {
            bail!("{flag} {}: a folder; give a file name", shown(&path));
        }
        if let Some((input, what)) = inputs.iter().find(|(p, _)| same_file(path, p)) {
            bail!(
                "{flag} {}: that is {what} {}; refusing to overwrite an input",
                shown(&path),
                shown(&input)
            );
        }
        if let Some((other, _)) = outputs[..i].iter().find(|(_, p)| same_file(path, p)) {
            bail!(
                "{flag} {}: also the {other} file; give each output its own file",
                shown(&path)
            );
        }
    }
    Ok(())
}

/// Refuse to write an MCAP log to `path` (given by `flag`) if it is one of `others` (each with
/// what it is), or exists and is not an MCAP log: a log may replace an earlier log, never
/// anything else.
pub fn check_log_target(path: &Path, flag: &str, others: &[(&Path, &str)]) -> Result<()> {
    if let Some((_, what)) = others.iter().find(|(other, _)| same_file(path, other)) {
        bail!(
            "{flag} {}: that is {what}; refusing to overwrite it with the log",
            shown(&path)
        );
    }
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        // Nothing there to replace; a folder of its path that cannot be made is said when the
        // folders are made (`MadeFolders`), naming the file in the way.
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(())
        }
        Err(e) => return Err(e).with_context(|| format!("{flag} {}", shown(&path))),
    };
    if meta.is_dir() {
        bail!("{flag} {}: is a directory, not a file", shown(&path));
    }
    if !starts_with_mcap_magic(path).with_context(|| format!("{flag} {}", shown(&path)))? {
        bail!(
            "{flag} {}: the file exists and is not an MCAP log; refusing to replace it \
             (remove it or choose another path)",
            shown(&path)
        );
    }
    Ok(())
}

/// Whether the file at `path` begins with the MCAP magic.
fn starts_with_mcap_magic(path: &Path) -> std::io::Result<bool> {
    let mut head = Vec::with_capacity(MCAP_MAGIC.len());
    std::fs::File::open(path)?
        .take(MCAP_MAGIC.len() as u64)
        .read_to_end(&mut head)?;
    Ok(head == MCAP_MAGIC)
}

/// Write the file at `path` with what `fill` writes, whole or not at all.
///
/// A regular file (or a new one) is written to a new file beside it, which replaces it only once
/// everything is written and on disk: a full disk or a quota never leaves a cut file under `path`
/// (a JSON file cut in the middle, a trace that ends early but looks complete), and an earlier
/// file is kept as it was. `sync_all` is what reports a write that a network file system or a
/// quota refuses only at close. A device or FIFO (`/dev/stdout`, a named pipe) is written in
/// place: it can be neither replaced nor truncated. An I/O error names `path`.
pub fn write_whole<T>(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<T>) -> Result<T> {
    let named = |e: anyhow::Error| {
        if e.is::<std::io::Error>() {
            e.context(format!("writing {}", shown(&path)))
        } else {
            e
        }
    };
    let beside = match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => bail!("writing {}: is a directory, not a file", shown(&path)),
        Ok(m) if !m.is_file() => None,
        // A symlink to nowhere: written through, to where it points, as `File::create` does.
        Err(_) if std::fs::symlink_metadata(path).is_ok() => None,
        _ => {
            // Through a symlink, the file it points to is replaced, not the link.
            let target = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
            match testbed::runlog::create_new_beside(&target, "partial") {
                Ok((tmp, file)) => Some((target, tmp, file)),
                // A file we may write in a folder we may not add to: written in place.
                Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied && target.exists() => {
                    None
                }
                Err(e) => return Err(named(e.into())),
            }
        }
    };
    let Some((target, tmp, file)) = beside else {
        let written = (|| {
            let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
            let value = fill(&mut out)?;
            out.flush()?;
            Ok(value)
        })();
        return written.map_err(named);
    };
    let written = (|| {
        if let Ok(old) = std::fs::metadata(&target) {
            file.set_permissions(old.permissions())?;
        }
        let mut out = std::io::BufWriter::with_capacity(1 << 16, file);
        let value = fill(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, &target)?;
        Ok(value)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(named)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spellings_of_one_file_are_the_same_file() {
        let dir = std::env::temp_dir().join(format!("cornerbot-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.txt");
        std::fs::write(&f, "x").unwrap();
        let name = dir.file_name().unwrap();
        let dotted = dir.join("..").join(name).join(".").join("a.txt");
        assert!(same_file(&f, &dotted));
        assert!(!same_file(&f, &dir.join("b.txt")));
        // Not yet existing, spelled two ways.
        let later = dir.join("new/x.mcap");
        assert!(same_file(&later, &dir.join("new/../new/./x.mcap")));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_written_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("cornerbot-whole-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("result.json");
        std::fs::write(&f, "earlier").unwrap();
        // A writer that fails half-way (a full disk): the earlier file is kept, nothing is left.
        let e = write_whole::<()>(&f, |w| {
            w.write_all(b"{\"half\": ")?;
            Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "test disk full").into())
        })
        .unwrap_err();
        assert!(
            format!("{e:#}").contains("writing") && format!("{e:#}").contains("test disk full")
        );
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "earlier");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // Through a symlink, the file it points to is replaced and the link kept.
        #[cfg(unix)]
        {
            let link = dir.join("link.json");
            std::os::unix::fs::symlink(&f, &link).unwrap();
            write_whole(&link, |w| Ok(w.write_all(b"new")?)).unwrap();
            assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
            assert_eq!(std::fs::read_to_string(&f).unwrap(), "new");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
