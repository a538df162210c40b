//! The writer thread's failures reach the caller as typed errors — a full disk at the latest by
//! `finish`, every call after it an error too, a panicking writer an error — and nothing hangs;
//! `flush` returns when the file has the data; a refused configuration creates no file, and a
//! log that a recorder is writing is refused to a second one without being touched.

mod common;

use std::io::{self, Cursor, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use common::synthetic::{self, FRAMES_PER_S, FRAME_NS};
use cornerbot_runlog::{LogReader, RecordError, Recorder, RecorderConfig};
use hal::MotorCommand;
use rand::SeedableRng;

/// A disk that fills up after `room` bytes (or, with `panic`, a writer that panics there).
#[derive(Debug)]
struct Disk {
    room: usize,
    written: Arc<AtomicUsize>,
    panic: bool,
}

impl Disk {
    fn new(room: usize, panic: bool) -> (Self, Arc<AtomicUsize>) {
        let written = Arc::new(AtomicUsize::new(0));
        let disk = Self {
            room,
            written: Arc::clone(&written),
            panic,
        };
        (disk, written)
    }
}

impl Write for Disk {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let used = self.written.load(Ordering::SeqCst);
        if used + buf.len() > self.room {
            if self.panic {
                panic!("test writer panics at byte {used}");
            }
            return Err(io::Error::new(io::ErrorKind::StorageFull, "test disk full"));
        }
        self.written.fetch_add(buf.len(), Ordering::SeqCst);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Bytes a recorder with `config` writes at creation (its writer thread writes them first).
fn creation_bytes(config: RecorderConfig) -> usize {
    let (disk, written) = Disk::new(usize::MAX, false);
    let mut rec = Recorder::new(disk, config).unwrap();
    rec.flush().unwrap();
    let n = written.load(Ordering::SeqCst);
    drop(rec);
    n
}

/// Record frames and commands until a call fails (at most `frames` frames); the error and how
/// many frames went in first.
fn record_until_error<W: Write + Send + 'static>(
    rec: &mut Recorder<W>,
    frames: u64,
) -> Option<(u64, RecordError)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for i in 0..frames {
        let t = i * FRAME_NS;
        let r = rec
            .record_frame(t, &synthetic::frame(i, &mut rng))
            .and_then(|()| {
                rec.record_command(
                    t,
                    &MotorCommand {
                        seq: i as u32,
                        wheels: [0.1, 0.2],
                    },
                )
            });
        if let Err(e) = r {
            return Some((i, e));
        }
    }
    None
}

#[test]
fn a_full_disk_is_an_error_and_so_is_every_later_call() {
    let config = || synthetic::config(5);
    let room = creation_bytes(config()) + 20_000;
    let (disk, _) = Disk::new(room, false);
    let mut rec = Recorder::new(disk, config()).unwrap();
    // 20 kB hold a few seconds of frames and commands; 10 minutes do not.
    let (at, e) = record_until_error(&mut rec, 600 * FRAMES_PER_S).expect("an error");
    assert!(
        matches!(&e, RecordError::Io { source, .. } if source.kind() == io::ErrorKind::StorageFull),
        "{e}"
    );
    assert!(at > FRAMES_PER_S, "failed after {at} frames");
    // Every later call says the writer has stopped, and why.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let later = rec
        .record_frame(0, &synthetic::frame(0, &mut rng))
        .unwrap_err();
    assert!(matches!(later, RecordError::WriterFailed { .. }), "{later}");
    assert!(later.to_string().contains("test disk full"), "{later}");
    assert!(matches!(
        rec.flush().unwrap_err(),
        RecordError::WriterFailed { .. }
    ));
    let end = rec.finish().unwrap_err();
    assert!(matches!(end, RecordError::WriterFailed { .. }), "{end}");
}

#[test]
fn a_disk_that_fills_up_at_the_end_fails_finish() {
    let config = || synthetic::config(6);
    // Room for the data, not for the summary.
    let room = {
        let (disk, written) = Disk::new(usize::MAX, false);
        let mut rec = Recorder::new(disk, config()).unwrap();
        assert!(record_until_error(&mut rec, 30).is_none());
        rec.flush().unwrap();
        written.load(Ordering::SeqCst)
    };
    let (disk, _) = Disk::new(room, false);
    let mut rec = Recorder::new(disk, config()).unwrap();
    assert!(record_until_error(&mut rec, 30).is_none());
    let e = rec.finish().unwrap_err();
    assert!(
        matches!(&e, RecordError::Io { source, .. } if source.kind() == io::ErrorKind::StorageFull),
        "{e}"
    );
}

#[test]
fn a_panicking_writer_is_an_error_not_a_hang() {
    let config = || synthetic::config(7);
    let room = creation_bytes(config()) + 20_000;
    let (disk, _) = Disk::new(room, true);
    let mut rec = Recorder::new(disk, config()).unwrap();
    let (_, e) = record_until_error(&mut rec, 600 * FRAMES_PER_S).expect("an error");
    assert!(matches!(e, RecordError::WriterPanicked { .. }), "{e}");
    assert!(e.to_string().contains("test writer panics"), "{e}");
    assert!(rec.finish().is_err());
}

#[test]
fn flush_returns_when_the_data_is_in_the_file() {
    let path = common::temp_path("flushed.mcap");
    let mut rec = Recorder::create(&path, synthetic::config(9)).unwrap();
    assert!(record_until_error(&mut rec, 7).is_none());
    rec.flush().unwrap();
    let partial = LogReader::open_partial(&path).unwrap();
    assert_eq!(partial.log.frames().count(), 7);
    assert_eq!(partial.log.commands().count(), 7);
    assert!(partial.error.is_some(), "not finished yet");
    rec.finish().unwrap();
    assert_eq!(LogReader::open(&path).unwrap().frames().count(), 7);
}

#[test]
fn batches_cut_by_size_give_the_same_file() {
    // No flush for the whole run (one period): batches are cut by size only, yet the file is
    // the same every time and holds everything.
    let run = || {
        let mut config = synthetic::config(10);
        config.chunk_policy.flush_period_ns = u64::MAX;
        let mut rec = Recorder::new(Cursor::new(Vec::new()), config).unwrap();
        let w = synthetic::record(&mut rec, 10, 3_000, |_| {}).unwrap();
        (rec.finish().unwrap().into_inner(), w)
    };
    let (a, w) = run();
    let (b, _) = run();
    assert!(a == b);
    let log = LogReader::from_bytes("mem.mcap", a).unwrap();
    assert_eq!(log.frames().count(), w.frames.len());
}

#[test]
fn a_disk_full_at_creation_is_reported_by_the_first_call() {
    // The header and definitions are written by the writer thread: no room at all is an error
    // of the next call, not a hang or a panic.
    let (disk, _) = Disk::new(10, false);
    let mut rec = Recorder::new(disk, synthetic::config(11)).unwrap();
    let (_, e) = record_until_error(&mut rec, 600 * FRAMES_PER_S).expect("an error");
    assert!(matches!(e, RecordError::Io { .. }), "{e}");
    assert!(rec.finish().is_err());
}

#[test]
fn a_refused_configuration_leaves_no_file_behind() {
    let dir = std::env::temp_dir().join(format!("cornerbot-refused-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let mut config = synthetic::config(1);
    config.sensors[1].name = config.sensors[0].name.clone();
    let err = Recorder::create(&path, config)
        .err()
        .expect("two sensors of one name are refused");
    assert!(matches!(err, RecordError::Config(_)), "{err}");
    assert!(
        !path.exists(),
        "a refused recorder created {}",
        path.display()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_being_written_is_refused_to_a_second_recorder_and_kept_whole() {
    let dir = std::env::temp_dir().join(format!("cornerbot-busy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let mut first = Recorder::create(&path, synthetic::config(3)).unwrap();
    let written = synthetic::record(&mut first, 3, 2 * FRAMES_PER_S, |_| {}).unwrap();
    first.flush().unwrap();
    let before = std::fs::metadata(&path).unwrap().len();
    assert!(before > 0);

    let err = Recorder::create(&path, synthetic::config(4))
        .err()
        .expect("a second recorder on a log being written is refused");
    assert!(matches!(err, RecordError::Busy { .. }), "{err}");
    assert!(
        err.to_string().contains("another run is writing this log"),
        "{err}"
    );
    // Refused before truncating: the first run's data is all still there and it finishes.
    assert_eq!(std::fs::metadata(&path).unwrap().len(), before);
    drop(first.finish().unwrap());
    let log = LogReader::open(&path).unwrap();
    assert_eq!(log.frames().count(), written.frames.len());

    // Once the first recorder is finished, the path is free again.
    let again = Recorder::create(&path, synthetic::config(5)).unwrap();
    drop(again.finish().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_recorded_over_a_longer_file_replaces_it_whole() {
    let dir = std::env::temp_dir().join(format!("cornerbot-replace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    // What the same inputs give in memory: the file must end up exactly this.
    let mut memory = Recorder::new(Cursor::new(Vec::new()), synthetic::config(6)).unwrap();
    synthetic::record(&mut memory, 6, FRAMES_PER_S, |_| {}).unwrap();
    let expected = memory.finish().unwrap().into_inner();

    std::fs::write(&path, vec![0xAB; 4 * expected.len()]).unwrap();
    let mut rec = Recorder::create(&path, synthetic::config(6)).unwrap();
    let written = synthetic::record(&mut rec, 6, FRAMES_PER_S, |_| {}).unwrap();
    drop(rec.finish().unwrap());
    assert_eq!(std::fs::read(&path).unwrap(), expected);
    assert_eq!(
        LogReader::open(&path).unwrap().frames().count(),
        written.frames.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
