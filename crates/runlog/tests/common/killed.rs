//! A recorder killed with SIGKILL mid-run, for the killed-writer tests: the test binary runs one
//! of its own tests again as the child, which records a slow synthetic run (2 ms of wall time per
//! 20 ms frame) into the path it is given until it is killed.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cornerbot_runlog::{LogReader, Recorder, RecorderConfig};

use super::synthetic::{self, FRAMES_PER_S};

/// The variable that makes a test the child, and names the file it records into.
pub const CHILD_ENV: &str = "CORNERBOT_RUNLOG_TEST_CHILD_OUT";
/// The child stops by itself after this many frames (~2 minutes), should the parent not kill it.
pub const CHILD_FRAMES: u64 = 60_000;

/// In the child (`CHILD_ENV` set): record with `config` (seed 99) until killed, and return
/// true. In the parent: false.
pub fn run_as_child(config: impl FnOnce() -> RecorderConfig) -> bool {
    let Ok(path) = std::env::var(CHILD_ENV) else {
        return false;
    };
    let mut rec = Recorder::create(&path, config()).unwrap();
    synthetic::record(&mut rec, 99, CHILD_FRAMES, |_| {
        std::thread::sleep(Duration::from_millis(2))
    })
    .unwrap();
    rec.finish().unwrap();
    true
}

/// Run the test `test_name` of this binary as the child recording into `path`, wait until at
/// least 4 seconds of log time are readable on disk, then SIGKILL it. The frames readable then.
pub fn record_and_kill(test_name: &str, path: &Path) -> u64 {
    let mut proc = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", test_name, "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    let seen = loop {
        std::thread::sleep(Duration::from_millis(50));
        let frames = LogReader::open_partial(path)
            .map(|p| p.log.frames().count() as u64)
            .unwrap_or(0);
        if frames >= 4 * FRAMES_PER_S {
            break frames;
        }
        assert!(Instant::now() < deadline, "child wrote too little in 60 s");
        if let Some(status) = proc.try_wait().unwrap() {
            panic!("child exited early: {status}");
        }
    };
    proc.kill().unwrap(); // SIGKILL on Unix
    proc.wait().unwrap();
    seen
}
