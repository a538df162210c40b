//! The messages of the board protocol and their fixed little-endian payload layouts
//! (PROTOCOL.md §4). Pure data: framing and checksums live in [`crate::codec`].
//!
//! Every layout here is mirrored byte for byte by `firmware/src/protocol.h`; the tests in this module
//! pin the offsets so a change on one side cannot slip through unnoticed.

use hal::{MotorCommand, SensorFrame, NUM_RANGERS};

/// Protocol version spoken by this crate. Any change to a layout or a rule bumps it (PROTOCOL.md §7).
pub const PROTOCOL_VERSION: u8 = 1;

/// Message type codes (first byte of every decoded frame). Board → host codes have the high bit
/// clear, host → board codes have it set.
pub mod msg_type {
    /// Board → host: identity, protocol version and capabilities.
    pub const HELLO: u8 = 0x01;
    /// Board → host: one sensor sample.
    pub const SENSOR: u8 = 0x02;
    /// Board → host: counters and reset cause.
    pub const STATUS: u8 = 0x03;
    /// Host → board: open a session (the host's hello).
    pub const CONNECT: u8 = 0x81;
    /// Host → board: wheel set-points.
    pub const MOTOR: u8 = 0x82;
    /// Host → board: keep the session open (does *not* feed the motor watchdog).
    pub const HEARTBEAT: u8 = 0x83;
    /// Host → board: stop both motors now.
    pub const STOP: u8 = 0x84;
    /// Host → board: send a status message now.
    pub const STATUS_REQUEST: u8 = 0x85;
}

/// Payload lengths in bytes (without the type byte and the CRC).
pub mod payload_len {
    /// [`super::Hello`].
    pub const HELLO: usize = 19;
    /// [`super::SensorMsg`].
    pub const SENSOR: usize = 35;
    /// [`super::StatusMsg`].
    pub const STATUS: usize = 30;
    /// [`super::Message::Connect`] (at least this long; longer is accepted, PROTOCOL.md §7).
    pub const CONNECT: usize = 1;
    /// [`super::MotorMsg`].
    pub const MOTOR: usize = 8;
    /// [`super::Message::Heartbeat`].
    pub const HEARTBEAT: usize = 4;
    /// [`super::Message::Stop`].
    pub const STOP: usize = 4;
    /// [`super::Message::StatusRequest`].
    pub const STATUS_REQUEST: usize = 0;
}

/// Why the board sent a [`Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HelloReason {
    /// Periodic announcement while no session is open (every 500 ms).
    Beacon,
    /// Reply to a `Connect` of the same protocol version: the session is open, frames follow.
    Accepted,
    /// Reply to a `Connect` of another protocol version: no session.
    VersionRejected,
    /// A code this host does not know (kept so the decoder never fails on it).
    Unknown(u8),
}

impl HelloReason {
    fn to_wire(self) -> u8 {
        match self {
            HelloReason::Beacon => 0,
            HelloReason::Accepted => 1,
            HelloReason::VersionRejected => 2,
            HelloReason::Unknown(c) => c,
        }
    }
    fn from_wire(c: u8) -> Self {
        match c {
            0 => HelloReason::Beacon,
            1 => HelloReason::Accepted,
            2 => HelloReason::VersionRejected,
            c => HelloReason::Unknown(c),
        }
    }
}

/// What the board can do, announced in its [`Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Capabilities {
    /// Firmware version, `major << 8 | minor`.
    pub firmware_version: u16,
    /// Number of rangers sampled (the frame layout carries exactly five).
    pub num_rangers: u8,
    /// Number of wheel encoders (two).
    pub num_encoders: u8,
    /// ADC resolution in bits (10 on the ATmega64).
    pub adc_bits: u8,
    /// ADC reference voltage, millivolts (AVCC = 5000).
    pub adc_ref_mv: u16,
    /// Encoder counts per wheel revolution, after quadrature decoding.
    pub counts_per_rev: u16,
    /// Sensor frame period, milliseconds (20).
    pub frame_period_ms: u8,
    /// Motor command watchdog, milliseconds (200).
    pub command_timeout_ms: u16,
    /// Session timeout: the board ends a session after this long without a valid host frame.
    pub session_timeout_ms: u16,
}

impl Capabilities {
    /// The reference firmware's capabilities (firmware/src/config.h).
    pub const REFERENCE: Capabilities = Capabilities {
        firmware_version: 0x0100,
        num_rangers: NUM_RANGERS as u8,
        num_encoders: 2,
        adc_bits: 10,
        adc_ref_mv: 5000,
        counts_per_rev: 256,
        frame_period_ms: 20,
        command_timeout_ms: 200,
        session_timeout_ms: 1000,
    };
}

/// Bits of the AVR reset cause register (`MCUCSR` on the ATmega64), as reported by the board.
pub mod reset_cause {
    /// Power-on reset.
    pub const POWER_ON: u8 = 1 << 0;
    /// External reset pin.
    pub const EXTERNAL: u8 = 1 << 1;
    /// Brown-out.
    pub const BROWN_OUT: u8 = 1 << 2;
    /// Hardware watchdog.
    pub const WATCHDOG: u8 = 1 << 3;
    /// JTAG reset.
    pub const JTAG: u8 = 1 << 4;
}

/// Board → host, type 0x01.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Hello {
    /// The board's protocol version. Byte 0 of the payload in every version, forever.
    pub version: u8,
    /// Why this hello was sent.
    pub reason: HelloReason,
    /// What the board can do.
    pub caps: Capabilities,
    /// Boot counter kept in EEPROM: changes exactly when the board restarted.
    pub boot_count: u16,
    /// Reset cause bits of the last reset (see [`reset_cause`]).
    pub reset_cause: u8,
}

/// Sensor frame flag: the motors are being driven (a command with a non-zero set-point is active).
pub const FLAG_MOTORS_ACTIVE: u8 = 1 << 0;
/// Sensor frame flag: the 200 ms command watchdog stopped the motors and no command came since.
pub const FLAG_WATCHDOG_STOP: u8 = 1 << 1;

/// Board → host, type 0x02: one sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SensorMsg {
    /// The sample itself, in `hal`'s terms.
    pub frame: SensorFrame,
    /// Sequence number of the last motor command the board applied (0: none yet).
    pub applied_cmd_seq: u32,
    /// [`FLAG_MOTORS_ACTIVE`], [`FLAG_WATCHDOG_STOP`].
    pub flags: u8,
}

/// Board → host, type 0x03: counters since boot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct StatusMsg {
    /// Milliseconds since boot.
    pub uptime_ms: u32,
    /// Sensor frames sent.
    pub frames_sent: u32,
    /// Valid motor commands received.
    pub commands_received: u32,
    /// Host frames rejected by their CRC.
    pub crc_errors: u32,
    /// Host frames rejected otherwise (COBS, length, unknown type, oversize).
    pub malformed: u32,
    /// UART receive errors (overrun, framing) and receive-buffer overflows.
    pub rx_overruns: u16,
    /// Times the command watchdog stopped the motors.
    pub watchdog_stops: u16,
    /// Sessions opened since boot.
    pub sessions: u16,
    /// Boot counter (as in [`Hello`]).
    pub boot_count: u16,
    /// Reset cause bits (as in [`Hello`]).
    pub reset_cause: u8,
    /// Last error code (PROTOCOL.md §4.3), 0 if none.
    pub last_error: u8,
}

/// Host → board, type 0x82.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MotorMsg {
    /// Host sequence number (echoed back as [`SensorMsg::applied_cmd_seq`]).
    pub seq: u32,
    /// Left and right set-points, permille of full speed, `-1000..=1000` (the board saturates).
    pub wheels_permille: [i16; 2],
}

/// One protocol message, either direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Message {
    /// Board → host 0x01.
    Hello(Hello),
    /// Board → host 0x01 from a board speaking another protocol version: only the frozen first
    /// payload byte is read (PROTOCOL.md §7).
    ForeignHello {
        /// The board's protocol version (≠ [`PROTOCOL_VERSION`]).
        version: u8,
    },
    /// Board → host 0x02.
    Sensor(SensorMsg),
    /// Board → host 0x03.
    Status(StatusMsg),
    /// Host → board 0x81: open a session speaking `version`.
    Connect {
        /// The host's protocol version.
        version: u8,
    },
    /// Host → board 0x82.
    Motor(MotorMsg),
    /// Host → board 0x83.
    Heartbeat {
        /// Host counter (informational).
        seq: u32,
    },
    /// Host → board 0x84.
    Stop {
        /// Host sequence number (also echoed as `applied_cmd_seq`).
        seq: u32,
    },
    /// Host → board 0x85.
    StatusRequest,
}

/// Why a checked, unstuffed frame did not decode into a [`Message`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PayloadError {
    /// The type byte is not one of [`msg_type`].
    #[error("unknown message type 0x{0:02x}")]
    UnknownType(u8),
    /// The payload length does not match the type's fixed layout.
    #[error("message type 0x{ty:02x}: payload is {got} bytes, expected {expected}")]
    BadLength {
        /// Message type.
        ty: u8,
        /// Payload length found.
        got: usize,
        /// Payload length the layout requires.
        expected: usize,
    },
    /// The frame has no type byte at all.
    #[error("empty message")]
    Empty,
}

/// Map a `hal` wheel set-point (fraction of full speed) to the wire's permille.
///
/// Saturates to `[-1, 1]` and rounds to the nearest permille; NaN maps to 0 (stop), the safe value.
pub fn wheel_to_permille(x: f32) -> i16 {
    if x.is_nan() {
        return 0;
    }
    // In range after the clamp, so the cast cannot saturate.
    (x.clamp(-1.0, 1.0) * 1000.0).round() as i16
}

/// Map a wire permille back to a fraction of full speed (board-side saturation included).
pub fn permille_to_wheel(p: i16) -> f32 {
    f32::from(p.clamp(-1000, 1000)) / 1000.0
}

impl MotorMsg {
    /// The wire form of a `hal` motor command.
    pub fn from_command(cmd: &MotorCommand) -> Self {
        MotorMsg {
            seq: cmd.seq,
            wheels_permille: [
                wheel_to_permille(cmd.wheels[0]),
                wheel_to_permille(cmd.wheels[1]),
            ],
        }
    }
    /// The `hal` form of this command (set-points saturated as the board does).
    pub fn to_command(&self) -> MotorCommand {
        MotorCommand {
            seq: self.seq,
            wheels: [
                permille_to_wheel(self.wheels_permille[0]),
                permille_to_wheel(self.wheels_permille[1]),
            ],
        }
    }
}

/// Little-endian cursor over a payload of already-checked length.
struct Reader<'a> {
    buf: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        // Lengths are checked by the caller before any read; a short buffer reads zeros rather than
        // panicking, so even a caller bug cannot turn bad input into a panic.
        if let Some(src) = self.buf.get(self.at..self.at + N) {
            out.copy_from_slice(src);
        }
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take())
    }
}

impl Message {
    /// The type code of this message.
    pub fn type_code(&self) -> u8 {
        match self {
            Message::Hello(_) | Message::ForeignHello { .. } => msg_type::HELLO,
            Message::Sensor(_) => msg_type::SENSOR,
            Message::Status(_) => msg_type::STATUS,
            Message::Connect { .. } => msg_type::CONNECT,
            Message::Motor(_) => msg_type::MOTOR,
            Message::Heartbeat { .. } => msg_type::HEARTBEAT,
            Message::Stop { .. } => msg_type::STOP,
            Message::StatusRequest => msg_type::STATUS_REQUEST,
        }
    }

    /// Append the type byte and the payload (no CRC, no stuffing) to `out`.
    pub fn write_body(&self, out: &mut Vec<u8>) {
        out.push(self.type_code());
        match self {
            Message::Hello(h) => {
                out.push(h.version);
                out.push(h.reason.to_wire());
                let c = &h.caps;
                out.extend_from_slice(&c.firmware_version.to_le_bytes());
                out.push(c.num_rangers);
                out.push(c.num_encoders);
                out.push(c.adc_bits);
                out.extend_from_slice(&c.adc_ref_mv.to_le_bytes());
                out.extend_from_slice(&c.counts_per_rev.to_le_bytes());
                out.push(c.frame_period_ms);
                out.extend_from_slice(&c.command_timeout_ms.to_le_bytes());
                out.extend_from_slice(&c.session_timeout_ms.to_le_bytes());
                out.extend_from_slice(&h.boot_count.to_le_bytes());
                out.push(h.reset_cause);
            }
            Message::Sensor(s) => {
                let f = &s.frame;
                out.extend_from_slice(&f.seq.to_le_bytes());
                out.extend_from_slice(&f.board_time_us.to_le_bytes());
                for r in f.ranges {
                    out.extend_from_slice(&r.to_le_bytes());
                }
                for e in f.encoders {
                    out.extend_from_slice(&e.to_le_bytes());
                }
                out.extend_from_slice(&s.applied_cmd_seq.to_le_bytes());
                out.push(s.flags);
            }
            Message::Status(s) => {
                for v in [
                    s.uptime_ms,
                    s.frames_sent,
                    s.commands_received,
                    s.crc_errors,
                    s.malformed,
                ] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                for v in [s.rx_overruns, s.watchdog_stops, s.sessions, s.boot_count] {
                    out.extend_from_slice(&v.to_le_bytes());
                }
                out.push(s.reset_cause);
                out.push(s.last_error);
            }
            Message::Connect { version } | Message::ForeignHello { version } => out.push(*version),
            Message::Motor(m) => {
                out.extend_from_slice(&m.seq.to_le_bytes());
                out.extend_from_slice(&m.wheels_permille[0].to_le_bytes());
                out.extend_from_slice(&m.wheels_permille[1].to_le_bytes());
            }
            Message::Heartbeat { seq } | Message::Stop { seq } => {
                out.extend_from_slice(&seq.to_le_bytes())
            }
            Message::StatusRequest => {}
        }
    }

    /// Decode a message from its type byte and payload (CRC already checked and removed).
    pub fn read_body(body: &[u8]) -> Result<Message, PayloadError> {
        let (&ty, payload) = body.split_first().ok_or(PayloadError::Empty)?;
        let exact = |expected: usize| {
            if payload.len() == expected {
                Ok(())
            } else {
                Err(PayloadError::BadLength {
                    ty,
                    got: payload.len(),
                    expected,
                })
            }
        };
        let mut r = Reader {
            buf: payload,
            at: 0,
        };
        let msg = match ty {
            msg_type::HELLO => {
                // Only byte 0 (the version) is frozen across versions: a hello of another version
                // decodes far enough to report the mismatch (PROTOCOL.md §7).
                if payload.is_empty() {
                    return Err(PayloadError::BadLength {
                        ty,
                        got: 0,
                        expected: payload_len::HELLO,
                    });
                }
                let version = r.u8();
                if version != PROTOCOL_VERSION {
                    return Ok(Message::ForeignHello { version });
                }
                exact(payload_len::HELLO)?;
                let reason = HelloReason::from_wire(r.u8());
                let caps = Capabilities {
                    firmware_version: r.u16(),
                    num_rangers: r.u8(),
                    num_encoders: r.u8(),
                    adc_bits: r.u8(),
                    adc_ref_mv: r.u16(),
                    counts_per_rev: r.u16(),
                    frame_period_ms: r.u8(),
                    command_timeout_ms: r.u16(),
                    session_timeout_ms: r.u16(),
                };
                Message::Hello(Hello {
                    version,
                    reason,
                    caps,
                    boot_count: r.u16(),
                    reset_cause: r.u8(),
                })
            }
            msg_type::SENSOR => {
                exact(payload_len::SENSOR)?;
                let seq = r.u32();
                let board_time_us = r.u64();
                let mut ranges = [0u16; NUM_RANGERS];
                for v in &mut ranges {
                    *v = r.u16();
                }
                let encoders = [r.i32(), r.i32()];
                Message::Sensor(SensorMsg {
                    frame: SensorFrame {
                        seq,
                        board_time_us,
                        ranges,
                        encoders,
                    },
                    applied_cmd_seq: r.u32(),
                    flags: r.u8(),
                })
            }
            msg_type::STATUS => {
                exact(payload_len::STATUS)?;
                Message::Status(StatusMsg {
                    uptime_ms: r.u32(),
                    frames_sent: r.u32(),
                    commands_received: r.u32(),
                    crc_errors: r.u32(),
                    malformed: r.u32(),
                    rx_overruns: r.u16(),
                    watchdog_stops: r.u16(),
                    sessions: r.u16(),
                    boot_count: r.u16(),
                    reset_cause: r.u8(),
                    last_error: r.u8(),
                })
            }
            msg_type::CONNECT => {
                if payload.len() < payload_len::CONNECT {
                    return Err(PayloadError::BadLength {
                        ty,
                        got: payload.len(),
                        expected: payload_len::CONNECT,
                    });
                }
                Message::Connect { version: r.u8() }
            }
            msg_type::MOTOR => {
                exact(payload_len::MOTOR)?;
                Message::Motor(MotorMsg {
                    seq: r.u32(),
                    wheels_permille: [r.i16(), r.i16()],
                })
            }
            msg_type::HEARTBEAT => {
                exact(payload_len::HEARTBEAT)?;
                Message::Heartbeat { seq: r.u32() }
            }
            msg_type::STOP => {
                exact(payload_len::STOP)?;
                Message::Stop { seq: r.u32() }
            }
            msg_type::STATUS_REQUEST => {
                exact(payload_len::STATUS_REQUEST)?;
                Message::StatusRequest
            }
            other => return Err(PayloadError::UnknownType(other)),
        };
        Ok(msg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body(m: &Message) -> Vec<u8> {
        let mut v = Vec::new();
        m.write_body(&mut v);
        v
    }

    pub(crate) fn samples() -> Vec<Message> {
        vec![
            Message::Hello(Hello {
                version: PROTOCOL_VERSION,
                reason: HelloReason::Accepted,
                caps: Capabilities::REFERENCE,
                boot_count: 7,
                reset_cause: reset_cause::POWER_ON,
            }),
            Message::Sensor(SensorMsg {
                frame: SensorFrame {
                    seq: 0x0403_0201,
                    board_time_us: 0x0c0b_0a09_0807_0605,
                    ranges: [1, 2, 3, 1023, 0],
                    encoders: [-1, i32::MAX],
                },
                applied_cmd_seq: 9,
                flags: FLAG_MOTORS_ACTIVE,
            }),
            Message::Status(StatusMsg {
                uptime_ms: 1,
                frames_sent: 2,
                commands_received: 3,
                crc_errors: 4,
                malformed: 5,
                rx_overruns: 6,
                watchdog_stops: 7,
                sessions: 8,
                boot_count: 9,
                reset_cause: 10,
                last_error: 11,
            }),
            Message::Connect {
                version: PROTOCOL_VERSION,
            },
            Message::Motor(MotorMsg {
                seq: 5,
                wheels_permille: [-1000, 1000],
            }),
            Message::Heartbeat { seq: 1 },
            Message::Stop { seq: 2 },
            Message::StatusRequest,
        ]
    }

    #[test]
    fn every_message_round_trips_with_its_fixed_length() {
        for m in samples() {
            let b = body(&m);
            let expected = match m {
                Message::Hello(_) => payload_len::HELLO,
                Message::Sensor(_) => payload_len::SENSOR,
                Message::Status(_) => payload_len::STATUS,
                Message::Connect { .. } => payload_len::CONNECT,
                Message::Motor(_) => payload_len::MOTOR,
                Message::Heartbeat { .. } => payload_len::HEARTBEAT,
                Message::Stop { .. } => payload_len::STOP,
                Message::StatusRequest => payload_len::STATUS_REQUEST,
                Message::ForeignHello { .. } => unreachable!("not in samples"),
            };
            assert_eq!(b.len(), 1 + expected, "{m:?}");
            assert_eq!(Message::read_body(&b), Ok(m));
        }
    }

    #[test]
    fn sensor_layout_matches_protocol_md_table() {
        let m = samples()[1];
        let b = body(&m);
        assert_eq!(b[0], 0x02);
        assert_eq!(&b[1..5], &[0x01, 0x02, 0x03, 0x04]); // seq @0
        assert_eq!(&b[5..13], &[5, 6, 7, 8, 9, 10, 11, 12]); // board_time_us @4
        assert_eq!(&b[13..15], &[1, 0]); // range 0 @12
        assert_eq!(&b[19..21], &[0xff, 0x03]); // range 3 @18
        assert_eq!(&b[23..27], &[0xff; 4]); // encoder 0 = -1 @22
        assert_eq!(&b[27..31], &[0xff, 0xff, 0xff, 0x7f]); // encoder 1 @26
        assert_eq!(&b[31..35], &[9, 0, 0, 0]); // applied_cmd_seq @30
        assert_eq!(b[35], FLAG_MOTORS_ACTIVE); // flags @34
    }

    #[test]
    fn wrong_lengths_and_types_are_typed_errors() {
        assert_eq!(Message::read_body(&[]), Err(PayloadError::Empty));
        assert_eq!(
            Message::read_body(&[0x7f]),
            Err(PayloadError::UnknownType(0x7f))
        );
        assert!(matches!(
            Message::read_body(&[msg_type::MOTOR, 1, 2, 3]),
            Err(PayloadError::BadLength { got: 3, .. })
        ));
    }

    #[test]
    fn hello_of_another_version_still_reports_its_version() {
        let m = Message::read_body(&[msg_type::HELLO, 2, 0xaa]).unwrap();
        assert_eq!(m, Message::ForeignHello { version: 2 });
    }

    #[test]
    fn permille_mapping_saturates_rounds_and_stops_on_nan() {
        assert_eq!(wheel_to_permille(0.0), 0);
        assert_eq!(wheel_to_permille(1.0), 1000);
        assert_eq!(wheel_to_permille(-1.0), -1000);
        assert_eq!(wheel_to_permille(7.5), 1000);
        assert_eq!(wheel_to_permille(f32::NEG_INFINITY), -1000);
        assert_eq!(wheel_to_permille(f32::NAN), 0);
        assert_eq!(wheel_to_permille(0.0004), 0);
        assert_eq!(wheel_to_permille(0.0006), 1);
        assert_eq!(wheel_to_permille(-0.2345), -235);
        // Round trip is within half a permille for every in-range value.
        let mut x = -1.0f32;
        while x <= 1.0 {
            let back = permille_to_wheel(wheel_to_permille(x));
            assert!((back - x).abs() <= 0.0005 + 1e-6, "{x} -> {back}");
            x += 0.000_37;
        }
        assert_eq!(permille_to_wheel(i16::MAX), 1.0);
        assert_eq!(permille_to_wheel(i16::MIN), -1.0);
    }
}
