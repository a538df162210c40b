//! A run stopped before its limits (Ctrl-C on `cornerbot run`) says so in its corner matching
//! (`stopped` in `cornerbot.corner_truth`), and a re-evaluation of its log that decides nothing
//! is reported as cut short by the stop (`recording_stopped`), not as undecided at a limit — so
//! a β table over logs does not count such runs against the β.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;

use testbed::behaviors::Step;
use testbed::corner_truth::CornerTruth;
use testbed::hal::{CornerEvent, Pose2, SensorFrame, Truth};
use testbed::mapper::{Mapper, MapperEvent};
use testbed::physics_run::{run_physics_observed, EndReason, PhysicsRunParams};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::replay::reevaluate;
use testbed::robot_run::{MapperStart, ObserverError, RunObserver};
use testbed::scenario::Scenario;

/// Records, and stops the run after `limit` frames (as Ctrl-C would).
struct StopAfter {
    rec: RunRecorder,
    frames: u64,
    limit: u64,
}

impl RunObserver for StopAfter {
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &SensorFrame,
        step: &Step,
        odometry: &Pose2,
        truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        self.frames += 1;
        self.rec.frame(t_ns, frame, step, odometry, truth)
    }

    fn corner(&mut self, t_ns: u64, event: &CornerEvent) -> Result<(), ObserverError> {
        self.rec.corner(t_ns, event)
    }

    fn mapper_started(&mut self, t_ns: u64, start: &MapperStart) -> Result<(), ObserverError> {
        self.rec.mapper_started(t_ns, start)
    }

    fn mapper(
        &mut self,
        t_ns: u64,
        mapper: &Mapper,
        events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        self.rec.mapper(t_ns, mapper, events)
    }

    fn should_stop(&mut self) -> bool {
        self.frames >= self.limit
    }
}

struct Remove(PathBuf);

impl Drop for Remove {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn a_stopped_runs_undecided_reevaluation_is_cut_short() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/w2-l-room.ron");
    let s = Scenario::load(&file).unwrap();
    let p = PhysicsRunParams::default();
    let log = Remove(
        std::env::temp_dir().join(format!("cornerbot-stopped-run-{}.mcap", std::process::id())),
    );
    let setup = RecordSetup::for_scenario_file(&file, &s, &p, vec!["test".into()]).unwrap();
    let mut obs = StopAfter {
        rec: RunRecorder::create(&log.0, setup).unwrap(),
        frames: 0,
        // About 200 s of 474: a few corners, no acceptance yet.
        limit: 10_000,
    };
    let r = run_physics_observed(&s, &p, &mut obs).unwrap();
    assert_eq!(r.end, EndReason::Stopped);
    assert!(
        r.accepted.is_none() && r.corners.len() > 3,
        "{:?}",
        r.accepted
    );
    let truth = CornerTruth {
        stopped: true,
        ..CornerTruth::of(&r.corners, r.corners_per_lap as usize)
    };
    let record = truth.to_record();
    assert_eq!(record["stopped"], "true");
    assert_eq!(CornerTruth::from_record(&record).unwrap(), truth);
    obs.rec.record_corner_truth(&truth).unwrap();
    obs.rec.finish().unwrap();

    let report = reevaluate(&log.0, &["beta=0.999".into()]).unwrap();
    assert!(report.recording_stopped, "{report}");
    assert!(
        report
            .to_string()
            .contains("the run was stopped (Ctrl-C, SIGTERM) before any of its limits"),
        "{report}"
    );
    // A β low enough to decide within the log: no note.
    let report = reevaluate(&log.0, &["beta=0.5".into()]).unwrap();
    if report.reevaluated.accepted_vertex.is_some() {
        assert!(!report.recording_stopped, "{report}");
    }
    // A run that ends by its rules writes no `stopped` entry (its log is as before).
    let plain = CornerTruth::of(&r.corners, r.corners_per_lap as usize).to_record();
    assert!(!plain.contains_key("stopped"));
    let mut bad = plain.clone();
    bad.insert("stopped".into(), "maybe".into());
    assert!(CornerTruth::from_record(&bad)
        .unwrap_err()
        .contains("`stopped`"));
}
