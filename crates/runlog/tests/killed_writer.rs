//! A writer killed with SIGKILL mid-run leaves a file whose complete chunks are all readable,
//! and `recover` turns it into a valid, indexed file holding exactly those chunks' messages.
//!
//! The test binary runs itself as the child (`common::killed`).

mod common;

use common::killed::{self, CHILD_FRAMES};
use common::synthetic::{self, FRAMES_PER_S};
use cornerbot_runlog::{recover, LogReader, Problem};

const TEST_NAME: &str = "killed_writer_leaves_recoverable_chunks";

#[test]
fn killed_writer_leaves_recoverable_chunks() {
    if killed::run_as_child(|| synthetic::config(99)) {
        return;
    }
    let path = common::temp_path("killed.mcap");
    let fixed_path = common::temp_path("killed.recovered.mcap");
    let seen = killed::record_and_kill(TEST_NAME, &path);

    // The killed file is not a complete log…
    let err = LogReader::open(&path).unwrap_err();
    assert!(err.offset().is_some(), "{err}");
    let partial = LogReader::open_partial(&path).unwrap();
    let readable = partial.log.frames().count() as u64;
    assert!(readable >= seen);
    assert!(
        readable < CHILD_FRAMES,
        "the child was killed before it finished"
    );

    // …and recovery keeps every complete chunk.
    let report = recover(&path, &fixed_path).unwrap();
    let fixed = LogReader::open(&fixed_path).unwrap();
    assert_eq!(report.messages_recovered, partial.log.message_count());
    assert_eq!(report.chunks_recovered, partial.log.chunk_count());
    assert_eq!(fixed.message_count(), report.messages_recovered);
    // Killed between records (the usual case: chunks are written whole) or inside one.
    let damage = report.damage.clone().expect("a killed file is damaged");
    assert!(
        matches!(
            damage.problem,
            Problem::Unfinished | Problem::Truncated { .. }
        ),
        "{damage}"
    );
    assert_eq!(damage.offset + report.bytes_lost, report.input_bytes);

    // Chunks end on whole seconds, so exactly whole seconds of frames survive, and they are the
    // run's first frames, in order.
    let frames: Vec<_> = fixed.frames().map(|f| f.unwrap()).collect();
    assert_eq!(frames.len() as u64, readable);
    assert_eq!(
        frames.len() as u64 % FRAMES_PER_S,
        0,
        "{} frames",
        frames.len()
    );
    let (_, expected) = synthetic::run_bytes(99, frames.len() as u64);
    for (got, (t, want)) in frames.iter().zip(&expected.frames) {
        assert_eq!((got.log_time_ns, got.value), (*t, *want));
    }
    assert_eq!(report.last_log_time, fixed.end_time_ns());
    assert_eq!(
        fixed.run_metadata().unwrap(),
        synthetic::config(99).metadata
    );
    eprintln!(
        "killed after {} frames on disk: recovered {} messages in {} chunks, {} bytes lost",
        seen, report.messages_recovered, report.chunks_recovered, report.bytes_lost
    );
}
