//! End-to-end: the reference firmware (built with avr-gcc for the ATmega64) runs on simavr's
//! atmega128 core inside `firmware/sim/harness.c`, and `BoardRobot` talks to it over a
//! pseudo-terminal. Voltages, encoder pulses and PWM duty are injected and read by the harness.
//!
//! Needs `gcc-avr avr-libc simavr libsimavr-dev make gcc`. Without them the tests print a skip
//! message and pass — unless `CI` is set, where missing tools fail the run.

#[path = "common/avr.rs"]
mod avr;

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use cornerbot_firmware_bridge::codec::{frame_bytes, Deframer};
use cornerbot_firmware_bridge::message::{
    HelloReason, Message, MotorMsg, FLAG_WATCHDOG_STOP, PROTOCOL_VERSION,
};
use cornerbot_firmware_bridge::transport::{SerialConnector, SerialTransport};
use cornerbot_firmware_bridge::{BoardConfig, BoardRobot, Connector, Transport};
use hal::{MotorCommand, Robot, SensorFrame};

/// Firmware and harness, built once per test binary; `None` means "skip".
fn built() -> Option<&'static (PathBuf, PathBuf)> {
    static BUILT: OnceLock<Option<(PathBuf, PathBuf)>> = OnceLock::new();
    BUILT
        .get_or_init(|| avr::build("simavr", "firmware-build"))
        .as_ref()
}

/// A running harness.
struct Harness {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    pty: String,
}

/// The harness's `get` reply.
#[derive(Debug, Default)]
struct State {
    t_us: u64,
    pwm: [i64; 2],
    enc: [i64; 2],
    pending: [i64; 2],
    last_cmd_us: u64,
    last_cmd_rx_us: u64,
    last_cmd_seq: u64,
    apply_us: u64,
    stop_us: u64,
}

impl Harness {
    fn spawn(paths: &(PathBuf, PathBuf)) -> Harness {
        let mut child = Command::new(&paths.0)
            .arg(&paths.1)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn harness");
        let stdin = child.stdin.take().unwrap();
        let stdout = BufReader::new(child.stdout.take().unwrap());
        let mut h = Harness {
            child,
            stdin,
            stdout,
            pty: String::new(),
        };
        let line = h.reply();
        h.pty = line
            .strip_prefix("@pty ")
            .unwrap_or_else(|| panic!("harness said {line:?}"))
            .to_string();
        h
    }

    fn reply(&mut self) -> String {
        loop {
            let mut line = String::new();
            let n = self.stdout.read_line(&mut line).expect("read harness");
            assert!(n > 0, "harness exited");
            if line.starts_with('@') {
                return line.trim_end().to_string();
            }
        }
    }

    fn cmd(&mut self, c: &str) -> String {
        writeln!(self.stdin, "{c}").expect("write harness");
        self.stdin.flush().unwrap();
        let r = self.reply();
        assert!(!r.starts_with("@error"), "{c}: {r}");
        r
    }

    /// Simulated time of the reply to a command (`@ok t_us=..`).
    fn cmd_time(&mut self, c: &str) -> u64 {
        let r = self.cmd(c);
        r.split("t_us=").nth(1).unwrap().parse().unwrap()
    }

    fn state(&mut self) -> State {
        let r = self.cmd("get");
        let mut s = State::default();
        let pair = |v: &str| -> [i64; 2] {
            let mut it = v.split(',').map(|x| x.parse::<i64>().unwrap());
            [it.next().unwrap(), it.next().unwrap()]
        };
        for kv in r.split_whitespace().skip(1) {
            let (k, v) = kv.split_once('=').unwrap();
            match k {
                "t_us" => s.t_us = v.parse().unwrap(),
                "pwm" => s.pwm = pair(v),
                "enc" => s.enc = pair(v),
                "pending" => s.pending = pair(v),
                "last_cmd_us" => s.last_cmd_us = v.parse().unwrap(),
                "last_cmd_rx_us" => s.last_cmd_rx_us = v.parse().unwrap(),
                "last_cmd_seq" => s.last_cmd_seq = v.parse().unwrap(),
                "stop_us" => s.stop_us = v.parse().unwrap(),
                "apply_us" => s.apply_us = v.parse().unwrap(),
                _ => {}
            }
        }
        s
    }

    fn robot(&self) -> BoardRobot<SerialConnector> {
        BoardRobot::open_serial(&self.pty, 115_200, BoardConfig::default()).expect("handshake")
    }
}

impl Drop for Harness {
    fn drop(&mut self) {
        let _ = writeln!(self.stdin, "quit");
        let _ = self.stdin.flush();
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The next frame, tolerating a few host-side timeouts (a loaded machine can delay the
/// simulation; simulated time, which the assertions use, is unaffected).
fn next(robot: &mut BoardRobot<SerialConnector>) -> SensorFrame {
    for _ in 0..20 {
        match robot.next_frame() {
            Ok(f) => return f,
            Err(e) if hal::Error::kind(&e) == hal::ErrorKind::Timeout => continue,
            Err(e) => panic!("next_frame: {e}"),
        }
    }
    panic!("no frame after 20 timeouts");
}

/// Next frames until one satisfies `pred` (at most `limit` frames).
fn frame_where(
    robot: &mut BoardRobot<SerialConnector>,
    limit: usize,
    mut pred: impl FnMut(&SensorFrame) -> bool,
) -> SensorFrame {
    for _ in 0..limit {
        let f = next(robot);
        if pred(&f) {
            return f;
        }
    }
    panic!("no matching frame within {limit} frames");
}

#[test]
fn handshake_reports_capabilities_and_frames_arrive_every_20_ms() {
    let Some(paths) = built() else { return };
    let h = Harness::spawn(paths);
    let mut robot = h.robot();
    let hello = *robot.hello().unwrap();
    assert_eq!(hello.version, PROTOCOL_VERSION);
    assert_eq!(hello.reason, HelloReason::Accepted);
    assert_eq!(hello.caps.num_rangers, 5);
    assert_eq!(hello.caps.num_encoders, 2);
    assert_eq!(hello.caps.counts_per_rev, 256);
    assert_eq!(hello.caps.adc_ref_mv, 5000);
    assert_eq!(hello.caps.frame_period_ms, 20);
    assert_eq!(hello.caps.command_timeout_ms, 200);

    let frames: Vec<_> = (0..60).map(|_| next(&mut robot)).collect();
    for (i, w) in frames.windows(2).enumerate() {
        assert_eq!(w[1].seq, w[0].seq.wrapping_add(1), "sequence gap");
        let dt = w[1].board_time_us - w[0].board_time_us;
        // The first frames share their tick with the hello and a status; after that the
        // schedule is exact to the main loop's latency.
        let tol = if i < 3 { 2_000 } else { 100 };
        assert!(dt.abs_diff(20_000) <= tol, "frame {i}: interval {dt} us");
    }
    let s = robot.stats();
    assert_eq!(s.crc_rejected, 0);
    assert_eq!(s.seq_gaps, 0);
    // A status message arrives every second.
    frame_where(&mut robot, 100, |_| true);
    assert!(robot.board_status().is_some());
}

#[test]
fn adc_counts_match_injected_voltages_within_one_lsb() {
    let Some(paths) = built() else { return };
    let mut h = Harness::spawn(paths);
    let mut robot = h.robot();
    // GP2D12 at 10, 20, 40, 80 cm, and a near-full-scale value.
    let sets: [[u32; 5]; 2] = [[2450, 1380, 760, 420, 4900], [0, 5, 2500, 3333, 1000]];
    for mv in sets {
        let mut t = 0;
        for (ch, v) in mv.iter().enumerate() {
            t = h.cmd_time(&format!("adc {ch} {v}"));
        }
        // Every channel is converted every 5 ms: frames 10 ms after the last change are fresh.
        let f = frame_where(&mut robot, 50, |f| f.board_time_us > t + 10_000);
        for (ch, (&v, &count)) in mv.iter().zip(&f.ranges).enumerate() {
            // The ATmega64 datasheet: ADC = floor(Vin · 1024 / Vref), at most 1023.
            // (simavr scales by 1023 instead of 1024, so it reads up to 1 LSB low.)
            let ideal = (v * 1024 / 5000).min(1023);
            let got = u32::from(count);
            assert!(
                got.abs_diff(ideal) <= 1,
                "channel {ch}: {v} mV gave {got}, datasheet {ideal}"
            );
        }
    }
}

#[test]
fn encoder_counts_match_injected_pulses() {
    let Some(paths) = built() else { return };
    let mut h = Harness::spawn(paths);
    let mut robot = h.robot();
    let base = next(&mut robot).encoders;
    h.cmd("enc 0 1000 20000");
    h.cmd("enc 1 -777 15000");
    let mut done = h.state();
    for _ in 0..100 {
        if done.pending == [0, 0] {
            break;
        }
        next(&mut robot);
        done = h.state();
    }
    assert_eq!(done.pending, [0, 0], "pulses still pending");
    assert_eq!(done.enc, [1000, -777]);
    let t = done.t_us;
    let f = frame_where(&mut robot, 50, |f| f.board_time_us > t + 1_000);
    assert_eq!(
        [f.encoders[0] - base[0], f.encoders[1] - base[1]],
        [1000, -777]
    );
    // Back and forth, and fast: 20 000 counts/s is 20x a wheel at 4 rev/s. Both encoders at
    // once, while frames are sent and commands received.
    h.cmd("enc 0 -2500 20000");
    h.cmd("enc 0 2500 20000");
    h.cmd("enc 0 -300 5000");
    h.cmd("enc 1 4096 20000");
    for _ in 0..200 {
        next(&mut robot);
        if h.state().pending == [0, 0] {
            break;
        }
    }
    let t = h.state().t_us;
    let f = frame_where(&mut robot, 50, |f| f.board_time_us > t + 1_000);
    assert_eq!(
        [f.encoders[0] - base[0], f.encoders[1] - base[1]],
        [1000 - 300, -777 + 4096]
    );
}

#[test]
fn motor_command_sets_pwm_and_watchdog_stops_within_200_ms() {
    let Some(paths) = built() else { return };
    let mut h = Harness::spawn(paths);
    let mut robot = h.robot();
    next(&mut robot);
    assert_eq!(h.state().pwm, [0, 0]);

    // Command every frame for ~300 ms: the duty follows, the watchdog stays quiet. Values
    // alternate so the harness sees when the board applied the last one.
    for seq in 1..=15u32 {
        let wheels = if seq % 2 == 1 {
            [0.5, -0.25]
        } else {
            [0.6, -0.3]
        };
        robot.apply(&MotorCommand { seq, wheels }).unwrap();
        next(&mut robot);
    }
    frame_where(&mut robot, 20, |_| true);
    assert_eq!(robot.applied_cmd_seq(), 15);
    let s = h.state();
    assert_eq!(
        s.pwm,
        [500, -250],
        "PWM duty permille (sign = direction pin)"
    );
    assert_eq!(s.last_cmd_seq, 15);

    // Stop commanding (heartbeats continue): the board must stop the motors by itself.
    let mut stopped = None;
    for _ in 0..30 {
        let f = next(&mut robot);
        if robot.last_flags() & FLAG_WATCHDOG_STOP != 0 {
            stopped = Some(f);
            break;
        }
    }
    let f = stopped.expect("watchdog flag never set");
    let s = h.state();
    assert_eq!(s.pwm, [0, 0]);
    let arrived_gap = s.stop_us - s.last_cmd_rx_us;
    let applied_gap = s.stop_us - s.apply_us;
    eprintln!(
        "last command: last byte on the line at {} us, received (RXC) at {} us, applied at {} us; \
         motors off at {} us = {arrived_gap} us after it arrived, {applied_gap} us after it was applied",
        s.last_cmd_us, s.last_cmd_rx_us, s.apply_us, s.stop_us
    );
    // The watchdog: off 199..200 ms after the command arrived (the harness samples the PWM
    // every 50 us, hence the margins).
    assert!(
        (198_950..=200_050).contains(&arrived_gap),
        "motors stopped {arrived_gap} us after the last command arrived (simulated time)"
    );
    assert!(f.board_time_us >= s.stop_us);
    // Wait for the next status: it counts the trip.
    let t = f.board_time_us;
    frame_where(&mut robot, 100, |g| g.board_time_us > t + 1_100_000);
    assert!(robot.board_status().unwrap().watchdog_stops >= 1);

    // An explicit Stop also works immediately.
    robot
        .apply(&MotorCommand {
            seq: 16,
            wheels: [1.0, 1.0],
        })
        .unwrap();
    frame_where(&mut robot, 20, |_| true);
    frame_where(&mut robot, 20, |_| true);
    assert_eq!(h.state().pwm, [1000, 1000]);
    robot.stop().unwrap();
    frame_where(&mut robot, 20, |_| true);
    frame_where(&mut robot, 20, |_| true);
    assert_eq!(h.state().pwm, [0, 0]);
}

/// Raw protocol against the firmware: version rejection and the board's own CRC counter.
#[test]
fn firmware_rejects_other_versions_and_counts_corrupted_host_frames() {
    let Some(paths) = built() else { return };
    let h = Harness::spawn(paths);
    let mut link: SerialTransport = SerialConnector::new(&h.pty, 115_200).connect().unwrap();
    let mut deframer = Deframer::new();
    let mut read_until = |link: &mut SerialTransport, pred: &dyn Fn(&Message) -> bool| {
        let deadline = Instant::now() + Duration::from_secs(3);
        let mut buf = [0u8; 256];
        while Instant::now() < deadline {
            let n = link.read(&mut buf, Duration::from_millis(20)).unwrap();
            let mut found = None;
            deframer.push_all(&buf[..n], |r| {
                if let Ok(m) = r {
                    if found.is_none() && pred(&m) {
                        found = Some(m);
                    }
                }
            });
            if let Some(m) = found {
                return m;
            }
        }
        panic!("no matching message from the firmware");
    };
    let mut v2 = vec![0u8];
    v2.extend(frame_bytes(&Message::Connect { version: 2 }));
    link.write_all(&v2).unwrap();
    let m = read_until(
        &mut link,
        &|m| matches!(m, Message::Hello(h) if h.reason == HelloReason::VersionRejected),
    );
    assert!(matches!(m, Message::Hello(h) if h.version == PROTOCOL_VERSION));

    // Open a session, then send three corrupted motor commands and one good one.
    link.write_all(&frame_bytes(&Message::Connect { version: 1 }))
        .unwrap();
    read_until(
        &mut link,
        &|m| matches!(m, Message::Hello(h) if h.reason == HelloReason::Accepted),
    );
    let good = frame_bytes(&Message::Motor(MotorMsg {
        seq: 7,
        wheels_permille: [100, 100],
    }));
    // Flip one bit in data bytes (type, seq, a CRC byte), never producing a delimiter.
    for i in [1usize, 2, good.len() - 2] {
        let mut bad = good.clone();
        bad[i] ^= 0x10;
        assert_ne!(bad[i], 0);
        link.write_all(&bad).unwrap();
    }
    link.write_all(&good).unwrap();
    link.write_all(&frame_bytes(&Message::StatusRequest))
        .unwrap();
    let m = read_until(
        &mut link,
        &|m| matches!(m, Message::Status(s) if s.commands_received >= 1),
    );
    let Message::Status(s) = m else {
        unreachable!()
    };
    assert_eq!(s.crc_errors, 3, "{s:?}");
    assert_eq!(s.commands_received, 1);
    assert_eq!(s.malformed, 0);
    assert_eq!(s.last_error, 4, "last error is the CRC one: {s:?}");
}
