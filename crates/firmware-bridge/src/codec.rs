//! Framing of the board protocol (PROTOCOL.md §2–3): `COBS(type ‖ payload ‖ CRC-32 LE) ‖ 0x00`.
//!
//! The 0x00 delimiter lets a receiver resynchronise at the next frame after any corruption; the
//! CRC-32 (ISO-HDLC, the zlib/Ethernet one) rejects corrupted frames. [`Deframer`] is the streaming
//! receiver: it never panics and never allocates, whatever bytes it is fed.

use crate::message::{Message, PayloadError};

/// CRC-32/ISO-HDLC: poly 0x04C11DB7 reflected (0xEDB88320), init 0xFFFFFFFF, xorout 0xFFFFFFFF.
/// Check value over the ASCII bytes `123456789`: 0xCBF43926.
pub const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// Largest number of stuffed bytes between two delimiters a receiver accepts. The longest message
/// (a sensor frame) is 40 bytes before stuffing, 41 after; anything longer is garbage.
pub const MAX_ENCODED_FRAME: usize = 64;

/// Largest unstuffed frame (type + payload + CRC).
pub const MAX_DECODED_FRAME: usize = MAX_ENCODED_FRAME;

/// CRC-32 of `bytes` (see [`CRC`]).
pub fn crc32(bytes: &[u8]) -> u32 {
    CRC.checksum(bytes)
}

/// Append one complete frame carrying `msg` to `out`: stuffed body and CRC, then the 0x00 delimiter.
pub fn encode_frame(msg: &Message, out: &mut Vec<u8>) {
    let mut body = Vec::with_capacity(48);
    msg.write_body(&mut body);
    let crc = crc32(&body);
    body.extend_from_slice(&crc.to_le_bytes());
    let start = out.len();
    out.resize(start + cobs::max_encoding_length(body.len()), 0);
    // The destination was sized with the crate's own bound, so this cannot fail; fall back to
    // dropping the frame rather than panicking if it ever did.
    match cobs::try_encode(&body, &mut out[start..]) {
        Ok(n) => {
            out.truncate(start + n);
            out.push(0);
        }
        Err(_) => out.truncate(start),
    }
}

/// A complete frame as bytes (convenience for tests and tools).
pub fn frame_bytes(msg: &Message) -> Vec<u8> {
    let mut v = Vec::new();
    encode_frame(msg, &mut v);
    v
}

/// Why a delimited frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// More than [`MAX_ENCODED_FRAME`] bytes arrived without a delimiter.
    #[error("frame longer than {MAX_ENCODED_FRAME} bytes before its delimiter")]
    Oversize,
    /// The bytes are not valid COBS.
    #[error("invalid COBS stuffing")]
    Cobs,
    /// Fewer bytes than a type byte plus a CRC.
    #[error("frame of {0} bytes is too short for type and CRC")]
    TooShort(usize),
    /// The CRC does not match: the frame was corrupted.
    #[error("CRC mismatch: frame says 0x{stated:08x}, bytes give 0x{computed:08x}")]
    Crc {
        /// CRC carried by the frame.
        stated: u32,
        /// CRC computed over the received bytes.
        computed: u32,
    },
    /// CRC good, but the message itself is not one we understand.
    #[error("bad message: {0}")]
    Payload(#[from] PayloadError),
}

impl FrameError {
    /// True for a CRC rejection (counted separately from other malformed frames).
    pub fn is_crc(&self) -> bool {
        matches!(self, FrameError::Crc { .. })
    }
}

/// Decode one delimited frame (the bytes between two 0x00, delimiter excluded).
pub fn decode_frame(stuffed: &[u8]) -> Result<Message, FrameError> {
    if stuffed.len() > MAX_ENCODED_FRAME {
        return Err(FrameError::Oversize);
    }
    let mut buf = [0u8; MAX_DECODED_FRAME];
    let n = match cobs::decode(stuffed, &mut buf) {
        Ok(report) if report.parsed_size() == stuffed.len() => report.frame_size(),
        _ => return Err(FrameError::Cobs),
    };
    let body = &buf[..n.min(buf.len())];
    if body.len() < 1 + 4 {
        return Err(FrameError::TooShort(body.len()));
    }
    let (data, crc_bytes) = body.split_at(body.len() - 4);
    let stated = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
    let computed = crc32(data);
    if stated != computed {
        return Err(FrameError::Crc { stated, computed });
    }
    Ok(Message::read_body(data)?)
}

/// Streaming receiver: feed it bytes one at a time, get a message or a rejection at each delimiter.
///
/// Invariants: holds at most [`MAX_ENCODED_FRAME`] bytes; after any delimiter it is back in its
/// initial state (this is the resynchronisation); empty frames (0x00 0x00) are ignored silently, so
/// a sender may prefix frames with a delimiter to flush a half-received frame.
#[derive(Clone, Debug)]
pub struct Deframer {
    buf: [u8; MAX_ENCODED_FRAME],
    len: usize,
    overflow: bool,
}

impl Default for Deframer {
    fn default() -> Self {
        Self::new()
    }
}

impl Deframer {
    /// An empty receiver.
    pub const fn new() -> Self {
        Deframer {
            buf: [0; MAX_ENCODED_FRAME],
            len: 0,
            overflow: false,
        }
    }

    /// Drop any half-received frame (e.g. after reopening the port).
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflow = false;
    }

    /// Bytes of the current, not yet delimited frame.
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Feed one byte. Returns `Some` at a delimiter that ends a non-empty frame.
    pub fn push(&mut self, byte: u8) -> Option<Result<Message, FrameError>> {
        if byte == 0 {
            let out = if self.overflow {
                Some(Err(FrameError::Oversize))
            } else if self.len == 0 {
                None
            } else {
                Some(decode_frame(&self.buf[..self.len]))
            };
            self.reset();
            return out;
        }
        if self.len < MAX_ENCODED_FRAME {
            self.buf[self.len] = byte;
            self.len += 1;
        } else {
            self.overflow = true;
        }
        None
    }

    /// Feed many bytes, calling `sink` for every frame outcome, in order.
    pub fn push_all(&mut self, bytes: &[u8], mut sink: impl FnMut(Result<Message, FrameError>)) {
        for &b in bytes {
            if let Some(r) = self.push(b) {
                sink(r);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::message::MotorMsg;

    #[test]
    fn crc_parameters_match_the_documented_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn documented_cobs_example_is_exact() {
        // PROTOCOL.md §3.3: Stop { seq: 1 }.
        let f = frame_bytes(&Message::Stop { seq: 1 });
        let body = [0x84, 0x01, 0x00, 0x00, 0x00];
        let crc = crc32(&body);
        assert_eq!(crc, 0x3AF8_862A, "update PROTOCOL.md §3.3 if this changes");
        let mut expected = vec![0x03, 0x84, 0x01, 0x01, 0x01, 0x05];
        expected.extend_from_slice(&crc.to_le_bytes());
        expected.push(0x00);
        assert_eq!(f, expected);
    }

    #[test]
    fn other_documented_wire_examples_are_exact() {
        // PROTOCOL.md §3.3.
        assert_eq!(
            frame_bytes(&Message::Connect { version: 1 }),
            [0x07, 0x81, 0x01, 0x63, 0x8b, 0x46, 0x14, 0x00]
        );
        assert_eq!(
            frame_bytes(&Message::Motor(MotorMsg {
                seq: 5,
                wheels_permille: [500, -250],
            })),
            [
                0x03, 0x82, 0x05, 0x01, 0x01, 0x09, 0xf4, 0x01, 0x06, 0xff, 0xcf, 0x91, 0xd4, 0x95,
                0x00
            ]
        );
    }

    #[test]
    fn frames_survive_a_stream_and_garbage_is_resynchronised() {
        let a = Message::Motor(MotorMsg {
            seq: 1,
            wheels_permille: [0, 0],
        });
        let b = Message::Heartbeat { seq: 0 };
        let mut stream = vec![0x55, 0x13, 0x37]; // garbage prefix, no delimiter
        stream.push(0);
        encode_frame(&a, &mut stream);
        stream.extend_from_slice(&[0xff; 100]); // oversize burst
        stream.push(0);
        encode_frame(&b, &mut stream);
        let mut d = Deframer::new();
        let mut out = Vec::new();
        d.push_all(&stream, |r| out.push(r));
        assert!(out[0].is_err());
        assert_eq!(out[1], Ok(a));
        assert_eq!(out[2], Err(FrameError::Oversize));
        assert_eq!(out[3], Ok(b));
        assert_eq!(out.len(), 4);
    }

    #[test]
    fn a_single_bit_flip_is_always_rejected() {
        let f = frame_bytes(&Message::Motor(MotorMsg {
            seq: 0xdead_beef,
            wheels_permille: [-500, 250],
        }));
        for i in 0..f.len() - 1 {
            for bit in 0..8 {
                let mut g = f.clone();
                g[i] ^= 1 << bit;
                let mut d = Deframer::new();
                let mut got = Vec::new();
                d.push_all(&g, |r| got.push(r));
                assert!(
                    got.iter().all(|r| r.is_err()),
                    "byte {i} bit {bit}: {got:?}"
                );
            }
        }
    }
}
