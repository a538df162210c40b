//! A fault-injection run over a real pseudo-terminal: the board-side state machine
//! (`board::Board`) in a thread on the pty master, a seeded `FaultInjector` in each direction,
//! and `BoardRobot` on the slave, reached through a symlink (like /dev/serial/by-id) so the board
//! can "unplug" (close the pty) and "replug" (a new pty, symlink swapped) mid-run.
//!
//! Shared by `tests/link_faults.rs` (asserts) and `examples/link_faults.rs` (prints figures).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use cornerbot_firmware_bridge::board::{Board, BoardIdentity, BoardSample};
use cornerbot_firmware_bridge::codec::Deframer;
use cornerbot_firmware_bridge::faults::{FaultConfig, FaultCounts, FaultInjector};
use cornerbot_firmware_bridge::message::{Capabilities, Message};
use cornerbot_firmware_bridge::{
    BoardConfig, BoardRobot, LinkStats, PseudoTerminal, SerialConnector, Transport,
};
use hal::{ErrorKind, MotorCommand, Robot, SensorFrame};
use serde::Serialize;

/// What to run.
#[derive(Clone, Debug)]
pub struct FaultRun {
    /// Faults on each direction.
    pub faults: FaultConfig,
    /// Seed of the board → host injector (host → board uses seed + 1).
    pub seed: u64,
    /// Length of the run.
    pub duration: Duration,
    /// Board frame period (ms). The real board uses 20; shorter gives more frames per second.
    pub frame_period_ms: u8,
    /// When the board unplugs, and for how long (None: no disconnect).
    pub unplug: Option<(Duration, Duration)>,
    /// Host timing.
    pub host: BoardConfig,
}

/// What happened.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FaultReport {
    /// Sensor frames the board sent (including while unplugged, which are lost).
    pub frames_sent: u64,
    /// Sensor frames whose bytes the injector changed (bit flip, drop, insertion, burst).
    pub frames_touched: u64,
    /// Sensor frames written while unplugged (lost for certain).
    pub frames_unplugged: u64,
    /// Sensor frames the host accepted.
    pub frames_accepted: u64,
    /// Accepted frames whose content differs from what the board sent for that seq (must be 0).
    pub false_accepts: u64,
    /// Host's counters.
    pub host: LinkStats,
    /// Board's CRC and other rejections of host frames.
    pub board_crc_errors: u32,
    /// Board's malformed count.
    pub board_malformed: u32,
    /// Injector counts, board → host.
    pub faults_down: FaultCounts,
    /// Injector counts, host → board.
    pub faults_up: FaultCounts,
    /// `next_frame` errors by kind.
    pub timeouts: u64,
    /// `next_frame` Disconnected errors.
    pub disconnected_errors: u64,
    /// `apply` calls refused while the link was down.
    pub commands_refused: u64,
    /// Board's motor set-points 250 ms after the unplug (must be 0: the watchdog).
    pub motors_250ms_after_unplug: Option<[i16; 2]>,
    /// First valid host message type after the re-Connect (must be Stop, 0x84).
    pub first_after_reconnect: Option<u8>,
    /// Board's motors when that first message arrived.
    pub motors_at_reconnect: Option<[i16; 2]>,
    /// Whether accepted-frame seq accounting closes: accepted + missed = last − first + 1.
    pub seq_accounting_closes: bool,
}

fn sample_for(seq: u32) -> BoardSample {
    // Deterministic content per sequence number, so the host can check what it accepted.
    let mut ranges = [0u16; 5];
    for (k, r) in ranges.iter_mut().enumerate() {
        *r = ((seq as usize * 37 + k * 101) % 1024) as u16;
    }
    BoardSample {
        ranges,
        encoders: [seq.wrapping_mul(3) as i32, -(seq as i32)],
    }
}

fn new_pty(link: &Path) -> PseudoTerminal {
    PseudoTerminal::open_with_link(link).expect("pseudo-terminal")
}

#[derive(Default)]
struct BoardLog {
    sent: BTreeMap<u32, SensorFrame>,
    frames_touched: u64,
    frames_unplugged: u64,
    motors_after_unplug: Option<[i16; 2]>,
    first_after_reconnect: Option<u8>,
    motors_at_reconnect: Option<[i16; 2]>,
    board_crc: u32,
    board_malformed: u32,
    faults_down: FaultCounts,
    faults_up: FaultCounts,
}

fn board_thread(run: FaultRun, link: PathBuf, log: Arc<Mutex<BoardLog>>, stop: Arc<Mutex<bool>>) {
    let caps = Capabilities {
        frame_period_ms: run.frame_period_ms,
        ..Capabilities::REFERENCE
    };
    let mut board = Board::new(BoardIdentity {
        caps,
        boot_count: 1,
        reset_cause: 1,
    });
    let mut down = FaultInjector::new(run.faults, run.seed);
    let mut up = FaultInjector::new(run.faults, run.seed + 1);
    let mut pty = Some(new_pty(&link));
    let start = Instant::now();
    let mut seq = 0u32;
    let mut watch = Deframer::new();
    let mut reconnected_at: Option<Duration> = None;
    let mut seen_connect_after = false;
    let mut buf = [0u8; 1024];
    loop {
        if *stop.lock().unwrap() {
            break;
        }
        let now = start.elapsed();
        let now_us = now.as_micros() as u64;
        // Unplug / replug.
        let unplugged = match run.unplug {
            Some((at, gap)) => now >= at && now < at + gap,
            None => false,
        };
        if unplugged && pty.is_some() {
            pty = None; // closing the master: the host's port disappears
        }
        if let (Some((at, gap)), None) = (run.unplug, &pty) {
            if now >= at + gap {
                pty = Some(new_pty(&link));
                reconnected_at = Some(now);
            }
        }
        let recorded = log.lock().unwrap().motors_after_unplug.is_some();
        if let (Some((at, _)), false) = (run.unplug, recorded) {
            if now >= at + Duration::from_millis(250) {
                log.lock().unwrap().motors_after_unplug = Some(board.motors_permille());
            }
        }
        // No faults from the unplug until 300 ms after the replug: the reconnect sequence is
        // checked message by message.
        let quiet = match (run.unplug, reconnected_at) {
            (Some((at, _)), None) => now >= at,
            (Some(_), Some(r)) => now < r + Duration::from_millis(300),
            (None, _) => false,
        };
        // Host → board.
        if let Some(p) = pty.as_mut() {
            if let Ok(n) = p.read(&mut buf, Duration::from_millis(1)) {
                let mut bytes = Vec::new();
                if quiet {
                    bytes.extend_from_slice(&buf[..n]);
                } else {
                    up.apply(&buf[..n], &mut bytes);
                }
                if reconnected_at.is_some() {
                    let mut lg = log.lock().unwrap();
                    watch.push_all(&bytes, |r| {
                        if let Ok(m) = r {
                            if seen_connect_after && lg.first_after_reconnect.is_none() {
                                lg.first_after_reconnect = Some(m.type_code());
                                lg.motors_at_reconnect = Some(board.motors_permille());
                            }
                            if matches!(m, Message::Connect { .. }) {
                                seen_connect_after = true;
                            }
                        }
                    });
                }
                board.receive(now_us, &bytes);
            }
        }
        // Board → host, frame by frame so corruption can be attributed.
        let mut sampled = None;
        board.step(now_us, || {
            let s = sample_for(seq);
            sampled = Some(seq);
            seq = seq.wrapping_add(1);
            s
        });
        let out = board.take_output();
        let mut lg = log.lock().unwrap();
        if let Some(s) = sampled {
            let f = sample_for(s);
            lg.sent.insert(
                s,
                SensorFrame {
                    seq: s,
                    board_time_us: now_us,
                    ranges: f.ranges,
                    encoders: f.encoders,
                },
            );
            if pty.is_none() {
                lg.frames_unplugged += 1;
            }
        }
        let mut wire = Vec::with_capacity(out.len() + 16);
        for chunk in out.split_inclusive(|&b| b == 0) {
            let is_sensor = chunk.len() == 42; // 40 bytes + COBS overhead + delimiter
            let touched = if quiet {
                wire.extend_from_slice(chunk);
                false
            } else {
                down.apply(chunk, &mut wire)
            };
            if touched && is_sensor {
                lg.frames_touched += 1;
            }
        }
        lg.board_crc = board.counters().crc_errors;
        lg.board_malformed = board.counters().malformed;
        lg.faults_down = *down.counts();
        lg.faults_up = *up.counts();
        drop(lg);
        if let Some(p) = pty.as_mut() {
            let _ = p.write_all(&wire);
        }
        std::thread::sleep(Duration::from_micros(500));
    }
}

/// Run the scenario and report.
pub fn run(run: FaultRun, dir: &Path) -> FaultReport {
    let link = dir.join("cornerbot-board");
    let log = Arc::new(Mutex::new(BoardLog::default()));
    let stop = Arc::new(Mutex::new(false));
    let board = {
        let (run, link, log, stop) = (run.clone(), link.clone(), log.clone(), stop.clone());
        std::thread::spawn(move || board_thread(run, link, log, stop))
    };
    // Wait for the first pty.
    let t0 = Instant::now();
    while std::fs::symlink_metadata(&link).is_err() && t0.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let mut report = FaultReport::default();
    let mut robot = BoardRobot::open(
        SerialConnector::new(link.to_string_lossy(), 115_200),
        run.host,
    )
    .expect("handshake with the virtual board");
    let mut accepted: Vec<SensorFrame> = Vec::new();
    let mut cmd_seq = 0u32;
    let start = Instant::now();
    while start.elapsed() < run.duration {
        match robot.next_frame() {
            Ok(f) => {
                accepted.push(f);
                cmd_seq += 1;
                let _ = robot.apply(&MotorCommand {
                    seq: cmd_seq,
                    wheels: [0.3, 0.3],
                });
            }
            Err(e) => match hal::Error::kind(&e) {
                ErrorKind::Timeout => report.timeouts += 1,
                ErrorKind::Disconnected => {
                    report.disconnected_errors += 1;
                    // The safety rule: a command while the link is down is refused.
                    if robot
                        .apply(&MotorCommand {
                            seq: cmd_seq + 1,
                            wheels: [0.3, 0.3],
                        })
                        .is_err()
                    {
                        report.commands_refused += 1;
                    }
                }
                k => panic!("unexpected error kind {k:?}: {e}"),
            },
        }
    }
    *stop.lock().unwrap() = true;
    board.join().expect("board thread");
    let lg = log.lock().unwrap();
    report.frames_sent = lg.sent.len() as u64;
    report.frames_touched = lg.frames_touched;
    report.frames_unplugged = lg.frames_unplugged;
    report.frames_accepted = accepted.len() as u64;
    report.false_accepts = accepted
        .iter()
        .filter(|f| lg.sent.get(&f.seq) != Some(*f))
        .count() as u64;
    report.host = *robot.stats();
    report.board_crc_errors = lg.board_crc;
    report.board_malformed = lg.board_malformed;
    report.faults_down = lg.faults_down;
    report.faults_up = lg.faults_up;
    report.motors_250ms_after_unplug = lg.motors_after_unplug;
    report.first_after_reconnect = lg.first_after_reconnect;
    report.motors_at_reconnect = lg.motors_at_reconnect;
    if let (Some(first), Some(last)) = (accepted.first(), accepted.last()) {
        let span = u64::from(last.seq - first.seq) + 1;
        report.seq_accounting_closes =
            report.host.sensor_frames + report.host.frames_missed == span;
    }
    report
}
