//! Faults of the hardware path found in QA: a board clock that jumps back, a second virtual board
//! taking a live board's link, ports that are not serial ports, a robot description that does
//! not describe the board, and handshakes that fail although the board is talking.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use cornerbot_firmware_bridge::codec::{encode_frame, Deframer};
use cornerbot_firmware_bridge::message::{
    Capabilities, Hello, HelloReason, Message, SensorMsg, PROTOCOL_VERSION,
};
use cornerbot_firmware_bridge::transport::MemoryHub;
use cornerbot_firmware_bridge::{BoardConfig, BoardRobot, Connector, SerialConnector, Transport};
use hal::{Robot, SensorFrame};

/// A hand-made board on `hub`: answers the first Connect with a hello, then sends one sensor frame
/// per entry of `times_us` (board time, µs), every 2 ms, and then keeps the link open until `stop`.
fn scripted_board(
    hub: &MemoryHub,
    times_us: Vec<u64>,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    let mut link = hub.plug();
    std::thread::spawn(move || {
        let mut rx = Deframer::new();
        let mut buf = [0u8; 256];
        let mut connected = false;
        while !connected && !stop.load(Ordering::SeqCst) {
            let Ok(n) = link.read(&mut buf, Duration::from_millis(5)) else {
                return;
            };
            rx.push_all(&buf[..n], |r| {
                connected |= matches!(r, Ok(Message::Connect { .. }));
            });
        }
        let mut out = Vec::new();
        encode_frame(
            &Message::Hello(Hello {
                version: PROTOCOL_VERSION,
                reason: HelloReason::Accepted,
                caps: Capabilities::REFERENCE,
                boot_count: 1,
                reset_cause: 1,
            }),
            &mut out,
        );
        for (seq, t) in times_us.into_iter().enumerate() {
            encode_frame(
                &Message::Sensor(SensorMsg {
                    frame: SensorFrame {
                        seq: seq as u32,
                        board_time_us: t,
                        ranges: [300; 5],
                        encoders: [seq as i32, seq as i32],
                    },
                    applied_cmd_seq: 0,
                    flags: 0,
                }),
                &mut out,
            );
            if link.write_all(&out).is_err() {
                return;
            }
            out.clear();
            std::thread::sleep(Duration::from_millis(2));
        }
        while !stop.load(Ordering::SeqCst) {
            if link.read(&mut buf, Duration::from_millis(5)).is_err() {
                return;
            }
        }
    })
}

#[test]
fn board_time_that_jumps_back_is_rebased_so_frames_stay_in_order() {
    let hub = MemoryHub::new();
    let stop = Arc::new(AtomicBool::new(false));
    // 0, 20, 40 ms, then the clock falls back to 10 ms and runs on from there.
    let times = vec![0, 20_000, 40_000, 10_000, 30_000, 50_000];
    let board = scripted_board(&hub, times, Arc::clone(&stop));
    let mut robot = BoardRobot::open(hub.clone(), BoardConfig::default()).unwrap();
    let got: Vec<u64> = (0..6)
        .map(|_| robot.next_frame().unwrap().board_time_us)
        .collect();
    stop.store(true, Ordering::SeqCst);
    board.join().unwrap();
    // The `hal::Robot` contract: increasing board time. After the jump the frames come one
    // period after the last good one and keep their spacing.
    assert_eq!(got, [0, 20_000, 40_000, 60_000, 80_000, 100_000]);
    assert_eq!(robot.stats().time_regressions, 1);
    assert_eq!(robot.stats().board_resets, 0);
}

#[cfg(unix)]
#[test]
fn a_second_virtual_board_does_not_take_a_live_boards_link() {
    use cornerbot_firmware_bridge::PseudoTerminal;
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qa_faults");
    std::fs::create_dir_all(&dir).unwrap();
    let link = dir.join("board.link");
    let _ = std::fs::remove_file(&link);
    let first = PseudoTerminal::open_with_link(&link).unwrap();
    let err = PseudoTerminal::open_with_link(&link)
        .unwrap_err()
        .to_string();
    assert!(err.contains(&link.display().to_string()), "{err}");
    assert!(err.contains(first.path()), "{err}");
    assert!(err.contains("still open"), "{err}");
    assert_eq!(
        std::fs::read_link(&link).unwrap().to_str(),
        Some(first.path())
    );
    // Once the first board is gone its link is stale and may be re-pointed.
    drop(first);
    let second = PseudoTerminal::open_with_link(&link).unwrap();
    assert_eq!(
        std::fs::read_link(&link).unwrap().to_str(),
        Some(second.path())
    );
}

#[test]
fn a_port_that_is_a_file_or_a_directory_is_named_as_such() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("qa_faults");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("not-a-port");
    std::fs::write(&file, b"x").unwrap();
    for (path, what) in [(&file, "a regular file"), (&dir, "a directory")] {
        let err = SerialConnector::new(path.to_str().unwrap(), 115_200)
            .connect()
            .unwrap_err()
            .to_string();
        assert!(err.contains(path.to_str().unwrap()), "{err}");
        assert!(err.contains(what), "{err}");
        assert!(err.contains("not a serial port"), "{err}");
    }
}

#[test]
fn a_robot_description_that_does_not_match_the_board_is_refused() {
    let hub = MemoryHub::new();
    let stop = Arc::new(AtomicBool::new(false));
    let board = scripted_board(&hub, vec![0, 20_000], Arc::clone(&stop));
    let robot = BoardRobot::open(hub.clone(), BoardConfig::default()).unwrap();
    // The paper's robot is the reference board's.
    let paper = hal::RobotSpec::paper();
    robot.check_spec(&paper).unwrap();

    let mut other = paper.clone();
    other.wheels.counts_per_rev = 512;
    let err = robot.check_spec(&other).unwrap_err().to_string();
    assert!(
        err.contains("256 encoder counts") && err.contains("says 512"),
        "{err}"
    );
    let mut other = paper;
    other.adc.reference_voltage = 3.3;
    let err = robot.check_spec(&other).unwrap_err().to_string();
    assert!(err.contains("5 V") && err.contains("3.3 V"), "{err}");
    stop.store(true, Ordering::SeqCst);
    drop(robot);
    board.join().unwrap();
}

/// A board on `hub` that sends a beacon every 20 ms and, with `refuse`, answers each Connect with
/// a hello that opens no session; it never accepts. Runs until `stop`.
fn unwilling_board(
    hub: &MemoryHub,
    refuse: bool,
    stop: Arc<AtomicBool>,
) -> std::thread::JoinHandle<()> {
    let mut link = hub.plug();
    std::thread::spawn(move || {
        let hello = |reason| {
            let mut out = Vec::new();
            encode_frame(
                &Message::Hello(Hello {
                    version: PROTOCOL_VERSION,
                    reason,
                    caps: Capabilities::REFERENCE,
                    boot_count: 1,
                    reset_cause: 1,
                }),
                &mut out,
            );
            out
        };
        let mut rx = Deframer::new();
        let mut buf = [0u8; 256];
        while !stop.load(Ordering::SeqCst) {
            let Ok(n) = link.read(&mut buf, Duration::from_millis(20)) else {
                return;
            };
            let mut connects = 0;
            rx.push_all(&buf[..n], |r| {
                connects += usize::from(matches!(r, Ok(Message::Connect { .. })));
            });
            let mut out = hello(HelloReason::Beacon);
            if refuse && connects > 0 {
                out.extend(hello(HelloReason::VersionRejected));
            }
            if link.write_all(&out).is_err() {
                return;
            }
        }
    })
}

#[test]
fn a_failed_handshake_says_what_the_board_did_say() {
    for (refuse, expected) in [
        (true, "reason VersionRejected"),
        (false, "beacons arrive, but it never answered Connect"),
    ] {
        let hub = MemoryHub::new();
        let stop = Arc::new(AtomicBool::new(false));
        let board = unwilling_board(&hub, refuse, Arc::clone(&stop));
        let err = BoardRobot::open(
            hub.clone(),
            BoardConfig {
                handshake_timeout_ms: 300,
                ..BoardConfig::default()
            },
        )
        .err()
        .expect("no session opens")
        .to_string();
        stop.store(true, Ordering::SeqCst);
        board.join().unwrap();
        assert!(err.contains("no hello from the board"), "{err}");
        assert!(err.contains(expected), "{err}");
    }
}
