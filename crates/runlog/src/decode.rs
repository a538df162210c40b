//! Fast reading of the two messages a replay reads tens of thousands of: raw frames and motor
//! commands, in exactly the compact form the recorder writes (`encode`).
//!
//! Each function accepts only that form — the fields in order, no spaces, numbers as JSON
//! writes them (no leading zeros) — and returns `None` for anything else, which the caller then
//! gives to serde_json. On the text it accepts it gives exactly serde_json's value (an `f32` is
//! the decimal correctly rounded to `f32`, as serde_json with `float_roundtrip` reads it), so a
//! log reads the same either way; the tests check both on random and mangled text.

use hal::{MotorCommand, SensorFrame};

/// A cursor over the text.
struct Text<'a> {
    s: &'a [u8],
    pos: usize,
}

impl<'a> Text<'a> {
    /// Consume `lit` (a fixed-size compare the compiler turns into a few integer compares).
    #[inline]
    fn literal<const N: usize>(&mut self, lit: &[u8; N]) -> Option<()> {
        let end = self.pos.checked_add(N)?;
        let here: &[u8; N] = self.s.get(self.pos..end)?.try_into().ok()?;
        (here == lit).then(|| self.pos = end)
    }

    #[inline]
    fn digits(&mut self) -> &'a [u8] {
        let start = self.pos;
        while self.s.get(self.pos).is_some_and(u8::is_ascii_digit) {
            self.pos += 1;
        }
        &self.s[start..self.pos]
    }

    /// A non-negative integer without leading zeros.
    #[inline]
    fn unsigned(&mut self) -> Option<u64> {
        let d = self.digits();
        if d.is_empty() || (d.len() > 1 && d[0] == b'0') {
            return None;
        }
        if d.len() < 20 {
            // At most 19 digits: below 10^19 < 2^64, no overflow.
            Some(
                d.iter()
                    .fold(0u64, |acc, &c| acc * 10 + u64::from(c - b'0')),
            )
        } else {
            d.iter().try_fold(0u64, |acc, &c| {
                acc.checked_mul(10)?.checked_add(u64::from(c - b'0'))
            })
        }
    }

    /// An integer in `i32` (no `-0`).
    #[inline]
    fn signed(&mut self) -> Option<i32> {
        if self.literal(b"-").is_some() {
            let v = self.unsigned().filter(|&v| v != 0)?;
            i32::try_from(-i64::try_from(v).ok()?).ok()
        } else {
            i32::try_from(self.unsigned()?).ok()
        }
    }

    /// A JSON number as `f32`: `-?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?`.
    fn float(&mut self) -> Option<f32> {
        let start = self.pos;
        let _ = self.literal(b"-");
        let int = self.digits();
        if int.is_empty() || (int.len() > 1 && int[0] == b'0') {
            return None;
        }
        if self.literal(b".").is_some() && self.digits().is_empty() {
            return None;
        }
        if matches!(self.s.get(self.pos), Some(b'e' | b'E')) {
            self.pos += 1;
            if matches!(self.s.get(self.pos), Some(b'+' | b'-')) {
                self.pos += 1;
            }
            if self.digits().is_empty() {
                return None;
            }
        }
        // ASCII by construction.
        let text = std::str::from_utf8(&self.s[start..self.pos]).ok()?;
        // Correctly rounded to f32, as serde_json (`float_roundtrip`) reads an f32 field; it
        // gives an error for numbers beyond f32's range.
        let v: f32 = text.parse().ok()?;
        v.is_finite().then_some(v)
    }

    fn end(&self) -> Option<()> {
        (self.pos == self.s.len()).then_some(())
    }
}

/// `{"seq":…,"board_time_us":…,"ranges":[…×5],"encoders":[…,…]}`.
pub(crate) fn sensor_frame(data: &[u8]) -> Option<SensorFrame> {
    let mut t = Text { s: data, pos: 0 };
    t.literal(b"{\"seq\":")?;
    let seq = u32::try_from(t.unsigned()?).ok()?;
    t.literal(b",\"board_time_us\":")?;
    let board_time_us = t.unsigned()?;
    t.literal(b",\"ranges\":[")?;
    let mut ranges = [0u16; hal::NUM_RANGERS];
    for (i, r) in ranges.iter_mut().enumerate() {
        if i > 0 {
            t.literal(b",")?;
        }
        *r = u16::try_from(t.unsigned()?).ok()?;
    }
    t.literal(b"],\"encoders\":[")?;
    let left = t.signed()?;
    t.literal(b",")?;
    let right = t.signed()?;
    t.literal(b"]}")?;
    t.end()?;
    Some(SensorFrame {
        seq,
        board_time_us,
        ranges,
        encoders: [left, right],
    })
}

/// `{"seq":…,"wheels":[…,…]}`.
pub(crate) fn motor_command(data: &[u8]) -> Option<MotorCommand> {
    let mut t = Text { s: data, pos: 0 };
    t.literal(b"{\"seq\":")?;
    let seq = u32::try_from(t.unsigned()?).ok()?;
    t.literal(b",\"wheels\":[")?;
    let left = t.float()?;
    t.literal(b",")?;
    let right = t.float()?;
    t.literal(b"]}")?;
    t.end()?;
    Some(MotorCommand {
        seq,
        wheels: [left, right],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn command_bits(c: &MotorCommand) -> (u32, [u32; 2]) {
        (c.seq, c.wheels.map(f32::to_bits))
    }

    /// serde_json's reading, for comparison.
    fn serde<T: serde::de::DeserializeOwned>(data: &[u8]) -> Option<T> {
        serde_json::from_slice(data).ok()
    }

    /// Mangle `text` at `at`: replace, insert or delete a byte.
    fn mangle(text: &[u8], at: usize, byte: u8, how: u8) -> Vec<u8> {
        let mut t = text.to_vec();
        let at = at % (t.len() + 1);
        match how % 3 {
            0 if at < t.len() => t[at] = byte,
            1 => t.insert(at, byte),
            _ if at < t.len() => {
                t.remove(at);
            }
            _ => t.push(byte),
        }
        t
    }

    /// Bytes that are likely to make a different valid number, or a broken one.
    fn number_byte() -> impl Strategy<Value = u8> {
        prop_oneof![
            b'0'..=b'9',
            Just(b'-'),
            Just(b'+'),
            Just(b'.'),
            Just(b'e'),
            Just(b'E'),
            Just(b','),
            Just(b' '),
            any::<u8>()
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        // Invariant: what the recorder writes reads back exactly.
        #[test]
        fn reads_what_the_encoder_writes(
            seq in any::<u32>(), t in any::<u64>(), ranges in any::<[u16; 5]>(),
            encoders in any::<[i32; 2]>(), l in any::<u32>(), r in any::<u32>(),
        ) {
            let f = SensorFrame { seq, board_time_us: t, ranges, encoders };
            prop_assert_eq!(sensor_frame(&serde_json::to_vec(&f).unwrap()), Some(f));
            let c = MotorCommand { seq, wheels: [f32::from_bits(l), f32::from_bits(r)] };
            prop_assume!(c.wheels.iter().all(|w| w.is_finite()));
            let back = motor_command(&serde_json::to_vec(&c).unwrap()).unwrap();
            prop_assert_eq!(command_bits(&back), command_bits(&c));
        }

        // Invariant: on any text, the fast path reads nothing or what serde_json reads.
        #[test]
        fn agrees_with_serde_json_on_mangled_text(
            seq in any::<u32>(), l in -2.0f32..2.0, at in any::<usize>(),
            byte in number_byte(), how in any::<u8>(), twice in any::<bool>(),
        ) {
            let f = SensorFrame { seq, board_time_us: 7, ranges: [0, 1, 99, 1000, 1023], encoders: [-5, 0] };
            let mut text = mangle(&serde_json::to_vec(&f).unwrap(), at, byte, how);
            if twice {
                text = mangle(&text, at / 3, byte, how / 3);
            }
            if let Some(fast) = sensor_frame(&text) {
                prop_assert_eq!(Some(fast), serde::<SensorFrame>(&text));
            }
            let c = MotorCommand { seq, wheels: [l, -1e-7] };
            let mut text = mangle(&serde_json::to_vec(&c).unwrap(), at, byte, how);
            if twice {
                text = mangle(&text, at / 3, byte, how / 3);
            }
            if let Some(fast) = motor_command(&text) {
                let slow = serde::<MotorCommand>(&text);
                prop_assert_eq!(Some(command_bits(&fast)), slow.as_ref().map(command_bits));
            }
        }
    }

    #[test]
    fn rejects_what_json_rejects() {
        for bad in [
            &br#"{"seq":01,"wheels":[0.5,0.5]}"#[..],
            br#"{"seq":1,"wheels":[.5,0.5]}"#,
            br#"{"seq":1,"wheels":[1.,0.5]}"#,
            br#"{"seq":1,"wheels":[1e,0.5]}"#,
            br#"{"seq":1,"wheels":[1e39,0.5]}"#,
            br#"{"seq":4294967296,"wheels":[0.5,0.5]}"#,
            br#"{"seq":1,"wheels":[0.5,0.5]} "#,
        ] {
            assert_eq!(motor_command(bad), None, "{}", String::from_utf8_lossy(bad));
        }
        let ok = br#"{"seq":1,"wheels":[-0.0,1E+2]}"#;
        let c = motor_command(ok).unwrap();
        assert_eq!(c.wheels[0].to_bits(), (-0.0f32).to_bits());
        assert_eq!(c.wheels[1], 100.0);
        let frame = br#"{"seq":1,"board_time_us":2,"ranges":[1,2,3,4,65536],"encoders":[0,0]}"#;
        assert_eq!(sensor_frame(frame), None);
        let frame = br#"{"seq":1,"board_time_us":2,"ranges":[1,2,3,4,5],"encoders":[-0,0]}"#;
        assert_eq!(sensor_frame(frame), None);
        let frame = br#"{"seq":1,"board_time_us":2,"ranges":[1,2,3,4,5],"encoders":[-2147483648,2147483647]}"#;
        assert_eq!(sensor_frame(frame).unwrap().encoders, [i32::MIN, i32::MAX]);
    }
}
