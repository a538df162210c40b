//! Writing to standard output: a closed pipe (`cornerbot … | head`) ends output quietly instead of
//! panicking as `print!` would.

use std::io::Write;

/// Write `text` to stdout; a broken pipe is not an error.
pub fn print(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
