//! The corner matching a simulated run leaves in its log (`cornerbot.corner_truth`): a
//! re-evaluation scores with it, a log without it gives no score (rather than a guess), and a
//! record that does not read is an error at its offset.

use std::path::{Path, PathBuf};

use cornerbot_testbed::corner_truth::CornerTruth;
use cornerbot_testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use cornerbot_testbed::record::{RecordSetup, RunRecorder};
use cornerbot_testbed::replay::{reevaluate, replay_log, ReplayLogError, ReplayOptions};
use cornerbot_testbed::scenario::Scenario;
use cornerbot_testbed::Outcome;

/// Record the L-room (to closure) to `name`, adding `truth` (given the run's own
/// matching) before the log is finished.
fn record(name: &str, truth: impl Fn(CornerTruth) -> Option<CornerTruth>) -> PathBuf {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/w2-l-room.ron");
    let s = Scenario::load(&path).unwrap();
    let p = PhysicsRunParams {
        max_laps: Some(5),
        ..PhysicsRunParams::default()
    };
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("corner-truth-{name}.mcap"));
    let setup = RecordSetup::for_scenario_file(&path, &s, &p, vec!["test".into()]).unwrap();
    let mut rec = RunRecorder::create(&out, setup).unwrap();
    let r = run_physics_observed(&s, &p, &mut rec).unwrap();
    assert_eq!(r.outcome, Outcome::Correct);
    if let Some(t) = truth(CornerTruth::of(&r.corners, r.corners_per_lap as usize)) {
        rec.record_corner_truth(&t).unwrap();
    }
    rec.finish().unwrap();
    out
}

#[test]
fn the_record_scores_a_reevaluation_and_leaves_the_replay_as_it_was() {
    let log = record("kept", Some);
    let r = reevaluate(&log, &[]).unwrap();
    assert_eq!(r.recorded_outcome, Some(Outcome::Correct));
    assert_eq!(r.reevaluated_outcome, Some(Outcome::Correct));
    // A record written after the messages changes nothing for the replay.
    let replay = replay_log(&log, &ReplayOptions::default()).unwrap();
    assert!(replay.matches(), "{replay}");
    assert_eq!(replay.commands.replayed, replay.commands.recorded);
    std::fs::remove_file(&log).unwrap();
}

#[test]
fn without_the_record_there_is_no_score() {
    let log = record("none", |_| None);
    let r = reevaluate(&log, &["beta=0.5".into()]).unwrap();
    assert_eq!(r.recorded_outcome, None);
    assert_eq!(r.reevaluated_outcome, None);
    assert!(!r.to_string().contains("scored against"), "{r}");
    std::fs::remove_file(&log).unwrap();
}

#[test]
fn a_record_that_does_not_read_is_an_error_at_its_offset() {
    let log = record("bad", |mut t| {
        t.true_corners[3] = Some(t.corners_per_lap + 5);
        Some(t)
    });
    let e = reevaluate(&log, &[]).unwrap_err();
    let ReplayLogError::Setup { offset, reason, .. } = &e else {
        panic!("{e}")
    };
    assert!(offset.is_some(), "{e}");
    assert!(reason.contains("cornerbot.corner_truth"), "{e}");
    assert!(reason.contains("is not one of the circuit's"), "{e}");
    std::fs::remove_file(&log).unwrap();
}
