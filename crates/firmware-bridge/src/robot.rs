//! [`BoardRobot`]: `hal::Robot` over the board protocol (PROTOCOL.md §6, host side).
//!
//! Link-down policy (the safety rule): while the link is down, [`apply`](hal::Robot::apply)
//! refuses commands with a `Disconnected` error — nothing is queued. After every (re)connection the
//! host sends `Stop` before anything else, so the motors stay stopped until the application sends a
//! *fresh* command; a command issued before the loss is never replayed. (The board's own 200 ms
//! command watchdog stopped the motors long before, whatever the host does.)

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use hal::{MotorCommand, Robot, SensorFrame, NUM_RANGERS};
use serde::{Deserialize, Serialize};

use crate::codec::{encode_frame, Deframer};
use crate::error::BridgeError;
use crate::message::{
    Capabilities, Hello, HelloReason, Message, MotorMsg, StatusMsg, PROTOCOL_VERSION,
};
use crate::stats::LinkStats;
use crate::transport::{Connector, SerialConnector, Transport, TransportError};

/// Default serial speed of the reference firmware.
pub const DEFAULT_BAUD: u32 = 115_200;

/// Timing of the host side. All durations in milliseconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoardConfig {
    /// `next_frame` returns `Timeout` after this long without a sensor frame (5 frame periods).
    pub frame_timeout_ms: u64,
    /// The link is declared down after this long without any valid frame; the host reconnects.
    pub link_timeout_ms: u64,
    /// One handshake attempt waits this long for the board's hello.
    pub handshake_timeout_ms: u64,
    /// `Connect` is re-sent this often during a handshake.
    pub connect_retry_ms: u64,
    /// While down, a call keeps trying to reconnect this long before returning `Disconnected`.
    pub reconnect_timeout_ms: u64,
    /// Pause between attempts to reopen the port.
    pub reopen_interval_ms: u64,
    /// A heartbeat is sent when nothing else was sent for this long (the board's session timeout
    /// is 1000 ms).
    pub heartbeat_ms: u64,
}

impl Default for BoardConfig {
    fn default() -> Self {
        BoardConfig {
            frame_timeout_ms: 100,
            link_timeout_ms: 500,
            handshake_timeout_ms: 1000,
            connect_retry_ms: 100,
            reconnect_timeout_ms: 2000,
            reopen_interval_ms: 100,
            heartbeat_ms: 200,
        }
    }
}

fn ms(v: u64) -> Duration {
    Duration::from_millis(v)
}

/// The ATmega64 board (or anything speaking its protocol) as a `hal::Robot`.
pub struct BoardRobot<C: Connector = SerialConnector> {
    connector: C,
    config: BoardConfig,
    link: Option<C::Transport>,
    deframer: Deframer,
    stats: LinkStats,
    hello: Option<Hello>,
    status: Option<StatusMsg>,
    pending: VecDeque<SensorFrame>,
    last_seq: Option<u32>,
    last_applied_cmd_seq: u32,
    last_flags: u8,
    last_frame: Option<SensorFrame>,
    time_offset_us: u64,
    encoder_offset: [i32; 2],
    last_rx: Instant,
    last_tx: Instant,
    heartbeat_seq: u32,
    last_error: String,
}

impl BoardRobot<SerialConnector> {
    /// Open the serial port at `path` and handshake (115200 baud by default, see [`DEFAULT_BAUD`]).
    pub fn open_serial(path: &str, baud: u32, config: BoardConfig) -> Result<Self, BridgeError> {
        Self::open(SerialConnector::new(path, baud), config)
    }
}

impl<C: Connector> BoardRobot<C> {
    /// Connect through `connector` and handshake. Fails with a clear error if the port cannot be
    /// opened, the board does not answer, or it speaks another protocol version.
    pub fn open(connector: C, config: BoardConfig) -> Result<Self, BridgeError> {
        let now = Instant::now();
        let mut robot = BoardRobot {
            connector,
            config,
            link: None,
            deframer: Deframer::new(),
            stats: LinkStats::default(),
            hello: None,
            status: None,
            pending: VecDeque::new(),
            last_seq: None,
            last_applied_cmd_seq: 0,
            last_flags: 0,
            last_frame: None,
            time_offset_us: 0,
            encoder_offset: [0, 0],
            last_rx: now,
            last_tx: now,
            heartbeat_seq: 0,
            last_error: String::new(),
        };
        let link = robot.connector.connect()?;
        robot.handshake(link)?;
        Ok(robot)
    }

    /// Counters since open.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The board's hello of the current (or last) session.
    pub fn hello(&self) -> Option<&Hello> {
        self.hello.as_ref()
    }

    /// The board's capabilities.
    pub fn capabilities(&self) -> Option<&Capabilities> {
        self.hello.as_ref().map(|h| &h.caps)
    }

    /// Whether the robot description `spec` describes this board: the encoder resolution and
    /// ADC reference the board announced in its hello. A mismatch would scale every measured edge
    /// (or every range) with no other sign, so it is an error ([`BridgeError::Incompatible`]).
    pub fn check_spec(&self, spec: &hal::RobotSpec) -> Result<(), BridgeError> {
        let Some(caps) = self.capabilities() else {
            return Ok(());
        };
        let bad = |reason: String| BridgeError::Incompatible {
            port: self.port(),
            reason,
        };
        if u32::from(caps.counts_per_rev) != spec.wheels.counts_per_rev {
            return Err(bad(format!(
                "the board decodes {} encoder counts per wheel revolution, the robot description \
                 says {} (wheels.counts_per_rev)",
                caps.counts_per_rev, spec.wheels.counts_per_rev
            )));
        }
        let board_ref = f64::from(caps.adc_ref_mv) / 1000.0;
        if (board_ref - spec.adc.reference_voltage).abs() > 0.0005 {
            return Err(bad(format!(
                "the board's ADC reference is {board_ref} V, the robot description says {} V \
                 (adc.reference_voltage)",
                spec.adc.reference_voltage
            )));
        }
        Ok(())
    }

    /// The latest status message from the board (sent every second).
    pub fn board_status(&self) -> Option<&StatusMsg> {
        self.status.as_ref()
    }

    /// Sequence number of the last motor command the board reported applied (0: none).
    pub fn applied_cmd_seq(&self) -> u32 {
        self.last_applied_cmd_seq
    }

    /// Flags of the last sensor frame (`FLAG_MOTORS_ACTIVE`, `FLAG_WATCHDOG_STOP`).
    pub fn last_flags(&self) -> u8 {
        self.last_flags
    }

    /// Whether the link is currently up.
    pub fn is_connected(&self) -> bool {
        self.link.is_some()
    }

    /// Ask the board for a status message now (it arrives with the next frames).
    pub fn request_status(&mut self) -> Result<(), BridgeError> {
        self.send(&Message::StatusRequest)
    }

    /// Stop both motors now (the board reports `applied_cmd_seq` 0 afterwards).
    pub fn stop(&mut self) -> Result<(), BridgeError> {
        self.stats.stops_sent += 1;
        self.send(&Message::Stop { seq: 0 })
    }

    fn port(&self) -> String {
        self.connector.describe()
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), BridgeError> {
        let Some(link) = self.link.as_mut() else {
            return Err(self.down_error(0));
        };
        match link.write_all(bytes) {
            Ok(()) => {
                self.last_tx = Instant::now();
                Ok(())
            }
            Err(e) => {
                self.lose_link(&e.to_string());
                Err(BridgeError::Transport(e))
            }
        }
    }

    fn send(&mut self, msg: &Message) -> Result<(), BridgeError> {
        let mut bytes = Vec::with_capacity(48);
        encode_frame(msg, &mut bytes);
        self.write(&bytes)
    }

    fn down_error(&self, waited_ms: u64) -> BridgeError {
        BridgeError::Disconnected {
            port: self.port(),
            waited_ms,
            reason: if self.last_error.is_empty() {
                "link down".into()
            } else {
                self.last_error.clone()
            },
        }
    }

    fn lose_link(&mut self, reason: &str) {
        if self.link.take().is_some() {
            self.stats.link_losses += 1;
        }
        self.last_error = reason.to_string();
        self.pending.clear();
        self.deframer.reset();
    }

    /// Open a session on `link`: Connect until the board's hello, check version and capabilities,
    /// then Stop (the link-down policy).
    fn handshake(&mut self, mut link: C::Transport) -> Result<(), BridgeError> {
        self.deframer.reset();
        let start = Instant::now();
        let deadline = start + ms(self.config.handshake_timeout_ms);
        let mut connect = vec![0u8];
        encode_frame(
            &Message::Connect {
                version: PROTOCOL_VERSION,
            },
            &mut connect,
        );
        let mut next_connect = start;
        let mut buf = [0u8; 256];
        // What the board said meanwhile, for the error if no session opens.
        let mut beacons = false;
        let mut refused = None;
        // Bytes that arrived while no frame was valid: a wrong baud rate or another device, not
        // a silent board.
        let mut heard = 0u64;
        let before = self.stats;
        loop {
            let now = Instant::now();
            if now >= deadline {
                let hint = match (refused, beacons) {
                    (Some(reason), _) => format!(
                        "the board answered Connect with a hello of reason {reason:?} and opened \
                         no session"
                    ),
                    (None, true) => "the board's beacons arrive, but it never answered Connect: \
                                     is the host → board line connected?"
                        .to_owned(),
                    (None, false)
                        if heard > 0 && self.stats.frames_accepted == before.frames_accepted =>
                    {
                        let rejected = (self.stats.crc_rejected - before.crc_rejected)
                            + (self.stats.malformed - before.malformed);
                        format!(
                            "{heard} bytes arrived but not one valid frame ({rejected} rejected): \
                             is the baud rate right, and is this the board's port?"
                        )
                    }
                    (None, false) => "is the firmware running, is the baud rate right?".to_owned(),
                };
                return Err(BridgeError::Handshake {
                    port: self.port(),
                    waited_ms: self.config.handshake_timeout_ms,
                    hint,
                });
            }
            if now >= next_connect {
                link.write_all(&connect)?;
                next_connect = now + ms(self.config.connect_retry_ms);
            }
            let wait = next_connect.min(deadline).saturating_duration_since(now);
            let n = link.read(&mut buf, wait)?;
            self.stats.bytes_received += n as u64;
            heard += n as u64;
            let mut hello = None;
            let mut foreign = None;
            // What follows the hello in the same read is the new session's first traffic (the
            // board sends frame 0 right after its hello): kept, not dropped.
            let mut after_hello = Vec::new();
            let stats = &mut self.stats;
            self.deframer.push_all(&buf[..n], |r| match r {
                Ok(Message::Hello(h)) if hello.is_none() => {
                    stats.frames_accepted += 1;
                    match h.reason {
                        HelloReason::Accepted => hello = Some(h),
                        HelloReason::Beacon => beacons = true,
                        other => refused = Some(other),
                    }
                }
                Ok(Message::ForeignHello { version }) => {
                    stats.frames_accepted += 1;
                    foreign = Some(version);
                }
                Ok(m) if hello.is_some() => {
                    stats.frames_accepted += 1;
                    after_hello.push(m);
                }
                // Frames of a session the board still thinks is open: not ours yet.
                Ok(_) => stats.frames_accepted += 1,
                Err(e) if e.is_crc() => stats.crc_rejected += 1,
                Err(_) => stats.malformed += 1,
            });
            if let Some(board) = foreign {
                return Err(BridgeError::VersionMismatch {
                    port: self.port(),
                    board,
                    host: PROTOCOL_VERSION,
                });
            }
            if let Some(h) = hello {
                self.check_caps(&h.caps)?;
                self.start_session(h);
                self.link = Some(link);
                self.last_rx = Instant::now();
                self.stats.stops_sent += 1;
                self.send(&Message::Stop { seq: 0 })?;
                for m in after_hello {
                    match m {
                        Message::Sensor(s) => self.accept_sensor(s),
                        Message::Status(s) => self.status = Some(s),
                        _ => {}
                    }
                }
                return Ok(());
            }
        }
    }

    fn check_caps(&self, caps: &Capabilities) -> Result<(), BridgeError> {
        let bad = |reason: String| BridgeError::Incompatible {
            port: self.port(),
            reason,
        };
        if usize::from(caps.num_rangers) != NUM_RANGERS {
            return Err(bad(format!(
                "{} rangers, the frame layout needs {NUM_RANGERS}",
                caps.num_rangers
            )));
        }
        if caps.num_encoders != 2 {
            return Err(bad(format!("{} encoders, need 2", caps.num_encoders)));
        }
        Ok(())
    }

    fn start_session(&mut self, h: Hello) {
        if let Some(old) = self.hello {
            if old.boot_count != h.boot_count {
                // The board restarted: its clock and encoders start again from zero. Keep the
                // host's view continuous so odometry sees no jump (counts during the reset are lost).
                self.stats.board_resets += 1;
                if let Some(last) = self.last_frame {
                    // The new board's frame 0 (time 0) comes at least one frame period after
                    // the old board's last frame, so time keeps increasing strictly.
                    let period_us = u64::from(h.caps.frame_period_ms.max(1)) * 1000;
                    self.time_offset_us = last.board_time_us.saturating_add(period_us);
                    self.encoder_offset = last.encoders;
                }
                self.last_seq = None;
            }
        }
        self.hello = Some(h);
    }

    fn reconnect(&mut self) -> Result<(), BridgeError> {
        let start = Instant::now();
        let limit = ms(self.config.reconnect_timeout_ms);
        loop {
            match self.connector.connect() {
                Ok(link) => match self.handshake(link) {
                    Ok(()) => {
                        self.stats.reconnects += 1;
                        return Ok(());
                    }
                    Err(e @ BridgeError::VersionMismatch { .. })
                    | Err(e @ BridgeError::Incompatible { .. }) => return Err(e),
                    Err(e) => self.last_error = e.to_string(),
                },
                Err(e) => self.last_error = e.to_string(),
            }
            if start.elapsed() >= limit {
                return Err(self.down_error(self.config.reconnect_timeout_ms));
            }
            std::thread::sleep(ms(self.config.reopen_interval_ms));
        }
    }

    fn accept_sensor(&mut self, s: crate::message::SensorMsg) {
        let f = s.frame;
        if let Some(last) = self.last_seq {
            let d = f.seq.wrapping_sub(last);
            if d == 0 {
                self.stats.duplicates += 1;
                return;
            } else if d >= 1 << 31 {
                self.stats.seq_resets += 1;
            } else if d > 1 {
                self.stats.seq_gaps += 1;
                self.stats.frames_missed += u64::from(d - 1);
            }
        }
        self.last_seq = Some(f.seq);
        self.stats.sensor_frames += 1;
        self.last_applied_cmd_seq = s.applied_cmd_seq;
        self.last_flags = s.flags;
        if let Some(last) = self.last_frame {
            if f.board_time_us.saturating_add(self.time_offset_us) <= last.board_time_us {
                // The board's clock went back without a restart (a firmware timer fault): the
                // `hal::Robot` contract and the log need increasing time, so re-base it as for a
                // restart, one frame period after the last frame.
                self.stats.time_regressions += 1;
                let period_us = self
                    .hello
                    .map_or(20_000, |h| u64::from(h.caps.frame_period_ms.max(1)) * 1000);
                self.time_offset_us = last
                    .board_time_us
                    .saturating_add(period_us)
                    .saturating_sub(f.board_time_us);
            }
        }
        let out = SensorFrame {
            seq: f.seq,
            board_time_us: f.board_time_us.saturating_add(self.time_offset_us),
            ranges: f.ranges,
            encoders: [
                f.encoders[0].wrapping_add(self.encoder_offset[0]),
                f.encoders[1].wrapping_add(self.encoder_offset[1]),
            ],
        };
        self.last_frame = Some(out);
        self.pending.push_back(out);
    }

    /// Read what is available (waiting at most `wait`) and process it.
    fn pump(&mut self, wait: Duration) -> Result<(), TransportError> {
        let Some(link) = self.link.as_mut() else {
            return Ok(());
        };
        let mut buf = [0u8; 512];
        let n = link.read(&mut buf, wait)?;
        self.stats.bytes_received += n as u64;
        let mut msgs = Vec::new();
        let stats = &mut self.stats;
        self.deframer.push_all(&buf[..n], |r| match r {
            Ok(m) => {
                stats.frames_accepted += 1;
                msgs.push(m);
            }
            Err(e) if e.is_crc() => stats.crc_rejected += 1,
            Err(_) => stats.malformed += 1,
        });
        if !msgs.is_empty() {
            self.last_rx = Instant::now();
        }
        for m in msgs {
            match m {
                Message::Sensor(s) => self.accept_sensor(s),
                Message::Status(s) => self.status = Some(s),
                Message::Hello(h) if h.reason == HelloReason::Beacon => {
                    // The board ended our session (it heard nothing for a second, or it
                    // restarted): re-open it. A restart shows as a new boot count on the reply.
                    self.stats.session_restarts += 1;
                    let mut connect = vec![0u8];
                    encode_frame(
                        &Message::Connect {
                            version: PROTOCOL_VERSION,
                        },
                        &mut connect,
                    );
                    if let Some(link) = self.link.as_mut() {
                        link.write_all(&connect)?;
                        self.last_tx = Instant::now();
                    }
                }
                Message::Hello(h) if h.reason == HelloReason::Accepted => {
                    let restarted = self.hello.is_some_and(|old| old.boot_count != h.boot_count);
                    self.start_session(h);
                    if restarted {
                        self.stats.stops_sent += 1;
                        let mut stop = Vec::new();
                        encode_frame(&Message::Stop { seq: 0 }, &mut stop);
                        if let Some(link) = self.link.as_mut() {
                            link.write_all(&stop)?;
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn heartbeat_if_due(&mut self) -> Result<(), BridgeError> {
        if self.link.is_some() && self.last_tx.elapsed() >= ms(self.config.heartbeat_ms) {
            self.heartbeat_seq = self.heartbeat_seq.wrapping_add(1);
            self.stats.heartbeats_sent += 1;
            let seq = self.heartbeat_seq;
            self.send(&Message::Heartbeat { seq })?;
        }
        Ok(())
    }
}

impl<C: Connector> hal::ErrorType for BoardRobot<C> {
    type Error = BridgeError;
}

impl<C: Connector> Robot for BoardRobot<C> {
    /// Blocks until the next sensor frame. Returns `Timeout` after `frame_timeout_ms` without one;
    /// if the link is down it first tries to reconnect for up to `reconnect_timeout_ms` and returns
    /// `Disconnected` if that fails. Calling again keeps trying.
    fn next_frame(&mut self) -> Result<SensorFrame, BridgeError> {
        let start = Instant::now();
        let frame_timeout = ms(self.config.frame_timeout_ms);
        loop {
            if let Some(f) = self.pending.pop_front() {
                return Ok(f);
            }
            if self.link.is_none() {
                self.reconnect()?;
                continue;
            }
            let now = Instant::now();
            let link_deadline = self.last_rx + ms(self.config.link_timeout_ms);
            if now >= link_deadline {
                self.lose_link("no valid frame within the link timeout");
                continue;
            }
            let frame_deadline = start + frame_timeout;
            if now >= frame_deadline {
                self.stats.timeouts += 1;
                return Err(BridgeError::Timeout {
                    port: self.port(),
                    waited_ms: self.config.frame_timeout_ms,
                });
            }
            self.heartbeat_if_due()?;
            let heartbeat_at = self.last_tx + ms(self.config.heartbeat_ms);
            let wait = frame_deadline
                .min(link_deadline)
                .min(heartbeat_at)
                .saturating_duration_since(now)
                .max(Duration::from_micros(100));
            if let Err(e) = self.pump(wait) {
                self.lose_link(&e.to_string());
            }
        }
    }

    /// Sends the set-points (saturated to `[-1, 1]`, NaN → 0, encoded as permille). Fails with
    /// `Disconnected` while the link is down; the command is dropped, never queued.
    fn apply(&mut self, command: &MotorCommand) -> Result<(), BridgeError> {
        if self.link.is_none() {
            self.stats.commands_dropped += 1;
            return Err(self.down_error(0));
        }
        self.stats.commands_sent += 1;
        self.send(&Message::Motor(MotorMsg::from_command(command)))
    }
}
