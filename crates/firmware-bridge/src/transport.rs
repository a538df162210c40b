//! Byte transports under [`BoardRobot`](crate::BoardRobot): a trait, the serial port
//! implementation, and an in-memory pipe for tests and in-process virtual boards.
//!
//! A [`Connector`] opens a [`Transport`]; the robot calls it again to reconnect after the port
//! disappeared, so a connector names a *place* (a device path, a hub), not an open handle.

use std::collections::VecDeque;
use std::io;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use hal::source::shown;

/// A failure of the byte link itself.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The port is gone or closed by the other side (unplugged adapter, closed pty, …).
    #[error("{what}: disconnected: {reason}")]
    Disconnected {
        /// Which port (a path as [`hal::source::shown`] shows it).
        what: String,
        /// What the OS said.
        reason: String,
    },
    /// The port could not be opened.
    #[error("{what}: cannot open: {reason}")]
    Open {
        /// Which port (a path as [`hal::source::shown`] shows it).
        what: String,
        /// What the OS said.
        reason: String,
    },
}

/// A bidirectional byte stream to the board.
pub trait Transport: Send {
    /// Wait at most `timeout` for bytes and read some into `buf`. `Ok(0)` means none arrived in
    /// time; the link is still up.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;
    /// Write all of `bytes`.
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
}

/// Opens (and re-opens) a transport.
pub trait Connector: Send {
    /// The transport this connector opens.
    type Transport: Transport;
    /// Open the link. Called once at start and again after every disconnect.
    fn connect(&mut self) -> Result<Self::Transport, TransportError>;
    /// Human-readable name of the place, for errors (`/dev/ttyUSB0`; a path as
    /// [`hal::source::shown`] shows it).
    fn describe(&self) -> String;
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        (**self).read(buf, timeout)
    }
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        (**self).write_all(bytes)
    }
}

/// A serial device (or pseudo-terminal) by path, 8N1, no flow control.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SerialConnector {
    /// Device path, e.g. `/dev/ttyUSB0` or a pty slave such as `/dev/pts/3`.
    pub path: String,
    /// Baud rate (the reference firmware uses 115200).
    pub baud: u32,
}

impl SerialConnector {
    /// Connector for `path` at `baud`.
    pub fn new(path: impl Into<String>, baud: u32) -> Self {
        SerialConnector {
            path: path.into(),
            baud,
        }
    }
}

/// An open serial port.
pub struct SerialTransport {
    port: Box<dyn serialport::SerialPort>,
    what: String,
}

impl std::fmt::Debug for SerialTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialTransport")
            .field("what", &self.what)
            .finish()
    }
}

impl Connector for SerialConnector {
    type Transport = SerialTransport;
    fn connect(&mut self) -> Result<SerialTransport, TransportError> {
        let port = serialport::new(&self.path, self.baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(Duration::from_millis(10))
            .open()
            .map_err(|e| TransportError::Open {
                what: self.describe(),
                reason: open_reason(&self.path, &e),
            })?;
        Ok(SerialTransport {
            port,
            what: self.describe(),
        })
    }
    fn describe(&self) -> String {
        shown(&self.path).to_string()
    }
}

/// Why `path` could not be opened as a port: the OS's words, and what the path is when it is
/// not a device at all (the OS only says "Not a typewriter" for a regular file or /dev/null).
fn open_reason(path: &str, e: &serialport::Error) -> String {
    let what = match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Some("a directory"),
        Ok(m) if m.is_file() => Some("a regular file"),
        // ENOTTY, as glibc and BSD word it.
        _ if ["Not a typewriter", "Inappropriate ioctl"]
            .iter()
            .any(|t| e.to_string().contains(t)) =>
        {
            Some("a device but not a terminal")
        }
        _ => None,
    };
    match what {
        Some(what) => format!("{e}: it is {what}, not a serial port"),
        // serialport's words when another process holds the port's flock: it is in use.
        None if e.to_string().contains("exclusive lock") => format!(
            "{e}: another program has the port open (another host, a serial monitor); close it \
             first"
        ),
        None => e.to_string(),
    }
}

impl SerialTransport {
    fn gone(&self, e: impl std::fmt::Display) -> TransportError {
        TransportError::Disconnected {
            what: self.what.clone(),
            reason: e.to_string(),
        }
    }
}

impl Transport for SerialTransport {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        // serialport rejects a zero timeout on some platforms; a microsecond is "poll".
        let timeout = timeout.max(Duration::from_micros(1));
        self.port.set_timeout(timeout).map_err(|e| self.gone(e))?;
        match self.port.read(buf) {
            // poll() said readable but there was nothing: end of file, the other side closed.
            Ok(0) => Err(self.gone("end of file")),
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(0),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => Ok(0),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(0),
            Err(e) => Err(self.gone(e)),
        }
    }
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.port
            .set_timeout(Duration::from_millis(200))
            .map_err(|e| self.gone(e))?;
        io::Write::write_all(&mut self.port, bytes).map_err(|e| self.gone(e))?;
        io::Write::flush(&mut self.port).map_err(|e| self.gone(e))
    }
}

/// The board end of a pseudo-terminal, for virtual boards: the host opens [`path`](Self::path)
/// (or a stable symlink to it) with a [`SerialConnector`] exactly as it would a real port.
///
/// It keeps one slave descriptor open itself (without TIOCEXCL or flock, so the host can still
/// open the port exclusively), so the host may close and reopen the port while the board keeps
/// running. Dropping it closes the master: to the host the port disappears, as when a USB adapter
/// is unplugged.
#[cfg(unix)]
pub struct PseudoTerminal {
    master: serialport::TTYPort,
    _slave: serialport::TTYPort,
    path: String,
}

#[cfg(unix)]
impl std::fmt::Debug for PseudoTerminal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PseudoTerminal")
            .field("path", &self.path)
            .finish()
    }
}

#[cfg(unix)]
impl PseudoTerminal {
    /// A new pseudo-terminal in raw mode.
    pub fn open() -> Result<Self, TransportError> {
        let fail = |e: serialport::Error| TransportError::Open {
            what: "pseudo-terminal".into(),
            reason: e.to_string(),
        };
        let (master, slave) = serialport::TTYPort::pair().map_err(fail)?;
        let path = serialport::SerialPort::name(&slave).unwrap_or_default();
        Ok(PseudoTerminal {
            master,
            _slave: slave,
            path,
        })
    }

    /// A new pseudo-terminal, and `link` (re)pointed at it atomically — a stable name like
    /// `/dev/serial/by-id/…` that survives an unplug/replug. An existing symlink at `link` (or
    /// at the temporary `link.new`) is replaced unless it points to a pty that is still open
    /// (another board's); any other existing file is refused.
    pub fn open_with_link(link: &std::path::Path) -> Result<Self, TransportError> {
        let mut tmp = link.as_os_str().to_owned();
        tmp.push(".new");
        let tmp = std::path::PathBuf::from(tmp);
        for path in [link, tmp.as_path()] {
            if let Ok(meta) = path.symlink_metadata() {
                if !meta.file_type().is_symlink() {
                    return Err(TransportError::Open {
                        what: shown(path).to_string(),
                        reason: "exists and is not a symlink; refusing to replace it".into(),
                    });
                }
            }
        }
        // A pty's /dev/pts/N exists only while its master is open: a link whose pty still
        // exists is another virtual board's, and re-pointing it would take that board's host.
        if let Ok(target) = std::fs::read_link(link) {
            if target.starts_with("/dev/pts") && target.exists() {
                return Err(TransportError::Open {
                    what: shown(link).to_string(),
                    reason: format!(
                        "points to {}, which is still open (another virtual board?); stop that \
                         board, or remove the link if the terminal is not a board's",
                        shown(&target)
                    ),
                });
            }
        }
        let pty = Self::open()?;
        let fail = |e: io::Error| TransportError::Open {
            what: shown(link).to_string(),
            reason: e.to_string(),
        };
        let _ = std::fs::remove_file(&tmp);
        std::os::unix::fs::symlink(&pty.path, &tmp).map_err(fail)?;
        std::fs::rename(&tmp, link).map_err(fail)?;
        Ok(pty)
    }

    /// Path of the slave device (`/dev/pts/N`), the port the host opens.
    pub fn path(&self) -> &str {
        &self.path
    }
}

#[cfg(unix)]
impl Transport for PseudoTerminal {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let gone = |e: &dyn std::fmt::Display| TransportError::Disconnected {
            what: self.path.clone(),
            reason: e.to_string(),
        };
        serialport::SerialPort::set_timeout(
            &mut self.master,
            timeout.max(Duration::from_micros(1)),
        )
        .map_err(|e| gone(&e))?;
        match io::Read::read(&mut self.master, buf) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                        | io::ErrorKind::WouldBlock
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(gone(&e)),
        }
    }
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        io::Write::write_all(&mut self.master, bytes).map_err(|e| TransportError::Disconnected {
            what: self.path.clone(),
            reason: e.to_string(),
        })
    }
}

/// One direction of an in-memory pipe.
#[derive(Debug, Default)]
struct Channel {
    bytes: VecDeque<u8>,
    closed: bool,
}

#[derive(Debug, Default)]
struct Shared {
    chan: Mutex<Channel>,
    ready: Condvar,
}

/// One end of an in-memory byte pipe (see [`memory_pipe`]). Dropping or [`close`](Self::close)-ing
/// either end disconnects both.
#[derive(Debug)]
pub struct MemoryTransport {
    rx: Arc<Shared>,
    tx: Arc<Shared>,
}

/// A connected pair of in-memory transports: what one writes, the other reads.
pub fn memory_pipe() -> (MemoryTransport, MemoryTransport) {
    let a = Arc::new(Shared::default());
    let b = Arc::new(Shared::default());
    (
        MemoryTransport {
            rx: a.clone(),
            tx: b.clone(),
        },
        MemoryTransport { rx: b, tx: a },
    )
}

fn lock(s: &Shared) -> std::sync::MutexGuard<'_, Channel> {
    // A poisoned lock only means another thread panicked mid-push; the bytes are still usable.
    s.chan.lock().unwrap_or_else(|p| p.into_inner())
}

impl MemoryTransport {
    /// Disconnect both directions.
    pub fn close(&self) {
        for s in [&self.rx, &self.tx] {
            lock(s).closed = true;
            s.ready.notify_all();
        }
    }

    /// Whether the pipe was closed by either end.
    pub fn is_closed(&self) -> bool {
        lock(&self.rx).closed
    }
}

impl Drop for MemoryTransport {
    fn drop(&mut self) {
        self.close();
    }
}

fn memory_gone() -> TransportError {
    TransportError::Disconnected {
        what: "memory pipe".into(),
        reason: "closed".into(),
    }
}

impl Transport for MemoryTransport {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        let mut ch = lock(&self.rx);
        if ch.bytes.is_empty() && !ch.closed {
            ch = self
                .rx
                .ready
                .wait_timeout_while(ch, timeout, |c| c.bytes.is_empty() && !c.closed)
                .unwrap_or_else(|p| p.into_inner())
                .0;
        }
        if ch.bytes.is_empty() {
            return if ch.closed { Err(memory_gone()) } else { Ok(0) };
        }
        let n = buf.len().min(ch.bytes.len());
        for (dst, src) in buf.iter_mut().zip(ch.bytes.drain(..n)) {
            *dst = src;
        }
        Ok(n)
    }
    fn write_all(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let mut ch = lock(&self.tx);
        if ch.closed {
            return Err(memory_gone());
        }
        ch.bytes.extend(bytes);
        self.tx.ready.notify_all();
        Ok(())
    }
}

/// A place where a board end can plug in a fresh in-memory link, and a [`Connector`] that takes the
/// host end. Lets tests unplug and replug a board without a pseudo-terminal.
#[derive(Clone, Debug, Default)]
pub struct MemoryHub {
    slot: Arc<Mutex<Option<MemoryTransport>>>,
}

impl MemoryHub {
    /// An empty hub (connecting fails until a board plugs in).
    pub fn new() -> Self {
        Self::default()
    }
    /// Create a new link; the host end waits in the hub, the board end is returned.
    pub fn plug(&self) -> MemoryTransport {
        let (host, board) = memory_pipe();
        *self.slot.lock().unwrap_or_else(|p| p.into_inner()) = Some(host);
        board
    }
}

impl Connector for MemoryHub {
    type Transport = MemoryTransport;
    fn connect(&mut self) -> Result<MemoryTransport, TransportError> {
        self.slot
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
            .ok_or_else(|| TransportError::Open {
                what: "memory hub".into(),
                reason: "no board plugged in".into(),
            })
    }
    fn describe(&self) -> String {
        "memory hub".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_pipe_carries_bytes_and_reports_close() {
        let (mut a, mut b) = memory_pipe();
        a.write_all(&[1, 2, 3]).unwrap();
        let mut buf = [0u8; 8];
        assert_eq!(b.read(&mut buf, Duration::from_millis(10)).unwrap(), 3);
        assert_eq!(&buf[..3], &[1, 2, 3]);
        assert_eq!(b.read(&mut buf, Duration::from_millis(1)).unwrap(), 0);
        drop(a);
        assert!(matches!(
            b.read(&mut buf, Duration::from_millis(1)),
            Err(TransportError::Disconnected { .. })
        ));
    }

    #[cfg(unix)]
    #[test]
    fn pseudo_terminal_carries_bytes_both_ways_and_survives_a_host_reopen() {
        let mut board = PseudoTerminal::open().unwrap();
        let mut conn = SerialConnector::new(board.path(), 115_200);
        let mut buf = [0u8; 16];
        for round in 0..2u8 {
            let mut host = conn.connect().unwrap();
            host.write_all(&[1, 2, round]).unwrap();
            let mut got = Vec::new();
            while got.len() < 3 {
                let n = board.read(&mut buf, Duration::from_millis(200)).unwrap();
                assert!(n > 0, "no bytes from the host");
                got.extend_from_slice(&buf[..n]);
            }
            assert_eq!(got, [1, 2, round]);
            board.write_all(&[9, round]).unwrap();
            let mut got = Vec::new();
            while got.len() < 2 {
                let n = host.read(&mut buf, Duration::from_millis(200)).unwrap();
                assert!(n > 0, "no bytes from the board");
                got.extend_from_slice(&buf[..n]);
            }
            assert_eq!(got, [9, round]);
        }
        // Unplug: the host's next read reports the port gone.
        let mut host = conn.connect().unwrap();
        drop(board);
        assert!(matches!(
            host.read(&mut buf, Duration::from_millis(200)),
            Err(TransportError::Disconnected { .. })
        ));
    }

    #[test]
    fn hub_hands_out_each_plugged_link_once() {
        let mut hub = MemoryHub::new();
        assert!(hub.connect().is_err());
        let _board = hub.plug();
        assert!(hub.connect().is_ok());
        assert!(hub.connect().is_err());
    }
}
