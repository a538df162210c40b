//! The reference firmware under a hostile serial line, in simavr (`firmware/sim/harness.c`):
//! noise, frames longer than any buffer, bad CRCs, unknown types and wrong lengths, Connect
//! spam, a command flood at the line rate, out-of-range wheel values, a host that falls silent
//! and comes back. Afterwards the board must still answer Connect, stream frames every 20 ms,
//! apply commands and count what it rejected — without a reset and within its stack.
//!
//! Talks raw protocol over the harness's pseudo-terminal (no `BoardRobot`, which would hide
//! what the board sent). Timing assertions use simulated time. Skips like `tests/simavr.rs`
//! when the AVR toolchain or simavr is missing, unless `CI` is set.

#[path = "common/avr.rs"]
mod avr;

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use cornerbot_firmware_bridge::codec::{crc32, frame_bytes, Deframer};
use cornerbot_firmware_bridge::message::{
    Hello, HelloReason, Message, MotorMsg, SensorMsg, StatusMsg, FLAG_WATCHDOG_STOP,
};
use cornerbot_firmware_bridge::transport::{SerialConnector, SerialTransport};
use cornerbot_firmware_bridge::{Connector, Transport};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Stack the firmware may use at most (of the 3.4 KB above its static data).
const STACK_BUDGET: u64 = 512;

/// Firmware and harness, built once per test binary; `None` means "skip".
fn built() -> Option<&'static (PathBuf, PathBuf)> {
    static BUILT: OnceLock<Option<(PathBuf, PathBuf)>> = OnceLock::new();
    BUILT
        .get_or_init(|| avr::build("firmware_fuzz", "firmware-fuzz-build"))
        .as_ref()
}

/// The harness's `get` reply (the fields used here).
#[derive(Debug, Default, Clone, Copy)]
struct State {
    t_us: u64,
    pwm: [i64; 2],
    last_cmd_rx_us: u64,
    stop_us: u64,
    rx: u64,
    resets: u64,
    stack_used: u64,
    stack_free: u64,
}

/// A running harness and a raw link to the firmware.
struct Fw {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    link: SerialTransport,
    deframer: Deframer,
    /// Every message the firmware sent, in order.
    log: Vec<Message>,
    /// Bytes written to the firmware so far.
    written: u64,
}

impl Fw {
    fn start(paths: &(PathBuf, PathBuf)) -> Fw {
        let mut child = Command::new(&paths.0)
            .arg(&paths.1)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn harness");
        let stdin = child.stdin.take().unwrap();
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        stdout.read_line(&mut line).expect("read harness");
        let pty = line
            .trim_end()
            .strip_prefix("@pty ")
            .unwrap_or_else(|| panic!("harness said {line:?}"))
            .to_string();
        let link = SerialConnector::new(&pty, 115_200).connect().unwrap();
        Fw {
            child,
            stdin,
            stdout,
            link,
            deframer: Deframer::new(),
            log: Vec::new(),
            written: 0,
        }
    }

    fn state(&mut self) -> State {
        writeln!(self.stdin, "get").expect("write harness");
        self.stdin.flush().unwrap();
        let r = loop {
            let mut line = String::new();
            let n = self.stdout.read_line(&mut line).expect("read harness");
            assert!(n > 0, "harness exited");
            if line.starts_with('@') {
                break line;
            }
        };
        assert!(r.starts_with("@state"), "harness: {r}");
        let mut s = State::default();
        for kv in r.split_whitespace().skip(1) {
            let (k, v) = kv.split_once('=').unwrap();
            let num = || v.parse::<u64>().unwrap();
            match k {
                "t_us" => s.t_us = num(),
                "pwm" => {
                    let mut it = v.split(',').map(|x| x.parse::<i64>().unwrap());
                    s.pwm = [it.next().unwrap(), it.next().unwrap()];
                }
                "last_cmd_rx_us" => s.last_cmd_rx_us = num(),
                "stop_us" => s.stop_us = num(),
                "rx" => s.rx = num(),
                "resets" => s.resets = num(),
                "stack_used" => s.stack_used = num(),
                "stack_free" => s.stack_free = num(),
                _ => {}
            }
        }
        s
    }

    /// Read what arrived within `wait` into the log.
    fn pump(&mut self, wait: Duration) {
        let mut buf = [0u8; 1024];
        let n = self.link.read(&mut buf, wait).expect("read pty");
        let log = &mut self.log;
        self.deframer.push_all(&buf[..n], |r| {
            if let Ok(m) = r {
                log.push(m);
            }
        });
    }

    /// Queue bytes for the firmware (the harness delivers them at the wire rate).
    fn send(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(1024) {
            self.link.write_all(chunk).expect("write pty");
            self.written += chunk.len() as u64;
            self.pump(Duration::from_millis(1));
        }
    }

    /// Wait until the harness has put every byte written so far on the firmware's RX line.
    fn delivered(&mut self) -> State {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let s = self.state();
            if s.rx == self.written {
                return s;
            }
            assert!(Instant::now() < deadline, "bytes not delivered: {s:?}");
            self.pump(Duration::from_millis(10));
        }
    }

    /// The first message from log index `from` on that satisfies `pred`, and its index.
    fn until(
        &mut self,
        from: usize,
        what: &str,
        mut pred: impl FnMut(&Message) -> bool,
    ) -> (usize, Message) {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut i = from;
        loop {
            while i < self.log.len() {
                if pred(&self.log[i]) {
                    return (i, self.log[i]);
                }
                i += 1;
            }
            assert!(Instant::now() < deadline, "no {what} from the firmware");
            self.pump(Duration::from_millis(20));
        }
    }

    /// A status that reflects every byte written so far.
    fn status(&mut self) -> StatusMsg {
        let t = self.delivered().t_us;
        let from = self.log.len();
        self.send(&frame_bytes(&Message::StatusRequest));
        match self.until(
            from,
            "status",
            |m| matches!(m, Message::Status(s) if u64::from(s.uptime_ms) * 1000 > t + 1000),
        ) {
            (_, Message::Status(s)) => s,
            _ => unreachable!(),
        }
    }

    /// `0x00 ‖ Connect(1)` and the accepting hello.
    fn connect(&mut self) -> Hello {
        let from = self.log.len();
        let mut b = vec![0u8];
        b.extend(frame_bytes(&Message::Connect { version: 1 }));
        self.send(&b);
        match self.until(
            from,
            "accepting hello",
            |m| matches!(m, Message::Hello(h) if h.reason == HelloReason::Accepted),
        ) {
            (_, Message::Hello(h)) => h,
            _ => unreachable!(),
        }
    }

    /// Sensor messages in the log from index `from` on.
    fn sensors(&self, from: usize) -> Vec<SensorMsg> {
        self.log[from..]
            .iter()
            .filter_map(|m| match m {
                Message::Sensor(s) => Some(*s),
                _ => None,
            })
            .collect()
    }

    /// `count` further sensor frames; they must follow each other (seq + 1, board time
    /// + 20 ms) and, if `after` is given, continue its sequence and time.
    fn stream(&mut self, count: usize, after: Option<SensorMsg>) -> Vec<SensorMsg> {
        let from = self.log.len();
        let deadline = Instant::now() + Duration::from_secs(10);
        while self.sensors(from).len() < count {
            assert!(Instant::now() < deadline, "sensor frames stopped");
            self.pump(Duration::from_millis(20));
        }
        let frames = self.sensors(from);
        if let Some(a) = after {
            assert!(frames[0].frame.seq > a.frame.seq, "seq went back");
            assert!(frames[0].frame.board_time_us > a.frame.board_time_us);
        }
        // The first frames may share their tick with a hello or status, hence the tolerance.
        for (i, w) in frames.windows(2).enumerate() {
            assert_eq!(w[1].frame.seq, w[0].frame.seq.wrapping_add(1), "seq gap");
            let dt = w[1].frame.board_time_us - w[0].frame.board_time_us;
            assert!(dt.abs_diff(20_000) <= 2_000, "frame {i}: interval {dt} us");
        }
        frames
    }

    /// Frames until the board applied Motor/Stop `seq`; then the harness state.
    fn applied(&mut self, seq: u32) -> State {
        let from = self.log.len();
        self.until(
            from,
            "frame with the applied seq",
            |m| matches!(m, Message::Sensor(s) if s.applied_cmd_seq == seq),
        );
        self.state()
    }

    /// No reset, stack within budget; prints the stack use for the report.
    fn healthy(&mut self, boot: &Hello) {
        let s = self.state();
        assert_eq!(s.resets, 0, "the firmware was reset");
        let hello = self.connect();
        assert_eq!(hello.boot_count, boot.boot_count, "boot count changed");
        eprintln!(
            "stack: deepest use {} bytes, {} bytes never touched above the static data",
            s.stack_used, s.stack_free
        );
        assert!(s.stack_used <= STACK_BUDGET, "stack use {s:?}");
    }
}

impl Drop for Fw {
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

/// COBS of `body ‖ crc32(body)` (or of `body` alone if `crc` is None), with its delimiter.
fn raw_frame(body: &[u8], crc: Option<u32>) -> Vec<u8> {
    let mut data = body.to_vec();
    if let Some(c) = crc {
        data.extend(c.to_le_bytes());
    }
    let mut out = vec![0u8];
    let mut code_at = 0;
    for &b in &data {
        if b == 0 {
            out[code_at] = (out.len() - code_at) as u8;
            code_at = out.len();
            out.push(0);
        } else {
            out.push(b);
            if out.len() - code_at == 0xFF {
                out[code_at] = 0xFF;
                code_at = out.len();
                out.push(0);
            }
        }
    }
    out[code_at] = (out.len() - code_at) as u8;
    out.push(0);
    out
}

fn good(body: &[u8]) -> Vec<u8> {
    raw_frame(body, Some(crc32(body)))
}

fn motor(seq: u32, l: i16, r: i16) -> Vec<u8> {
    frame_bytes(&Message::Motor(MotorMsg {
        seq,
        wheels_permille: [l, r],
    }))
}

#[test]
fn noise_and_malformed_frames_are_counted_and_the_board_recovers() {
    let Some(paths) = built() else { return };
    let mut fw = Fw::start(paths);
    let boot = fw.connect();
    fw.send(&motor(1, 600, 600));
    assert_eq!(fw.applied(1).pwm, [600, 600]);

    // 1.5 s of noise: random runs of random bytes, most ended by a delimiter.
    let mut rng = ChaCha8Rng::seed_from_u64(0xC0B5);
    let mut noise = Vec::new();
    while noise.len() < 8_000 {
        let n = rng.random_range(1..90);
        noise.extend((0..n).map(|_| rng.random_range(1..=255u8)));
        if rng.random_bool(0.8) {
            noise.push(0);
        }
    }
    // then 5000 bytes without a delimiter: longer than the receive ring and the frame buffer
    noise.extend((0..5_000).map(|_| rng.random_range(1..=255u8)));
    noise.push(0);
    let from = fw.log.len();
    fw.send(&noise);
    fw.delivered();
    // Nothing valid for 2.4 s: the watchdog stopped the motors, the session ended (beacons).
    fw.until(
        from,
        "beacon after the session timeout",
        |m| matches!(m, Message::Hello(h) if h.reason == HelloReason::Beacon),
    );
    assert_eq!(fw.state().pwm, [0, 0]);
    let before = fw.status();
    assert_eq!(before.rx_overruns, 0, "{before:?}");
    assert!(before.watchdog_stops >= 1, "{before:?}");

    // Now exactly known garbage: 3 bad CRCs, 2 bad lengths, oversize, too short, bad COBS,
    // 2 unknown types (last).
    let mut bad = motor(2, 100, 100);
    let k = bad.len() - 3;
    bad[k] ^= 0x01;
    let mut b = vec![0u8];
    for _ in 0..3 {
        b.extend(&bad);
    }
    b.extend(good(&[0x82, 1, 0, 0, 0, 1, 0, 1])); // Motor with 7 payload bytes
    b.extend(good(&[0x83, 1, 1, 1, 1, 1])); // Heartbeat with 5
    b.extend(vec![0x11; 65]); // one byte over the 64 accepted
    b.push(0);
    b.extend([0x03, 0x82, 0x01, 0x00]); // 2 unstuffed bytes
    b.extend([0x09, 0x01, 0x02, 0x00]); // code byte past the end
    b.extend(good(&[0x99, 1, 2, 3]));
    b.extend(good(&[0x7F]));
    fw.send(&b);
    let after = fw.status();
    assert_eq!(after.crc_errors - before.crc_errors, 3, "{after:?}");
    assert_eq!(after.malformed - before.malformed, 7, "{after:?}");
    assert_eq!(after.last_error, 3, "last error: unknown type: {after:?}");
    assert_eq!(after.rx_overruns, 0);
    assert_eq!(after.commands_received, before.commands_received);

    // A partial frame (cable plugged in mid-stream), then a Connect behind a flush.
    fw.send(&motor(3, 100, 100)[5..8]);
    let last = *fw.sensors(0).last().unwrap();
    fw.connect();
    fw.stream(15, Some(last));
    fw.send(&motor(4, -300, 250));
    assert_eq!(fw.applied(4).pwm, [-300, 250]);
    let s = fw.status();
    assert_eq!(s.sessions, 2, "{s:?}");
    assert_eq!(s.boot_count, boot.boot_count);
    fw.healthy(&boot);
}

#[test]
fn command_flood_at_line_rate_then_silence_stops_motors_and_ends_the_session() {
    let Some(paths) = built() else { return };
    let mut fw = Fw::start(paths);
    let boot = fw.connect();
    let s0 = fw.status();

    // 1.5 s of back-to-back Motor commands (some behind a flush byte), values alternating.
    let n = 540u32;
    let mut b = Vec::new();
    for seq in 1..=n {
        if seq % 3 == 0 {
            b.push(0);
        }
        let v = if seq % 2 == 0 { 400 } else { -700 };
        b.extend(motor(seq, v, -v));
    }
    let from = fw.log.len();
    fw.send(&b);
    fw.delivered();
    assert_eq!(fw.applied(n).pwm, [400, -400]);
    let flood = fw.sensors(from);
    assert!(flood.len() > 50, "{} frames during the flood", flood.len());
    for w in flood.windows(2) {
        assert_eq!(
            w[1].frame.seq,
            w[0].frame.seq + 1,
            "seq gap during the flood"
        );
        let dt = w[1].frame.board_time_us - w[0].frame.board_time_us;
        assert!(
            dt.abs_diff(20_000) <= 2_000,
            "interval {dt} us during the flood"
        );
        assert_eq!(
            w[1].flags & FLAG_WATCHDOG_STOP,
            0,
            "watchdog tripped during the flood"
        );
    }

    // The host falls silent: motors off 199..200 ms after the last command arrived.
    let (_, last) = fw.until(
        from,
        "watchdog stop flag",
        |m| matches!(m, Message::Sensor(s) if s.flags & FLAG_WATCHDOG_STOP != 0),
    );
    let Message::Sensor(stop_frame) = last else {
        unreachable!()
    };
    let st = fw.state();
    assert_eq!(st.pwm, [0, 0]);
    let gap = st.stop_us - st.last_cmd_rx_us;
    assert!((198_950..=200_050).contains(&gap), "stopped {gap} us after");
    assert_eq!(stop_frame.applied_cmd_seq, n);

    // ... and the session ends 1000 ms after the last valid frame: frames until then, a beacon.
    let (i, _) = fw.until(
        from,
        "beacon",
        |m| matches!(m, Message::Hello(h) if h.reason == HelloReason::Beacon),
    );
    let last_frame = *fw.sensors(from).last().unwrap();
    let before_beacon = fw.log[..i]
        .iter()
        .rev()
        .find_map(|m| match m {
            Message::Sensor(s) => Some(*s),
            _ => None,
        })
        .unwrap();
    let silent = before_beacon.frame.board_time_us - st.last_cmd_rx_us;
    assert!(
        (960_000..=1_001_000).contains(&silent),
        "last frame {silent} us after the last command"
    );
    assert_eq!(
        last_frame.frame.seq, before_beacon.frame.seq,
        "frames after the beacon"
    );

    let st = fw.status();
    assert_eq!(st.commands_received - s0.commands_received, n, "{st:?}");
    assert_eq!(st.watchdog_stops - s0.watchdog_stops, 1, "{st:?}");
    assert_eq!((st.crc_errors, st.malformed, st.rx_overruns), (0, 0, 0));

    // Reconnect: a new session, the sequence continues, commands apply again.
    fw.connect();
    let frames = fw.stream(10, Some(before_beacon));
    assert_ne!(
        frames[0].flags & FLAG_WATCHDOG_STOP,
        0,
        "flag kept until a Motor"
    );
    fw.send(&motor(n + 1, 1000, 1000));
    assert_eq!(fw.applied(n + 1).pwm, [1000, 1000]);
    let last = *fw.sensors(0).last().unwrap();
    assert_eq!(fw.stream(3, Some(last))[2].flags & FLAG_WATCHDOG_STOP, 0);
    assert_eq!(fw.status().sessions, 2);
    fw.healthy(&boot);
}

#[test]
fn out_of_range_wheel_values_saturate_with_the_right_direction() {
    let Some(paths) = built() else { return };
    let mut fw = Fw::start(paths);
    let boot = fw.connect();
    let cases: [([i16; 2], [i64; 2]); 7] = [
        ([1001, -1001], [1000, -1000]),
        ([5000, -5000], [1000, -1000]),
        ([i16::MAX, i16::MIN], [1000, -1000]),
        ([i16::MIN, i16::MAX], [-1000, 1000]),
        ([-2, 2], [-1, 1]), // 1 tick; ±1 permille is 0 ticks (off)
        ([0, -32767], [0, -1000]),
        ([-999, 999], [-998, 998]), // 799 ticks of 800: the harness rounds down
    ];
    for (k, (wheels, pwm)) in cases.iter().enumerate() {
        let seq = k as u32 + 1;
        fw.send(&motor(seq, wheels[0], wheels[1]));
        assert_eq!(fw.applied(seq).pwm, *pwm, "wheels {wheels:?}");
    }
    fw.send(&frame_bytes(&Message::Stop { seq: 99 }));
    assert_eq!(fw.applied(99).pwm, [0, 0]);
    fw.healthy(&boot);
}

#[test]
fn connect_spam_keeps_one_session_and_the_stream_recovers() {
    let Some(paths) = built() else { return };
    let mut fw = Fw::start(paths);
    let boot = fw.connect();
    // 300 Connects back to back, with and without a flush byte: each one is answered with a
    // hello, three times the bytes it took, so the transmit queue overflows and frames drop.
    let mut b = Vec::new();
    for k in 0..300 {
        if k % 2 == 0 {
            b.push(0);
        }
        b.extend(frame_bytes(&Message::Connect { version: 1 }));
    }
    fw.send(&b);
    fw.delivered();
    let last = *fw.sensors(0).last().unwrap();
    fw.stream(25, Some(last));
    let s = fw.status();
    assert_eq!(s.sessions, 1, "{s:?}");
    assert_eq!((s.crc_errors, s.malformed, s.rx_overruns), (0, 0, 0));
    fw.send(&motor(5, 200, 200));
    assert_eq!(fw.applied(5).pwm, [200, 200]);
    fw.healthy(&boot);
}
