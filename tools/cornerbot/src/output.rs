//! Writing to standard output: a closed pipe (`cornerbot … | head`) ends output quietly instead of
//! panicking as `print!` would, and any other failure (a full disk behind `> FILE`) is an error
//! that says it was standard output that could not be written.

use std::io::Write;

use anyhow::Context as _;

/// What a failed write to standard output is reported as (the OS error alone names no file).
pub const STDOUT: &str = "writing to standard output";

/// Refuse, before any work, a file whose path a `--json` report gives but cannot: JSON strings
/// are UTF-8 text, and a name with U+FFFD in place of its bytes would name another file.
pub fn json_names(path: &std::path::Path) -> anyhow::Result<()> {
    anyhow::ensure!(
        path.to_str().is_some(),
        "{}: the name is not valid UTF-8, and --json gives it as a JSON string (UTF-8 \
         text); rename the file, or leave out --json",
        testbed::hal::source::shown(path)
    );
    Ok(())
}

/// Write `text` to stdout; a broken pipe is not an error.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = QuietStdout::new();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .context(STDOUT)
}

/// Write a run's result as pretty JSON and a newline to stdout, streamed (a long run's result is ~100 MB
/// of JSON, not worth holding as one string); a broken pipe is not an error.
pub fn print_json(value: &testbed::physics_run::PhysicsRunResult) -> anyhow::Result<()> {
    let mut out = QuietStdout::new();
    serde_json::to_writer_pretty(&mut out, value)
        .map_err(std::io::Error::from)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush())
        .context(STDOUT)
}

/// Standard output as a writer that takes everything once the pipe is closed (`… | head`), so a
/// command streaming to it runs to its end and exits 0, as [`print()`] does.
pub struct QuietStdout {
    out: std::io::BufWriter<std::io::StdoutLock<'static>>,
    closed: bool,
}

impl QuietStdout {
    pub fn new() -> Self {
        Self {
            out: std::io::BufWriter::new(std::io::stdout().lock()),
            closed: false,
        }
    }

    fn quiet(&mut self, r: std::io::Result<()>) -> std::io::Result<()> {
        match r {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            other => other,
        }
    }
}

impl Write for QuietStdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if !self.closed {
            let r = self.out.write_all(buf);
            self.quiet(r)?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if self.closed {
            return Ok(());
        }
        let r = self.out.flush();
        self.quiet(r)
    }
}
