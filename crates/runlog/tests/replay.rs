//! A log replayed through `hal::Robot` yields the recorded frames, then EndOfStream, and the
//! commands given can be compared bit for bit with the recorded ones.

mod common;

use common::synthetic::run_bytes;
use cornerbot_runlog::{LogReader, ReplayRobot};
use hal::{Error as _, ErrorKind, MotorCommand, Robot};

#[test]
fn replay_yields_recorded_frames_then_end_of_stream() {
    let (bytes, w) = run_bytes(21, 250);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let mut robot = ReplayRobot::from_log(&log).unwrap();
    assert_eq!(robot.frames_remaining(), 250);
    for (t, want) in &w.frames {
        let got = robot.next_frame().unwrap();
        assert_eq!(got, *want);
        assert_eq!(robot.current_log_time_ns(), Some(*t));
    }
    let end = robot.next_frame().unwrap_err();
    assert_eq!(end.kind(), ErrorKind::EndOfStream);
    assert_eq!(
        robot.next_frame().unwrap_err().kind(),
        ErrorKind::EndOfStream
    );
}

#[test]
fn replaying_the_recorded_commands_shows_no_divergence() {
    let (bytes, w) = run_bytes(22, 120);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let mut robot = ReplayRobot::from_log(&log).unwrap();
    // The "software" here replays the recorded decisions: one command per frame.
    let mut i = 0;
    while robot.next_frame().is_ok() {
        robot.apply(&w.commands[i].1).unwrap();
        i += 1;
    }
    assert_eq!(robot.applied().len(), 120);
    assert_eq!(robot.first_divergence(), None);

    // A different command, even by one ulp, is found.
    let mut robot = ReplayRobot::from_log(&log).unwrap();
    for (k, (_, c)) in w.commands.iter().enumerate() {
        robot.next_frame().unwrap();
        let mut c = *c;
        if k == 57 {
            c.wheels[1] = f32::from_bits(c.wheels[1].to_bits() ^ 1);
        }
        robot.apply(&c).unwrap();
    }
    let d = robot.first_divergence().unwrap();
    assert_eq!(d.index, 57);
    assert_eq!(d.recorded, Some(w.commands[57].1));

    // Stopping early is a divergence too (a missing command).
    let mut robot = ReplayRobot::from_log(&log).unwrap();
    robot.next_frame().unwrap();
    robot.apply(&w.commands[0].1).unwrap();
    let d = robot.first_divergence().unwrap();
    assert_eq!((d.index, d.applied), (1, None::<MotorCommand>));
}
