//! A log file's bytes for the strict walk: mapped into memory when it can be (pages of the page
//! cache, which the kernel can drop again, so a log larger than memory can be checked), else
//! read whole.

use std::fs::File;
use std::io::Read;
use std::ops::Deref;
use std::path::Path;

/// A log file's bytes, read or mapped.
#[derive(Debug)]
pub(crate) enum LogBytes {
    /// Read into memory.
    Owned(Vec<u8>),
    /// Mapped read-only, with the file whose shared lock guards the map.
    Mapped {
        map: memmap2::Mmap,
        /// Holds the shared lock (released when the file is closed, after the map is gone:
        /// fields drop in order).
        _file: File,
    },
}

impl Deref for LogBytes {
    type Target = [u8];

    fn deref(&self) -> &[u8] {
        match self {
            LogBytes::Owned(v) => v,
            LogBytes::Mapped { map, .. } => map,
        }
    }
}

/// The bytes of the file at `path`: mapped if it is a non-empty regular file whose shared lock
/// can be taken, else read whole (a pipe, an empty file, a file system without locks, or a log a
/// recorder is writing — what is there so far is read, as before mapping existed). Keep the
/// result only for a walk: while it is mapped, its lock keeps a recorder from replacing the log
/// (`RecordError::Busy`).
pub(crate) fn load(path: &Path) -> std::io::Result<LogBytes> {
    let mut file = File::open(path)?;
    let meta = file.metadata()?;
    let locked = match file.try_lock_shared() {
        Ok(()) => true,
        // A recorder holds the exclusive lock: it appends, and may truncate once it has
        // finished and another starts; a copy of what is there now is safe from both.
        Err(std::fs::TryLockError::WouldBlock) => false,
        Err(std::fs::TryLockError::Error(_)) => false,
    };
    if locked && meta.is_file() && meta.len() > 0 {
        // SAFETY: a map is undefined behaviour (SIGBUS on Linux) if the file shrinks or its
        // mapped bytes change while the map lives. Every cornerbot writer of a log takes the
        // exclusive advisory lock before it truncates or writes one (`Recorder::create`), and
        // the shared lock taken above is held as long as the map (the file lives beside it in
        // `LogBytes::Mapped`), so no cornerbot process changes the file meanwhile. Another
        // program ignoring the lock could — the risk every mapping reader (e.g. ripgrep) takes.
        // A `recover` writing over its own input writes a new file and renames it into place,
        // which leaves the mapped inode as it was.
        if let Ok(map) = unsafe { memmap2::Mmap::map(&file) } {
            // The walk reads front to back: let the kernel read ahead and drop pages behind.
            #[cfg(unix)]
            let _ = map.advise(memmap2::Advice::Sequential);
            return Ok(LogBytes::Mapped { map, _file: file });
        }
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.read_to_end(&mut bytes)?;
    Ok(LogBytes::Owned(bytes))
}

/// Whether `bytes` came from a map (for tests).
#[cfg(test)]
pub(crate) fn is_mapped(bytes: &LogBytes) -> bool {
    matches!(bytes, LogBytes::Mapped { .. })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("runlog-mapped-{}-{name}", std::process::id()));
        let _ = std::fs::remove_file(&p);
        p
    }

    #[test]
    fn maps_a_file_reads_an_empty_or_locked_one() {
        let path = temp("log");
        std::fs::write(&path, b"some bytes").unwrap();
        let bytes = load(&path).unwrap();
        assert!(is_mapped(&bytes));
        assert_eq!(&*bytes, b"some bytes");
        // While mapped, the shared lock keeps a recorder from taking the file.
        let other = File::options().write(true).open(&path).unwrap();
        assert!(other.try_lock().is_err());
        drop(bytes);
        // A recorder holds it: read, not mapped.
        other.try_lock().unwrap();
        let bytes = load(&path).unwrap();
        assert!(!is_mapped(&bytes));
        assert_eq!(&*bytes, b"some bytes");
        drop(other);
        std::fs::write(&path, b"").unwrap();
        let bytes = load(&path).unwrap();
        assert!(!is_mapped(&bytes) && bytes.is_empty());
        std::fs::remove_file(&path).unwrap();
    }
}
