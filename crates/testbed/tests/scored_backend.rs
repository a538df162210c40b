//! A back end of one's own that knows its ground truth (`examples/scripted_robot.rs` implements
//! `hal::GroundTruth`) is scored against its world by `scored_run::run_scored`, as the physics
//! runs are: corner precision and recall, odometry error per edge, the loop outcome; its truth
//! reaches the observer every frame, and it does not change the run.

#[path = "../examples/scripted_robot.rs"]
#[allow(dead_code)] // the example's `main`
mod scripted_robot;

use cornerbot_testbed::behaviors::Step;
use cornerbot_testbed::hal::{GroundTruth, Pose2, RobotSpec, SensorFrame, Truth};
use cornerbot_testbed::robot_run::{NoObserver, ObserverError, RunEnd, RunError, RunObserver};
use cornerbot_testbed::scored_run::{run_scored, ScoredRunParams, ScoredWorld};
use cornerbot_testbed::Outcome;
use scripted_robot::{room_world, run, score, ScriptedRobot, ROOM, START};

#[test]
fn the_scripted_robot_is_scored_against_its_room() {
    let scored = score(300.0).unwrap();
    let d = scored.detection;
    assert!(d.detected >= 5, "{d:?}");
    assert_eq!(
        (d.correct, d.missed, d.spurious),
        (d.detected, 0, 0),
        "{d:?}"
    );
    assert_eq!((d.precision, d.recall), (1.0, 1.0));
    // It leaves corner 0, so v_0 is true corner 1, and v_4 = v_0 is accepted there.
    assert_eq!(scored.start_corner, Some(1));
    assert_eq!(scored.outcome, Outcome::Correct);
    let accepted = scored.accepted.expect("the loop closes");
    assert_eq!((accepted.vertex, accepted.true_corner), (4, Some(1)));
    assert_eq!(scored.end, RunEnd::Closed);
    assert_eq!(scored.corners_per_lap, 4);
    // No slip: the encoders measure the true travel; the turns are the room's right angles.
    let e = scored.edges;
    assert_eq!(e.edges, d.detected, "{e:?}");
    assert!(e.rms_relative < 0.005 && e.max_abs_m < 0.01, "{e:?}");
    assert!(e.turns >= 4 && e.turn_rms_deg < 1.0, "{e:?}");
    // r* from the room: half the distance to the nearest other interior corner.
    let r_star = scored.mapper.as_ref().map(|m| m.params.r_star);
    assert_eq!(r_star, Some(0.5 * ROOM[1]));
    // No collisions in the script.
    assert_eq!((scored.wall_contacts, scored.contact_time_s), (0, 0.0));
    // The trajectory starts at the true start pose, odometry expressed from it.
    let first = scored.trajectory.first().expect("a trajectory");
    assert_eq!((first.t, first.truth, first.odometry), (0.0, START, START));
}

#[test]
fn scoring_does_not_change_the_run() {
    let (plain, _) = run(300.0).unwrap();
    let scored = score(300.0).unwrap();
    let events: Vec<_> = plain.corners.iter().map(|c| c.event).collect();
    let scored_events: Vec<_> = scored.corners.iter().map(|c| c.event).collect();
    assert_eq!(events, scored_events);
    assert_eq!(plain.frames, scored.frames);
}

/// Checks that every frame comes with the truth at its time.
struct TruthWatcher {
    frames: u64,
    last: Option<Truth>,
}

impl RunObserver for TruthWatcher {
    fn frame(
        &mut self,
        _t_ns: u64,
        frame: &SensorFrame,
        _step: &Step,
        _odometry: &Pose2,
        truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        let truth = truth.ok_or("a frame without its truth")?;
        if (truth.time_s - frame.board_time_us as f64 * 1e-6).abs() > 1e-9 {
            return Err(format!(
                "truth at {} s for frame at {} µs",
                truth.time_s, frame.board_time_us
            )
            .into());
        }
        if let Some(last) = self.last {
            if truth.path_length < last.path_length {
                return Err("path length went down".into());
            }
        }
        self.frames += 1;
        self.last = Some(*truth);
        Ok(())
    }
}

#[test]
fn the_observer_gets_the_truth_of_every_frame() {
    let spec = RobotSpec::paper();
    let world = ScoredWorld {
        circuit: room_world().unwrap().default_circuit().unwrap(),
        start: START,
        leaves_corner_0: true,
    };
    let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, 40.0);
    let params = ScoredRunParams {
        trajectory_hz: 0.0,
        ..ScoredRunParams::default()
    };
    let mut watcher = TruthWatcher {
        frames: 0,
        last: None,
    };
    let scored = run_scored(&mut robot, &spec, &world, &params, &mut watcher).unwrap();
    assert_eq!(scored.end, RunEnd::EndOfStream);
    assert_eq!(watcher.frames, scored.frames);
    assert!(scored.trajectory.is_empty());
    // The totals are the truth at the end, which is the last frame's.
    let end = robot.truth();
    assert_eq!(watcher.last, Some(end));
    assert_eq!(
        (scored.time_s, scored.distance_m),
        (end.time_s, end.path_length)
    );
}

#[test]
fn a_bad_scoring_setting_is_refused_by_name() {
    let spec = RobotSpec::paper();
    let world = ScoredWorld {
        circuit: room_world().unwrap().default_circuit().unwrap(),
        start: START,
        leaves_corner_0: true,
    };
    for (params, field) in [
        (
            ScoredRunParams {
                match_tolerance: 0.0,
                ..ScoredRunParams::default()
            },
            "match_tolerance",
        ),
        (
            ScoredRunParams {
                trajectory_hz: f64::NAN,
                ..ScoredRunParams::default()
            },
            "trajectory_hz",
        ),
        (
            ScoredRunParams {
                max_time_s: Some(-1.0),
                ..ScoredRunParams::default()
            },
            "max_time_s",
        ),
    ] {
        let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, 10.0);
        match run_scored(&mut robot, &spec, &world, &params, &mut NoObserver) {
            Err(RunError::Params { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}
