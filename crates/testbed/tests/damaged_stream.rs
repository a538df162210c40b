//! `replay` of a damaged log, read as it is replayed (module `streamed` of `testbed::replay`):
//! the report must be exactly the in-memory path's (`replay_log_in_memory`, what `replay` did
//! before) — the same error at the same byte offset, the same partial result — on logs cut
//! mid-chunk, flipped in a chunk or in the summary, with garbage appended, also when the replay
//! differs; and it must never hold the log in memory (before, a 550 MB truncated log took
//! 791 MB).

#[path = "../../runlog/tests/common/counting_alloc.rs"]
mod counting_alloc;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use cornerbot_testbed as testbed;

use testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::replay::{replay_log, replay_log_in_memory, ReplayLogError, ReplayOptions};
use testbed::runlog::LogReader;
use testbed::scenario::Scenario;

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

/// The tests run one at a time: the memory test counts every thread's allocations.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Removes the test's files, whatever happens.
struct Files(Vec<PathBuf>);

impl Drop for Files {
    fn drop(&mut self) {
        for p in &self.0 {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A recorded run of the w1 room for `max_time_s` simulated seconds that never closes its loop
/// (so it runs to its time limit), as the bytes of its log.
fn recorded(files: &mut Files, max_time_s: f64) -> Vec<u8> {
    let origin = "scenarios/physics/w1-room.ron";
    let text = std::fs::read_to_string(root().join(origin)).unwrap();
    let text = text.replacen(
        "limits: (max_time_s: 1000.0, max_laps: 10),",
        &format!("limits: (max_time_s: {max_time_s:?}),\n    mapper: (alpha: 0.0000001),"),
        1,
    );
    let s = Scenario::from_ron_str(&text, origin, &root().join("scenarios/physics")).unwrap();
    let p = PhysicsRunParams::default();
    let log = path(files, "recorded");
    let scenario = root().join(origin);
    let setup = RecordSetup::for_scenario_file(&scenario, &s, &p, vec!["test".into()]).unwrap();
    let mut rec = RunRecorder::create(&log, setup).unwrap();
    run_physics_observed(&s, &p, &mut rec).unwrap();
    rec.finish().unwrap();
    std::fs::read(&log).unwrap()
}

fn path(files: &mut Files, name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!(
        "cornerbot-damaged-stream-{}-{name}.mcap",
        std::process::id()
    ));
    files.0.push(p.clone());
    p
}

/// A replay's outcome, comparable: the report, or the error's text, byte offset and partial
/// result (what `replay` and `replay --json` print).
fn outcome(r: Result<testbed::replay::ReplayReport, ReplayLogError>) -> String {
    match r {
        Ok(report) => format!("ok {}\n{}", report, serde_json::to_string(&report).unwrap()),
        Err(e) => {
            let partial = match &e {
                ReplayLogError::Damaged { partial, .. } => serde_json::to_string(partial).unwrap(),
                _ => String::new(),
            };
            format!("err {e}\noffset {:?}\n{partial}", e.offset())
        }
    }
}

/// The byte offset of the first `pattern` from `from` on.
fn find(bytes: &[u8], pattern: &[u8], from: usize) -> usize {
    from + bytes[from..]
        .windows(pattern.len())
        .position(|w| w == pattern)
        .unwrap()
}

#[test]
fn damaged_logs_replay_as_the_in_memory_path_replays_them() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut files = Files(Vec::new());
    let good = recorded(&mut files, 240.0);
    let n = good.len();
    let mut variants: Vec<(String, Vec<u8>)> = Vec::new();
    for pct in [1, 30, 77, 99] {
        variants.push((format!("cut{pct}"), good[..n * pct / 100].to_vec()));
    }
    // A frame's payload (in a project chunk) and a view's (in a chunk replay does not read).
    for (name, pattern) in [
        ("frame-flip", &b"\"board_time_us\":"[..]),
        ("view-flip", &b"\"frame_id\":\""[..]),
    ] {
        let mut bad = good.clone();
        let at = find(&good, pattern, n / 2) + pattern.len() + 1;
        bad[at] ^= 0x01;
        variants.push((name.into(), bad));
    }
    for (name, back) in [("footer-flip", 20), ("summary-flip", 300)] {
        let mut bad = good.clone();
        bad[n - back] ^= 0x10;
        variants.push((name.into(), bad));
    }
    let mut garbage = good.clone();
    garbage.extend_from_slice(&[0x5a; 1000]);
    variants.push(("garbage".into(), garbage));
    variants.push(("good".into(), good.clone()));

    let reader = LogReader::from_bytes("mem.mcap", good).unwrap();
    let mut behavior = testbed::replay::ReplaySetup::from_log(&reader)
        .unwrap()
        .behavior;
    behavior.speed *= 1.01;
    let differs = ReplayOptions {
        behavior: Some(behavior),
        ..ReplayOptions::default()
    };
    let mut damaged = 0;
    for (name, bytes) in &variants {
        let log = path(&mut files, name);
        std::fs::write(&log, bytes).unwrap();
        for options in [ReplayOptions::default(), differs.clone()] {
            let want = outcome(replay_log_in_memory(&log, &options));
            let got = outcome(replay_log(&log, &options));
            assert_eq!(got, want, "{name} {options:?}");
            damaged += usize::from(want.starts_with("err"));
        }
    }
    assert!(damaged >= 16, "{damaged} damaged outcomes");
}

#[test]
fn a_truncated_log_is_replayed_without_holding_it() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut files = Files(Vec::new());
    let good = recorded(&mut files, 1200.0);
    let n = good.len();
    let log = path(&mut files, "cut");
    std::fs::write(&log, &good[..n - n / 50]).unwrap();
    drop(good);
    let before = counting_alloc::NOW.load(Ordering::Relaxed);
    counting_alloc::PEAK.store(before, Ordering::Relaxed);
    let got = replay_log(&log, &ReplayOptions::default());
    let peak = counting_alloc::PEAK.load(Ordering::Relaxed) - before;
    let Err(ReplayLogError::Damaged { partial, .. }) = &got else {
        panic!("{}", outcome(got));
    };
    let text = serde_json::to_string(partial).unwrap();
    assert!(text.contains("\"divergence\":null"), "{text}");
    assert!(n > 40_000_000, "{n} bytes");
    // Before: the frames and commands of the whole run, about a third of the file.
    assert!(
        peak < n / 20,
        "{peak} bytes held at once for a {n}-byte log"
    );
}
