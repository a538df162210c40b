//! Guards for the files a command writes: is this the same file as that one, and may this
//! existing file be replaced.

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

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

/// Refuse to write an MCAP log to `path` (given by `flag`) if it is one of `others` (each with
/// what it is), or exists and is not an MCAP log: a log may replace an earlier log, never
/// anything else.
pub fn check_log_target(path: &Path, flag: &str, others: &[(&Path, &str)]) -> Result<()> {
    if let Some((_, what)) = others.iter().find(|(other, _)| same_file(path, other)) {
        bail!(
            "{flag} {}: that is {what}; refusing to overwrite it with the log",
            path.display()
        );
    }
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e).with_context(|| format!("{flag} {}", path.display())),
    };
    if meta.is_dir() {
        bail!("{flag} {}: is a directory, not a file", path.display());
    }
    if !starts_with_mcap_magic(path).with_context(|| format!("{flag} {}", path.display()))? {
        bail!(
            "{flag} {}: the file exists and is not an MCAP log; refusing to replace it \
             (remove it or choose another path)",
            path.display()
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
}
