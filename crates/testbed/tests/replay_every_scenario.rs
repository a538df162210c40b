//! Replay equality for every bundled scenario (issue 5's test list): each physics and study
//! scenario is run at its own seed and limits with its log, and `replay_log` (its fast path)
//! and `replay_log_in_memory` (the thorough path, the reference) both reproduce it: every
//! frame, command, corner event and mapper event, with the same report.

use std::path::{Path, PathBuf};

use cornerbot_testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use cornerbot_testbed::record::{RecordSetup, RunRecorder};
use cornerbot_testbed::replay::{replay_log, replay_log_in_memory, ReplayOptions};
use cornerbot_testbed::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every scenario file under `scenarios/physics` and `scenarios/studies`.
fn bundled() -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![
        root().join("scenarios/physics"),
        root().join("scenarios/studies"),
    ];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "ron")
                && std::fs::read_to_string(&p).unwrap().contains("Scenario(")
            {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// Removes the test's logs, whatever happens.
struct Logs(PathBuf);

impl Drop for Logs {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn every_bundled_scenario_replays_exactly() {
    let files = bundled();
    assert!(files.len() >= 22, "{} scenarios: {files:?}", files.len());
    let dir = Logs(Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay_every_scenario"));
    let _ = std::fs::remove_dir_all(&dir.0);
    std::fs::create_dir_all(&dir.0).unwrap();
    let params = PhysicsRunParams::default();
    for (i, path) in files.iter().enumerate() {
        let shown = path
            .strip_prefix(root())
            .unwrap_or(path)
            .display()
            .to_string();
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        let log = dir.0.join(format!("{i:02}.mcap"));
        let setup = RecordSetup::for_scenario_file(path, &s, &params, vec!["test".into()]).unwrap();
        let mut rec = RunRecorder::create(&log, setup).unwrap();
        let run =
            run_physics_observed(&s, &params, &mut rec).unwrap_or_else(|e| panic!("{shown}: {e}"));
        rec.finish().unwrap();

        let fast = replay_log(&log, &ReplayOptions::default()).unwrap();
        assert!(fast.matches(), "{shown}: {fast}");
        assert_eq!(fast.frames_replayed, run.frames, "{shown}");
        assert_eq!(fast.frames_recorded as u64, run.frames, "{shown}");
        assert_eq!(fast.commands.recorded, run.frames as usize, "{shown}");
        assert_eq!(fast.corners.recorded, run.corners.len(), "{shown}");
        assert!(fast.mapper_events.recorded > 0, "{shown}");
        let thorough = replay_log_in_memory(&log, &ReplayOptions::default()).unwrap();
        assert_eq!(fast, thorough, "{shown}");
        std::fs::remove_file(&log).unwrap();
    }
}
