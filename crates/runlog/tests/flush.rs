//! Chunking and flushing: chunks per second of log time, whole seconds on disk while the
//! recorder is still running, and a finished file after Drop.

mod common;

use std::time::{Duration, Instant};

use common::synthetic::{self, run_bytes, FRAMES_PER_S};
use cornerbot_runlog::{LogReader, Problem, ReadError, Recorder};

#[test]
fn a_chunk_per_second_of_log_time() {
    // 10 s of log time: one chunk of definitions, then per second one chunk of project channels
    // and one of views.
    let (bytes, _) = run_bytes(4, 10 * FRAMES_PER_S);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    assert_eq!(log.chunk_count(), 1 + 2 * 10);
}

#[test]
fn whole_seconds_reach_the_file_while_recording() {
    let path = common::temp_path("unfinished.mcap");
    let mut rec = Recorder::create(&path, synthetic::config(8)).unwrap();
    // 3.5 s of frames: seconds 0, 1 and 2 must be on disk, the running half second not.
    let frames = 3 * FRAMES_PER_S + FRAMES_PER_S / 2;
    synthetic::record(&mut rec, 8, frames, |_| {}).unwrap();

    // The writer thread gets each second at its end and writes it soon after: wait for it (the
    // lag is the queue), and never see the running half second.
    let deadline = Instant::now() + Duration::from_secs(30);
    let partial = loop {
        // Until the writer thread has written the header, the file is not MCAP yet.
        let partial = LogReader::open_partial(&path).ok();
        let n = partial
            .as_ref()
            .map_or(0, |p| p.log.frames().count() as u64);
        assert!(n <= 3 * FRAMES_PER_S, "{n} frames on disk");
        if let Some(partial) = partial.filter(|_| n == 3 * FRAMES_PER_S) {
            break partial;
        }
        assert!(
            Instant::now() < deadline,
            "only {n} frames on disk after 30 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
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
