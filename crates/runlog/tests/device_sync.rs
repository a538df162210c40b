//! `ChunkPolicy::sync` (on for board runs): each flush and the end of the log wait for the
//! storage device. Syncing must not change a byte of the log, must work for a log named
//! relative to the working folder (its folder is then `.`), and is ignored by a plain writer.
//! That the calls are made was checked by hand with `strace -e trace=fsync,fdatasync` on
//! `cornerbot board` (one `fdatasync` per flush, then `fsync` of the file and its folder).

mod common;

use std::io::Cursor;

use common::synthetic;
use cornerbot_runlog::{LogReader, Recorder, RecorderConfig};

fn config(sync: bool) -> RecorderConfig {
    let mut c = synthetic::config(5);
    c.chunk_policy.sync = sync;
    c
}

#[test]
fn a_synced_log_is_the_same_bytes_and_complete() {
    let plain = common::temp_path("plain.mcap");
    let synced = common::temp_path("synced.mcap");
    for (path, sync) in [(&plain, false), (&synced, true)] {
        let mut rec = Recorder::create(path, config(sync)).unwrap();
        synthetic::record(&mut rec, 5, 5 * synthetic::FRAMES_PER_S, |_| {}).unwrap();
        rec.finish().unwrap();
    }
    let (a, b) = (
        std::fs::read(&plain).unwrap(),
        std::fs::read(&synced).unwrap(),
    );
    assert_eq!(a, b);
    let log = LogReader::open(&synced).unwrap();
    assert_eq!(log.frames().count() as u64, 5 * synthetic::FRAMES_PER_S);
    // A plain writer has no file to sync: the setting changes nothing there either.
    let mut rec = Recorder::new(Cursor::new(Vec::new()), config(true)).unwrap();
    synthetic::record(&mut rec, 5, 5 * synthetic::FRAMES_PER_S, |_| {}).unwrap();
    assert_eq!(rec.finish().unwrap().into_inner(), a);
    std::fs::remove_file(plain).unwrap();
    std::fs::remove_file(synced).unwrap();
}

#[test]
fn a_synced_log_named_relative_to_the_working_folder() {
    // The only test in this file that uses a relative path, so changing the working folder
    // does not disturb the other.
    let dir = common::temp_path("device_sync_cwd");
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_current_dir(&dir).unwrap();
    let mut rec = Recorder::create("here.mcap", config(true)).unwrap();
    synthetic::record(&mut rec, 5, synthetic::FRAMES_PER_S, |_| {}).unwrap();
    rec.finish().unwrap();
    assert!(LogReader::open(dir.join("here.mcap")).is_ok());
    std::env::set_current_dir(env!("CARGO_MANIFEST_DIR")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
