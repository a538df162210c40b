//! The board side of the protocol as a pure state machine (PROTOCOL.md §5): sessions, beacons, the
//! 20 ms frame schedule, the 1 s status, and the 200 ms motor-command watchdog.
//!
//! This is the executable specification the C firmware (`firmware/src/link.c`) follows, and what a
//! virtual board drives: feed it the host's bytes with [`Board::receive`], call [`Board::step`] at
//! least once a millisecond with the current time and a way to sample the sensors, send what
//! [`Board::take_output`] returns, and drive the motors with [`Board::motors_permille`].
//! Time is passed in (microseconds since boot); nothing here reads a clock or does I/O.

use hal::{SensorFrame, NUM_RANGERS};

use crate::codec::{encode_frame, Deframer, FrameError};
use crate::message::{
    Capabilities, Hello, HelloReason, Message, SensorMsg, StatusMsg, FLAG_MOTORS_ACTIVE,
    FLAG_WATCHDOG_STOP, PROTOCOL_VERSION,
};

/// Period of the hello beacon while no session is open.
pub const BEACON_PERIOD_US: u64 = 500_000;
/// Period of the status message during a session.
pub const STATUS_PERIOD_US: u64 = 1_000_000;

/// Error codes reported in [`StatusMsg::last_error`] (PROTOCOL.md §4.3).
pub mod error_code {
    /// No error since boot.
    pub const NONE: u8 = 0;
    /// A `Connect` of another protocol version was rejected.
    pub const VERSION_MISMATCH: u8 = 1;
    /// A frame had the wrong payload length for its type.
    pub const BAD_LENGTH: u8 = 2;
    /// A frame had an unknown type.
    pub const UNKNOWN_TYPE: u8 = 3;
    /// A frame failed its CRC.
    pub const CRC: u8 = 4;
    /// A frame was not valid COBS, too short, or too long.
    pub const FRAMING: u8 = 5;
    /// The UART overran or its receive buffer overflowed.
    pub const RX_OVERRUN: u8 = 6;
}

/// Who the board is: fixed at boot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BoardIdentity {
    /// Capabilities announced in every hello.
    pub caps: Capabilities,
    /// Boot counter (EEPROM on the real board).
    pub boot_count: u16,
    /// Reset cause bits of this boot.
    pub reset_cause: u8,
}

/// One reading of the board's inputs, taken when a sensor frame is due.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BoardSample {
    /// Raw ADC counts of the rangers.
    pub ranges: [u16; NUM_RANGERS],
    /// Cumulative encoder counts, left and right.
    pub encoders: [i32; 2],
}

/// The board-side protocol state machine.
#[derive(Clone, Debug)]
pub struct Board {
    id: BoardIdentity,
    rx: Deframer,
    out: Vec<u8>,
    session: bool,
    last_host_us: u64,
    last_cmd_us: u64,
    setpoints: [i16; 2],
    watchdog_stop: bool,
    applied_cmd_seq: u32,
    seq: u32,
    next_frame_us: u64,
    next_beacon_us: u64,
    next_status_us: u64,
    status_requested: bool,
    counters: StatusMsg,
}

impl Board {
    /// A freshly booted board. The first [`step`](Board::step) sends a delimiter and a beacon.
    pub fn new(id: BoardIdentity) -> Self {
        Board {
            id,
            rx: Deframer::new(),
            out: vec![0],
            session: false,
            last_host_us: 0,
            last_cmd_us: 0,
            setpoints: [0, 0],
            watchdog_stop: false,
            applied_cmd_seq: 0,
            seq: 0,
            next_frame_us: 0,
            next_beacon_us: 0,
            next_status_us: 0,
            status_requested: false,
            counters: StatusMsg {
                boot_count: id.boot_count,
                reset_cause: id.reset_cause,
                ..StatusMsg::default()
            },
        }
    }

    fn period_us(&self) -> u64 {
        u64::from(self.id.caps.frame_period_ms.max(1)) * 1000
    }

    fn hello(&mut self, reason: HelloReason) {
        let msg = Message::Hello(Hello {
            version: PROTOCOL_VERSION,
            reason,
            caps: self.id.caps,
            boot_count: self.id.boot_count,
            reset_cause: self.id.reset_cause,
        });
        encode_frame(&msg, &mut self.out);
    }

    fn stop_motors(&mut self) {
        self.setpoints = [0, 0];
    }

    /// Bytes from the host arrived at `now_us`.
    pub fn receive(&mut self, now_us: u64, bytes: &[u8]) {
        for &b in bytes {
            match self.rx.push(b) {
                None => {}
                Some(Ok(msg)) => self.handle(now_us, msg),
                Some(Err(e)) => self.reject(e),
            }
        }
    }

    /// The UART reported an overrun or framing error (a virtual board may inject these).
    pub fn note_rx_overrun(&mut self) {
        self.counters.rx_overruns = self.counters.rx_overruns.wrapping_add(1);
        self.counters.last_error = error_code::RX_OVERRUN;
    }

    fn reject(&mut self, e: FrameError) {
        let c = &mut self.counters;
        match e {
            FrameError::Crc { .. } => {
                c.crc_errors = c.crc_errors.wrapping_add(1);
                c.last_error = error_code::CRC;
            }
            FrameError::Payload(crate::message::PayloadError::UnknownType(_)) => {
                c.malformed = c.malformed.wrapping_add(1);
                c.last_error = error_code::UNKNOWN_TYPE;
            }
            FrameError::Payload(_) => {
                c.malformed = c.malformed.wrapping_add(1);
                c.last_error = error_code::BAD_LENGTH;
            }
            FrameError::Oversize | FrameError::Cobs | FrameError::TooShort(_) => {
                c.malformed = c.malformed.wrapping_add(1);
                c.last_error = error_code::FRAMING;
            }
        }
    }

    fn handle(&mut self, now_us: u64, msg: Message) {
        match msg {
            Message::Connect { version } if version == PROTOCOL_VERSION => {
                if !self.session {
                    self.session = true;
                    self.counters.sessions = self.counters.sessions.wrapping_add(1);
                    self.next_frame_us = now_us;
                    self.next_status_us = now_us;
                }
                self.last_host_us = now_us;
                self.hello(HelloReason::Accepted);
            }
            Message::Connect { .. } => {
                self.counters.last_error = error_code::VERSION_MISMATCH;
                self.hello(HelloReason::VersionRejected);
            }
            // Stop is honoured in every state: it can only make things safer.
            Message::Stop { seq } => {
                self.stop_motors();
                self.applied_cmd_seq = seq;
                if self.session {
                    self.last_host_us = now_us;
                }
            }
            Message::StatusRequest => {
                self.status_requested = true;
                if self.session {
                    self.last_host_us = now_us;
                }
            }
            // Without a session the host has not proven it speaks our version: ignore.
            Message::Motor(m) if self.session => {
                self.last_host_us = now_us;
                self.last_cmd_us = now_us;
                self.setpoints = [
                    m.wheels_permille[0].clamp(-1000, 1000),
                    m.wheels_permille[1].clamp(-1000, 1000),
                ];
                self.applied_cmd_seq = m.seq;
                self.watchdog_stop = false;
                self.counters.commands_received = self.counters.commands_received.wrapping_add(1);
            }
            Message::Heartbeat { .. } if self.session => self.last_host_us = now_us,
            // Board → host messages echoed back, or host messages outside a session.
            _ => {}
        }
    }

    /// Advance to `now_us`: run the watchdogs and emit whatever is due. `sample` is called only
    /// when a sensor frame is due.
    pub fn step(&mut self, now_us: u64, sample: impl FnOnce() -> BoardSample) {
        self.counters.uptime_ms = (now_us / 1000) as u32;
        let timeout_us = u64::from(self.id.caps.command_timeout_ms) * 1000;
        if self.setpoints != [0, 0] && now_us.saturating_sub(self.last_cmd_us) >= timeout_us {
            self.stop_motors();
            self.watchdog_stop = true;
            self.counters.watchdog_stops = self.counters.watchdog_stops.wrapping_add(1);
        }
        let session_us = u64::from(self.id.caps.session_timeout_ms) * 1000;
        if self.session && now_us.saturating_sub(self.last_host_us) >= session_us {
            self.session = false;
            self.stop_motors();
            self.next_beacon_us = now_us;
        }
        if !self.session {
            if now_us >= self.next_beacon_us {
                self.hello(HelloReason::Beacon);
                self.next_beacon_us = now_us + BEACON_PERIOD_US;
            }
        } else {
            if now_us >= self.next_frame_us {
                let s = sample();
                let mut flags = 0;
                if self.setpoints != [0, 0] {
                    flags |= FLAG_MOTORS_ACTIVE;
                }
                if self.watchdog_stop {
                    flags |= FLAG_WATCHDOG_STOP;
                }
                let msg = Message::Sensor(SensorMsg {
                    frame: SensorFrame {
                        seq: self.seq,
                        board_time_us: now_us,
                        ranges: s.ranges,
                        encoders: s.encoders,
                    },
                    applied_cmd_seq: self.applied_cmd_seq,
                    flags,
                });
                encode_frame(&msg, &mut self.out);
                self.seq = self.seq.wrapping_add(1);
                self.counters.frames_sent = self.counters.frames_sent.wrapping_add(1);
                let period = self.period_us();
                self.next_frame_us += period;
                if self.next_frame_us <= now_us {
                    // Fell behind (a stalled caller): resume the schedule, never burst.
                    self.next_frame_us = now_us + period;
                }
            }
            if now_us >= self.next_status_us {
                self.status_requested = true;
                self.next_status_us = now_us + STATUS_PERIOD_US;
            }
        }
        if self.status_requested {
            self.status_requested = false;
            encode_frame(&Message::Status(self.counters), &mut self.out);
        }
    }

    /// Bytes to send to the host, in order; the internal buffer is emptied.
    pub fn take_output(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.out)
    }

    /// Current motor set-points, permille (0 when stopped by a watchdog, a Stop, or no session).
    pub fn motors_permille(&self) -> [i16; 2] {
        self.setpoints
    }

    /// Whether a host session is open.
    pub fn in_session(&self) -> bool {
        self.session
    }

    /// When the next sensor frame is due, µs since boot (`None` outside a session). A virtual
    /// board running on simulated time jumps its clock here.
    pub fn next_frame_due_us(&self) -> Option<u64> {
        self.session.then_some(self.next_frame_us)
    }

    /// Counters since boot.
    pub fn counters(&self) -> &StatusMsg {
        &self.counters
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::frame_bytes;
    use crate::message::MotorMsg;

    fn board() -> Board {
        Board::new(BoardIdentity {
            caps: Capabilities::REFERENCE,
            boot_count: 3,
            reset_cause: 1,
        })
    }

    fn decode(bytes: &[u8]) -> Vec<Message> {
        let mut d = Deframer::new();
        let mut v = Vec::new();
        d.push_all(bytes, |r| v.push(r.unwrap()));
        v
    }

    #[test]
    fn beacons_until_connect_then_streams_every_20_ms() {
        let mut b = board();
        for t in (0..1_000_000).step_by(1000) {
            b.step(t, BoardSample::default);
        }
        let out = decode(&b.take_output());
        assert_eq!(out.len(), 2, "beacons at 0 and 500 ms: {out:?}");
        b.receive(1_000_000, &frame_bytes(&Message::Connect { version: 1 }));
        for t in (1_000_000..1_100_000).step_by(1000) {
            b.step(t, BoardSample::default);
        }
        let out = decode(&b.take_output());
        let sensors: Vec<_> = out
            .iter()
            .filter_map(|m| match m {
                Message::Sensor(s) => Some(s.frame),
                _ => None,
            })
            .collect();
        assert!(matches!(
            out[0],
            Message::Hello(Hello {
                reason: HelloReason::Accepted,
                ..
            })
        ));
        assert_eq!(sensors.len(), 5);
        assert_eq!(sensors[4].board_time_us - sensors[0].board_time_us, 80_000);
        assert_eq!(sensors[4].seq, 4);
    }

    #[test]
    fn motor_watchdog_stops_200_ms_after_last_command() {
        let mut b = board();
        b.receive(0, &frame_bytes(&Message::Connect { version: 1 }));
        let cmd = Message::Motor(MotorMsg {
            seq: 1,
            wheels_permille: [500, -2000],
        });
        b.receive(10_000, &frame_bytes(&cmd));
        assert_eq!(b.motors_permille(), [500, -1000]);
        let mut stopped_at = None;
        for t in (10_000..400_000).step_by(1000) {
            // Heartbeats keep the session but must not feed the motor watchdog.
            b.receive(t, &frame_bytes(&Message::Heartbeat { seq: 0 }));
            b.step(t, BoardSample::default);
            if stopped_at.is_none() && b.motors_permille() == [0, 0] {
                stopped_at = Some(t);
            }
        }
        assert_eq!(stopped_at, Some(210_000));
        assert_eq!(b.counters().watchdog_stops, 1);
        assert!(b.in_session());
    }

    #[test]
    fn other_version_is_rejected_and_commands_outside_a_session_ignored() {
        let mut b = board();
        b.take_output();
        b.receive(0, &frame_bytes(&Message::Connect { version: 9 }));
        b.receive(
            0,
            &frame_bytes(&Message::Motor(MotorMsg {
                seq: 1,
                wheels_permille: [100, 100],
            })),
        );
        b.step(0, BoardSample::default);
        assert_eq!(b.motors_permille(), [0, 0]);
        let out = decode(&b.take_output());
        assert!(matches!(
            out[0],
            Message::Hello(Hello {
                reason: HelloReason::VersionRejected,
                ..
            })
        ));
        assert_eq!(b.counters().last_error, error_code::VERSION_MISMATCH);
    }

    #[test]
    fn session_times_out_after_a_second_of_silence_and_stops_motors() {
        let mut b = board();
        b.receive(0, &frame_bytes(&Message::Connect { version: 1 }));
        for t in (0..2_000_000).step_by(1000) {
            if t < 150_000 && t % 50_000 == 0 {
                b.receive(
                    t,
                    &frame_bytes(&Message::Motor(MotorMsg {
                        seq: 1,
                        wheels_permille: [100, 100],
                    })),
                );
            }
            b.step(t, BoardSample::default);
        }
        assert!(!b.in_session());
        assert_eq!(b.motors_permille(), [0, 0]);
    }
}
