//! Chunking and flushing: a chunk per second of log time, whole seconds on disk while the
//! recorder is still running, and a finished file after Drop.

mod common;

use common::synthetic::{self, run_bytes, FRAMES_PER_S};
use cornerbot_runlog::{LogReader, Problem, ReadError, Recorder};

#[test]
fn a_chunk_per_second_of_log_time() {
    // 10 s of log time: one chunk of definitions, then one chunk per second.
    let (bytes, _) = run_bytes(4, 10 * FRAMES_PER_S);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    assert_eq!(log.chunk_count(), 1 + 10);
}

#[test]
fn whole_seconds_reach_the_file_while_recording() {
    let path = common::temp_path("unfinished.mcap");
    let mut rec = Recorder::create(&path, synthetic::config(8)).unwrap();
    // 3.5 s of frames: seconds 0, 1 and 2 must be on disk, the running half second not.
    let frames = 3 * FRAMES_PER_S + FRAMES_PER_S / 2;
    synthetic::record(&mut rec, 8, frames, |_| {}).unwrap();

    let partial = LogReader::open_partial(&path).unwrap();
    let n = partial.log.frames().count() as u64;
    assert_eq!(n, 3 * FRAMES_PER_S);
    let Some(ReadError::Damaged { damage, .. }) = &partial.error else {
        panic!(
            "an unfinished file must read as damaged: {:?}",
            partial.error
        );
    };
    assert!(
        matches!(
            damage.problem,
            Problem::Unfinished | Problem::Truncated { .. }
        ),
        "{damage}"
    );
    assert_eq!(
        partial.log.run_metadata().unwrap(),
        synthetic::config(8).metadata
    );

    // Dropping without `finish` still finishes the file.
    drop(rec);
    let log = LogReader::open(&path).unwrap();
    assert_eq!(log.frames().count() as u64, frames);
}
