//! `BoardRobot` against the board state machine over the in-memory transport: handshake errors,
//! version mismatch, board restarts, and the frame/command path without a pseudo-terminal.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use cornerbot_firmware_bridge::board::{Board, BoardIdentity, BoardSample};
use cornerbot_firmware_bridge::codec::{encode_frame, Deframer};
use cornerbot_firmware_bridge::message::{Capabilities, Message};
use cornerbot_firmware_bridge::transport::{MemoryHub, MemoryTransport};
use cornerbot_firmware_bridge::{BoardConfig, BoardRobot, BridgeError, Transport};
use hal::{Error as _, ErrorKind, MotorCommand, Robot};

/// Run a board model on `link` until `stop`; encoders count up by 10 per frame.
fn spawn_board(
    mut link: MemoryTransport,
    boot_count: u16,
    stop: Arc<AtomicBool>,
) -> JoinHandle<[i16; 2]> {
    std::thread::spawn(move || {
        let mut board = Board::new(BoardIdentity {
            caps: Capabilities {
                frame_period_ms: 5,
                ..Capabilities::REFERENCE
            },
            boot_count,
            reset_cause: 1,
        });
        let start = Instant::now();
        let mut n = 0i32;
        let mut buf = [0u8; 256];
        while !stop.load(Ordering::Relaxed) {
            let now = start.elapsed().as_micros() as u64;
            match link.read(&mut buf, Duration::from_micros(500)) {
                Ok(k) => board.receive(now, &buf[..k]),
                Err(_) => break,
            }
            board.step(now, || {
                n += 10;
                BoardSample {
                    ranges: [100, 200, 300, 400, 500],
                    encoders: [n, -n],
                }
            });
            if link.write_all(&board.take_output()).is_err() {
                break;
            }
        }
        board.motors_permille()
    })
}

/// A scripted board on `link`: every message it receives goes to `reply`, whose bytes (if any)
/// are written back; it runs until `done` is set, the link closes, or 2 s pass.
fn fake_board(
    mut link: MemoryTransport,
    done: Arc<AtomicBool>,
    mut reply: impl FnMut(&Message) -> Option<Vec<u8>> + Send + 'static,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut d = Deframer::new();
        let mut buf = [0u8; 64];
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline && !done.load(Ordering::Relaxed) {
            let Ok(n) = link.read(&mut buf, Duration::from_millis(10)) else {
                return;
            };
            let mut out = Vec::new();
            d.push_all(&buf[..n], |r| {
                if let Some(bytes) = r.ok().as_ref().and_then(&mut reply) {
                    out.extend(bytes);
                }
            });
            if !out.is_empty() && link.write_all(&out).is_err() {
                return;
            }
        }
    })
}

#[test]
fn frames_flow_and_commands_reach_the_board() {
    let hub = MemoryHub::new();
    let stop = Arc::new(AtomicBool::new(false));
    let board = spawn_board(hub.plug(), 1, stop.clone());
    let mut robot = BoardRobot::open(hub.clone(), BoardConfig::default()).unwrap();
    assert_eq!(robot.capabilities().unwrap().counts_per_rev, 256);
    let mut last = robot.next_frame().unwrap();
    for seq in 1..=20 {
        robot
            .apply(&MotorCommand {
                seq,
                wheels: [0.25, -0.5],
            })
            .unwrap();
        let f = robot.next_frame().unwrap();
        assert!(f.board_time_us > last.board_time_us);
        assert_eq!(f.ranges, [100, 200, 300, 400, 500]);
        last = f;
    }
    // Let the last command land.
    for _ in 0..3 {
        robot.next_frame().unwrap();
    }
    assert_eq!(robot.applied_cmd_seq(), 20);
    stop.store(true, Ordering::Relaxed);
    assert_eq!(board.join().unwrap(), [250, -500]);
    assert_eq!(robot.stats().crc_rejected, 0);
    assert_eq!(robot.stats().seq_gaps, 0);
}

#[test]
fn silence_is_a_handshake_timeout() {
    let hub = MemoryHub::new();
    let _board_end = hub.plug(); // plugged, but nobody answers
    let err = BoardRobot::open(
        hub,
        BoardConfig {
            handshake_timeout_ms: 150,
            ..BoardConfig::default()
        },
    )
    .err()
    .expect("must fail");
    assert!(matches!(err, BridgeError::Handshake { .. }), "{err}");
    assert_eq!(err.kind(), ErrorKind::Timeout);
}

#[test]
fn a_board_of_another_version_is_a_clear_protocol_error() {
    let hub = MemoryHub::new();
    // A v2 board: answers any frame with a hello whose version byte is 2 and whose layout we
    // cannot know.
    let t = fake_board(hub.plug(), Arc::new(AtomicBool::new(false)), |_| {
        let mut out = Vec::new();
        encode_frame(&Message::ForeignHello { version: 2 }, &mut out);
        Some(out)
    });
    let err = BoardRobot::open(hub, BoardConfig::default())
        .err()
        .expect("must fail");
    assert!(
        matches!(
            err,
            BridgeError::VersionMismatch {
                board: 2,
                host: 1,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(err.kind(), ErrorKind::Protocol);
    assert!(err.to_string().contains("protocol version 2"));
    t.join().unwrap();
}

#[test]
fn a_board_restart_keeps_time_and_encoders_continuous() {
    let hub = MemoryHub::new();
    let stop1 = Arc::new(AtomicBool::new(false));
    let b1 = spawn_board(hub.plug(), 1, stop1.clone());
    let mut robot = BoardRobot::open(
        hub.clone(),
        BoardConfig {
            reconnect_timeout_ms: 1000,
            ..BoardConfig::default()
        },
    )
    .unwrap();
    let mut before = robot.next_frame().unwrap();
    for _ in 0..20 {
        before = robot.next_frame().unwrap();
    }
    // Unplug (the board dies), then a freshly booted board appears on a new link.
    stop1.store(true, Ordering::Relaxed);
    b1.join().unwrap();
    let stop2 = Arc::new(AtomicBool::new(false));
    let b2 = spawn_board(hub.plug(), 2, stop2.clone());
    let mut after = None;
    for _ in 0..50 {
        match robot.next_frame() {
            Ok(f) => {
                after = Some(f);
                break;
            }
            Err(e) => assert_ne!(e.kind(), ErrorKind::Protocol, "{e}"),
        }
    }
    let after = after.expect("frames after the restart");
    assert_eq!(robot.stats().board_resets, 1);
    assert_eq!(robot.stats().reconnects, 1);
    assert!(after.board_time_us > before.board_time_us, "time went back");
    // New board counts from 10 again; the host adds the old total.
    assert!(after.encoders[0] > before.encoders[0]);
    assert!(after.encoders[1] < before.encoders[1]);
    stop2.store(true, Ordering::Relaxed);
    b2.join().unwrap();
}

#[test]
fn the_frame_sent_with_the_hello_is_not_lost() {
    use cornerbot_firmware_bridge::message::{Hello, HelloReason, SensorMsg};
    use hal::SensorFrame;
    let hub = MemoryHub::new();
    let done = Arc::new(AtomicBool::new(false));
    // A board that answers Connect with its hello and frames 0 and 1 in ONE write, as a real
    // board's UART buffer delivers them when the host reads late; then it only listens.
    let t = fake_board(hub.plug(), done.clone(), |m| {
        if !matches!(m, Message::Connect { .. }) {
            return None;
        }
        let mut out = Vec::new();
        encode_frame(
            &Message::Hello(Hello {
                version: 1,
                reason: HelloReason::Accepted,
                caps: Capabilities::REFERENCE,
                boot_count: 1,
                reset_cause: 1,
            }),
            &mut out,
        );
        for seq in 0..2 {
            encode_frame(
                &Message::Sensor(SensorMsg {
                    frame: SensorFrame {
                        seq,
                        board_time_us: u64::from(seq) * 20_000,
                        ranges: [1, 2, 3, 4, 5],
                        encoders: [0, 0],
                    },
                    applied_cmd_seq: 0,
                    flags: 0,
                }),
                &mut out,
            );
        }
        Some(out)
    });
    let mut robot = BoardRobot::open(hub, BoardConfig::default()).unwrap();
    assert_eq!(robot.next_frame().unwrap().seq, 0);
    assert_eq!(robot.next_frame().unwrap().seq, 1);
    assert_eq!(robot.stats().frames_missed, 0);
    done.store(true, Ordering::Relaxed);
    t.join().unwrap();
}
