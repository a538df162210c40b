//! The virtual board end to end: a physics scenario behind the board protocol on a pseudo-terminal,
//! driven by the host's `BoardRobot` over the serial port — frames, COBS/CRC, the pty, decoding and
//! the board's timers all in the path.
//!
//! The runs use lock-step pacing (simulated time, as fast as the host answers), except the one
//! that checks real-time pacing. Measured numbers are printed with `--nocapture`.
#![cfg(unix)]

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use behaviors::{BehaviorParams, Side, WallFollower};
use cornerbot_testbed::physics_run::{error_model, rms_edge, DriftDistances};
use cornerbot_testbed::scenario::Scenario;
use cornerbot_testbed::sweep::RStar;
use cornerbot_testbed::virtual_board::{
    run_virtual_board, Pacing, VirtualBoardOptions, VirtualBoardReport, VirtualEnd,
};
use firmware_bridge::message::{MotorMsg, FLAG_MOTORS_ACTIVE, FLAG_WATCHDOG_STOP};
use firmware_bridge::{BoardConfig, BoardRobot, DEFAULT_BAUD};
use hal::{CornerEvent, Error as _, ErrorKind, MotorCommand, Robot, SensorFrame};
use mapper::{Mapper, MapperParams};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/physics")
        .join(name);
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn lock_step(reply_timeout_ms: u64) -> VirtualBoardOptions {
    VirtualBoardOptions {
        pacing: Pacing::LockStep { reply_timeout_ms },
        // A safety net: no test may hang.
        time_limit_s: Some(60.0),
        ..VirtualBoardOptions::default()
    }
}

/// Serve `scenario` as a virtual board in a thread, run `host` with the pty's path, stop the
/// board, and return what the host returned and the board's report.
fn with_board<T>(
    scenario: &Scenario,
    options: &VirtualBoardOptions,
    host: impl FnOnce(&str) -> T,
) -> (T, VirtualBoardReport) {
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        let board = s.spawn(|| {
            run_virtual_board(scenario, options, &stop, move |path| {
                tx.send(path.to_string()).unwrap();
            })
        });
        let path = rx
            .recv_timeout(Duration::from_secs(10))
            .expect("the virtual board did not come up");
        let out = host(&path);
        stop.store(true, Ordering::Relaxed);
        let report = board.join().expect("board thread").expect("board run");
        (out, report)
    })
}

fn connect(path: &str) -> BoardRobot {
    BoardRobot::open_serial(path, DEFAULT_BAUD, BoardConfig::default())
        .unwrap_or_else(|e| panic!("handshake with the virtual board: {e}"))
}

/// A command as it arrives at the board: quantised to permille as on the wire.
fn wire(cmd: &MotorCommand) -> MotorCommand {
    MotorMsg::from_command(cmd).to_command()
}

/// A fixed command schedule by frame number: stand, drive straight, turn on the spot, arc.
fn schedule(seq: u32) -> MotorCommand {
    let wheels = match seq {
        0..5 => [0.0, 0.0],
        5..60 => [0.5, 0.5],
        60..90 => [0.3, -0.3],
        _ => [0.6, 0.35],
    };
    MotorCommand { seq, wheels }
}

#[test]
fn frames_through_the_pty_equal_the_direct_simulation() {
    let s = scenario("w1-room.ron");
    const N: usize = 150;
    let started = Instant::now();
    let (host, report) = with_board(&s, &lock_step(2000), |path| {
        let mut robot = connect(path);
        let mut frames = Vec::new();
        let mut flags = Vec::new();
        while frames.len() < N {
            let f = robot.next_frame().unwrap();
            flags.push(robot.last_flags());
            robot.apply(&schedule(f.seq)).unwrap();
            frames.push(f);
        }
        (frames, flags, *robot.stats())
    });
    let wall = started.elapsed();
    let (frames, flags, stats) = host;

    let mut direct = s.physics_robot().unwrap();
    let mut expected: Vec<SensorFrame> = Vec::new();
    for _ in 0..N {
        let f = direct.next_frame().unwrap();
        direct.apply(&wire(&schedule(f.seq))).unwrap();
        expected.push(f);
    }
    let counts = |v: &[SensorFrame]| -> Vec<(u32, [u16; 5], [i32; 2])> {
        v.iter().map(|f| (f.seq, f.ranges, f.encoders)).collect()
    };
    assert_eq!(report.replies_missed, 0, "lock-step broken: {report:?}");
    assert_eq!(
        counts(&frames),
        counts(&expected),
        "frames differ from the direct simulation"
    );
    // The board's clock runs in 20 ms steps from the session start.
    for w in frames.windows(2) {
        assert_eq!(w[1].board_time_us - w[0].board_time_us, 20_000);
    }
    // The motor commands moved the simulated robot: both wheels forward, then apart in the turn.
    let enc = |k: usize| frames[k].encoders;
    assert_eq!(enc(5), enc(0), "standing still under Stop");
    assert!(enc(60)[0] > 100 && enc(60)[1] > 100, "{:?}", enc(60));
    assert!(enc(90)[0] > enc(60)[0] && enc(90)[1] < enc(60)[1]);
    assert!(flags[10] & FLAG_MOTORS_ACTIVE != 0);
    assert!(report.truth.path_length > 0.2, "{:?}", report.truth);
    // The board may have answered the last command with one more frame before it stopped.
    assert!(
        (N..=N + 1).contains(&(report.frames as usize)),
        "{report:?}"
    );
    assert_eq!(stats.sensor_frames as usize, N);
    assert_eq!(
        stats.frames_missed + stats.crc_rejected + stats.malformed,
        0
    );
    eprintln!(
        "lock-step: {N} frames ({:.1} s simulated) in {:.3} s wall, {:.0} frames/s; board {report:?}",
        N as f64 * 0.02,
        wall.as_secs_f64(),
        N as f64 / wall.as_secs_f64()
    );
}

#[test]
fn the_board_watchdog_stops_the_motors_200_ms_after_the_last_command() {
    let s = scenario("w1-room.ron");
    let (frames, report) = with_board(&s, &lock_step(20), |path| {
        let mut robot = connect(path);
        let mut frames: Vec<(SensorFrame, u8)> = Vec::new();
        let mut last_commanded = None;
        while frames.len() < 90 {
            let f = match robot.next_frame() {
                Ok(f) => f,
                Err(e) if e.kind() == ErrorKind::Timeout => continue,
                Err(e) => panic!("{e}"),
            };
            frames.push((f, robot.last_flags()));
            if frames.len() <= 40 {
                robot
                    .apply(&MotorCommand {
                        seq: f.seq + 1,
                        wheels: [0.6, 0.6],
                    })
                    .unwrap();
                last_commanded = Some(frames.len() - 1);
            }
        }
        (frames, last_commanded.unwrap())
    });
    let (frames, last) = frames;
    let first_stop = frames
        .iter()
        .position(|(_, fl)| fl & FLAG_WATCHDOG_STOP != 0)
        .expect("the watchdog never stopped the motors");
    let t = |k: usize| frames[k].0.board_time_us;
    // The board stamps a command with its clock on arrival: the time of the frame it answers, so
    // the watchdog trips exactly 10 frames (200 ms) later. Only if a reply came after the reply
    // timeout (a loaded machine) does the board's clock move on without it. In the silent phase
    // every frame from 40 on misses its reply but the last, whose wait the stop interrupts.
    let silent = report.frames - 41;
    let after = t(first_stop) - t(last);
    let late = report.replies_missed.saturating_sub(silent);
    assert!(
        after == 200_000 || (late > 0 && after <= 200_000 + 20_000 * late),
        "first stop at frame {first_stop}, {after} µs after the last command; {report:?}"
    );
    assert!(frames[first_stop].1 & FLAG_MOTORS_ACTIVE == 0);
    assert!(frames[first_stop - 1].1 & FLAG_MOTORS_ACTIVE != 0);
    // The robot moved while commanded and stands still once the motor lag (τ = 80 ms) has decayed
    // (measured: the counts stop 18 frames after the stop).
    let enc = |k: usize| frames[k].0.encoders;
    assert!(
        enc(last)[0] - enc(0)[0] > 200,
        "{:?} {:?}",
        enc(0),
        enc(last)
    );
    assert!(
        enc(first_stop)[0] > enc(last)[0],
        "coasting until the watchdog"
    );
    let tail = &frames[first_stop + 25..];
    assert!(
        tail.iter().all(|(f, _)| f.encoders == tail[0].0.encoders),
        "still moving after the watchdog stop: {:?}",
        frames[last..]
            .iter()
            .map(|(f, fl)| (f.seq, f.encoders, *fl))
            .collect::<Vec<_>>()
    );
    assert_eq!(report.watchdog_stops, 1, "{report:?}");
    // From the last command on, the host is silent: each frame waited out the reply timeout.
    assert!(report.replies_missed >= silent, "{report:?}");
}

#[test]
fn the_board_ends_the_run_when_the_simulation_ends() {
    let mut s = scenario("w1-room.ron");
    s.limits.max_time_s = 1.0;
    let config = BoardConfig {
        reconnect_timeout_ms: 200,
        ..BoardConfig::default()
    };
    let (got, report) = with_board(&s, &lock_step(2000), |path| {
        let mut robot = BoardRobot::open_serial(path, DEFAULT_BAUD, config).unwrap();
        let mut n = 0;
        let err = loop {
            match robot.next_frame() {
                Ok(f) => {
                    n += 1;
                    // The board may read the reply to its last frame and close the pty before
                    // the host's flush of it returns: then the reply itself meets the end.
                    if let Err(e) = robot.apply(&MotorCommand::stop(f.seq)) {
                        break e;
                    }
                }
                Err(e) => break e,
            }
        };
        (n, err.kind())
    });
    // Frames at 0, 20, …, 1000 ms of simulated time; then the pty closes.
    assert_eq!(got.0, 51);
    assert_eq!(got.1, ErrorKind::Disconnected);
    assert_eq!(report.end, VirtualEnd::SimulationEnded);
    assert_eq!(report.frames, 51);
    assert!((report.sim_time_s - 1.0).abs() < 1e-9);
}

#[test]
fn the_board_ends_the_run_when_the_host_is_gone() {
    let s = scenario("w1-room.ron");
    let options = VirtualBoardOptions {
        host_gone_s: Some(0.3),
        ..lock_step(10)
    };
    let started = Instant::now();
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel();
    let report = std::thread::scope(|sc| {
        let board = sc.spawn(|| {
            run_virtual_board(&s, &options, &stop, move |p| {
                tx.send(p.to_string()).unwrap()
            })
        });
        let path = rx.recv_timeout(Duration::from_secs(10)).unwrap();
        let mut robot = connect(&path);
        for _ in 0..5 {
            let f = robot.next_frame().unwrap();
            robot.apply(&MotorCommand::stop(f.seq)).unwrap();
        }
        drop(robot);
        // No stop flag: the board must end by itself.
        board.join().unwrap().unwrap()
    });
    assert_eq!(report.end, VirtualEnd::HostGone, "{report:?}");
    assert_eq!(report.sessions, 1);
    eprintln!(
        "host gone: run ended {:.2} s after start",
        started.elapsed().as_secs_f64()
    );
}

#[test]
fn real_time_pacing_streams_at_50_hz() {
    let s = scenario("w1-room.ron");
    let options = VirtualBoardOptions {
        time_limit_s: Some(30.0),
        ..VirtualBoardOptions::default()
    };
    let ((frames, wall), report) = with_board(&s, &options, |path| {
        let mut robot = connect(path);
        let first = robot.next_frame().unwrap();
        let t0 = Instant::now();
        let mut frames = vec![first];
        while frames.len() < 26 {
            let f = robot.next_frame().unwrap();
            robot.apply(&MotorCommand::stop(f.seq)).unwrap();
            frames.push(f);
        }
        (frames, t0.elapsed())
    });
    // 25 frames of the board's schedule (stamped when sampled, so within a period of 25
    // periods: the loop's jitter), and at least about that much wall time.
    assert_eq!(frames[25].seq - frames[0].seq, 25);
    let span = frames[25].board_time_us - frames[0].board_time_us;
    assert!(span.abs_diff(25 * 20_000) < 20_000, "{span} µs");
    assert!(wall >= Duration::from_millis(450), "{wall:?}: not paced");
    assert!(report.frames >= 26, "{report:?}");
    eprintln!(
        "real time: 25 frames in {:.3} s wall; board-side lateness max {} µs, mean {:.0} µs",
        wall.as_secs_f64(),
        report.max_frame_lateness_us,
        report.mean_frame_lateness_us
    );
}

/// Wall following and loop closing on `robot` until the mapper accepted a hypothesis and saw two
/// more corners, or the frame limit. `quantise` gives the robot the commands as the wire would.
fn closed_loop<R: Robot>(
    s: &Scenario,
    robot: &mut R,
    quantise: bool,
    max_frames: u32,
) -> (Vec<CornerEvent>, Option<(u32, f64)>, u32) {
    let side = match s.circuit.side {
        world::Side::Left => Side::Left,
        world::Side::Right => Side::Right,
    };
    let mut follower = WallFollower::new(
        &s.robot,
        BehaviorParams {
            side,
            ..BehaviorParams::default()
        },
    )
    .unwrap();
    // The mapper as `run_physics` sets it up: the noise profile's error model, and r* for the
    // circuit seen from corner 1, the first corner reached from the `Auto` start.
    let circuit = s.world.circuit(&s.circuit).unwrap();
    let mut from_v0 = circuit.clone();
    from_v0.corners.rotate_left(1);
    let edge = rms_edge(&circuit);
    let drift = DriftDistances::of(&BehaviorParams::default(), edge);
    let params = MapperParams {
        odometry: error_model(&s.noise.params(), s.robot.wheels.base, edge, drift),
        r_star: RStar::default().for_circuit(&from_v0),
        ..MapperParams::default()
    };
    let mut mapper: Option<Mapper> = None;
    let mut events = Vec::new();
    let mut extra = 0;
    let mut frames = 0;
    while frames < max_frames {
        let f = match robot.next_frame() {
            Ok(f) => f,
            Err(e) => panic!("frame {frames}: {:?}", e.kind()),
        };
        frames += 1;
        let step = follower.step(&f);
        let cmd = if quantise {
            wire(&step.command)
        } else {
            step.command
        };
        if robot.apply(&cmd).is_err() {
            panic!("apply failed at frame {frames}");
        }
        if let Some(ev) = step.corner {
            events.push(ev);
            match mapper.as_mut() {
                None => mapper = Some(Mapper::with_start_kind(params.clone(), ev.kind).unwrap()),
                Some(m) => {
                    let had = m.accepted().is_some();
                    m.observe_quiet(&ev)
                        .expect("the mapper refused a corner event");
                    if had {
                        extra += 1;
                    }
                }
            }
            if extra >= 2 {
                break;
            }
        }
    }
    let accepted = mapper
        .as_ref()
        .and_then(|m| m.accepted())
        .map(|a| (a.vertex.0, a.belief));
    (events, accepted, frames)
}

#[test]
fn a_wall_following_run_through_the_board_closes_its_loop_as_the_direct_simulation() {
    // The L-room closes correctly at its seed (tests/physics_run.rs).
    let s = scenario("w2-l-room.ron");
    let max_frames = 25_000; // 500 s simulated, the scenario's limit
    let started = Instant::now();
    let (through_board, report) = with_board(&s, &lock_step(2000), |path| {
        let mut robot = connect(path);
        closed_loop(&s, &mut robot, false, max_frames)
    });
    let wall = started.elapsed();
    let mut direct = s.physics_robot().unwrap();
    let direct = closed_loop(&s, &mut direct, true, max_frames);
    assert_eq!(report.replies_missed, 0, "{report:?}");
    // Bit-identical events, but for `time`: the board's clock leads the simulation's by the time
    // before the session opened.
    let geometry = |v: &[CornerEvent]| -> Vec<(hal::CornerKind, f64, f64)> {
        v.iter()
            .map(|e| (e.kind, e.path_length, e.heading_change))
            .collect()
    };
    assert_eq!(
        geometry(&through_board.0),
        geometry(&direct.0),
        "corner events differ"
    );
    let lead = through_board.0[0].time - direct.0[0].time;
    assert!((0.0..1.0).contains(&lead), "{lead}");
    for (b, d) in through_board.0.iter().zip(&direct.0) {
        assert!((b.time - d.time - lead).abs() < 1e-6);
    }
    assert_eq!(through_board.1, direct.1, "acceptance differs");
    assert_eq!(through_board.2, direct.2);
    assert!(direct.0.len() >= 8, "{} corners", direct.0.len());
    // v_0 is corner 1; accepting vertex n (one lap of n corners later) closes the loop correctly.
    let n = s.world.circuit(&s.circuit).unwrap().corners.len() as u32;
    let (vertex, _) = direct.1.expect("the loop did not close");
    assert_eq!(vertex % n, 0, "accepted v{vertex} with {n} corners a lap");
    eprintln!(
        "closed loop: {} frames, {} corners, accepted {:?}; through the board in {:.2} s wall ({:.0} frames/s)",
        direct.2,
        direct.0.len(),
        direct.1,
        wall.as_secs_f64(),
        f64::from(direct.2) / wall.as_secs_f64()
    );
}

#[test]
fn bad_settings_are_typed_errors_naming_the_field() {
    use cornerbot_testbed::virtual_board::{identity_for, VirtualBoardError};
    let s = scenario("w1-room.ron");
    let stop = AtomicBool::new(false);
    let bad = VirtualBoardOptions {
        host_gone_s: Some(-1.0),
        ..VirtualBoardOptions::default()
    };
    let e = run_virtual_board(&s, &bad, &stop, |_| panic!("must not start")).unwrap_err();
    assert!(
        matches!(
            e,
            VirtualBoardError::Options {
                field: "host_gone_s",
                ..
            }
        ),
        "{e}"
    );
    let e = identity_for(&s.robot, 12_500, 1).unwrap_err();
    assert!(e.to_string().contains("12500 µs"), "{e}");
    let id = identity_for(&s.robot, 20_000, 7).unwrap();
    assert_eq!(
        (
            id.caps.frame_period_ms,
            id.caps.counts_per_rev,
            id.caps.command_timeout_ms,
            id.boot_count
        ),
        (20, 256, 200, 7)
    );
}
