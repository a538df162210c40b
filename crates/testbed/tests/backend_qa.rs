//! A back end written from the docs alone (`examples/scripted_robot.rs`: a kinematic robot in a
//! rectangular room) runs through `run_robot` with the default behaviours and mapper, finds the
//! room's four corners on its first lap and closes the loop.

#[path = "../examples/scripted_robot.rs"]
#[allow(dead_code)] // the example's `main`
mod scripted_robot;

use cornerbot_testbed::hal::{self, CornerKind, Robot, RobotSpec, FRAME_PERIOD_US};
use cornerbot_testbed::robot_run::RunEnd;
use scripted_robot::{run, ScriptedRobot, ROOM};

#[test]
fn scripted_robot_finds_the_four_corners_of_its_first_lap_and_closes_the_loop() {
    let (result, _) = run(300.0).unwrap();
    let follow = 0.20; // the default follow distance
    let lap = &result.corners[..4];
    assert!(result.corners.len() >= 5, "{:#?}", result.corners);
    for (i, c) in lap.iter().enumerate() {
        let e = &c.event;
        assert_eq!(e.kind, CornerKind::Interior, "corner {i}: {e:?}");
        assert!(
            (e.heading_change.to_degrees() - 90.0).abs() < 3.0,
            "corner {i}: {e:?}"
        );
        // Corner 0 ends the partial first edge; the others measure whole walls, the follow
        // distance in from each end.
        if i > 0 {
            let wall = ROOM[i % 2] - 2.0 * follow;
            assert!((e.path_length - wall).abs() < 0.05, "corner {i}: {e:?}");
        }
    }
    // v4 is v0 again: the mapper accepts it, and the run ends the two extra corners later.
    let accepted = result.accepted.expect("the loop closes");
    assert_eq!(accepted.vertex, 4, "{accepted:?}");
    assert_eq!(result.end, RunEnd::Closed);
    assert_eq!(result.hypotheses_made, 1);
}

#[test]
fn scripted_robot_keeps_the_frame_contract() {
    let spec = RobotSpec::paper();
    let mut robot = ScriptedRobot::new(spec.clone(), 1.6, 1.0, hal::Pose2::new(1.0, 0.5, 0.0), 1.0);
    let first = robot.next_frame().unwrap();
    assert_eq!(
        (first.seq, first.board_time_us, first.encoders),
        (0, 0, [0, 0])
    );
    // The front ranger (x = 0.09 on the robot) sees the east wall `1.6 − x − 0.09` m away.
    let front = |f: &hal::SensorFrame, x: f64| match spec.reading(2, f.ranges[2]) {
        hal::Reading::Valid(d) => assert!((d - (1.6 - x - 0.09)).abs() < 0.02, "{d} at x = {x}"),
        other => panic!("front ranger: {other:?}"),
    };
    front(&first, 1.0);
    let mut last = first;
    let mut frames = 1;
    let end = loop {
        // Commands every frame, as the loop does, so the watchdog never trips.
        robot
            .apply(&hal::MotorCommand {
                seq: frames,
                wheels: [0.5, 0.5],
            })
            .unwrap();
        match robot.next_frame() {
            Ok(f) => {
                assert_eq!(f.seq, last.seq + 1);
                assert_eq!(f.board_time_us, last.board_time_us + FRAME_PERIOD_US);
                assert!(f.encoders[0] >= last.encoders[0] && f.encoders[1] >= last.encoders[1]);
                last = f;
                frames += 1;
            }
            Err(e) => break e,
        }
    };
    assert_eq!(hal::Error::kind(&end), hal::ErrorKind::EndOfStream);
    assert_eq!(last.board_time_us, 1_000_000);
    // Forward, straight: both wheels counted the same travel, and the robot moved along +x.
    assert_eq!(last.encoders[0], last.encoders[1]);
    assert!(last.encoders[0] > 0);
    assert!((robot.pose().y - 0.5).abs() < 1e-9 && robot.pose().x > 1.05);
    front(&last, robot.pose().x);
}
