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
        // Eight bytes at a time (`==` on arrays calls `memcmp`, slow for these short texts).
        let mut i = 0;
        while i + 8 <= N {
            let word = |b: &[u8; N]| u64::from_le_bytes(b[i..i + 8].try_into().unwrap_or([0; 8]));
            if word(here) != word(lit) {
                return None;
            }
            i += 8;
        }
        while i < N {
            if here[i] != lit[i] {
                return None;
            }
            i += 1;
        }
        self.pos = end;
        Some(())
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
        // One pass: accumulate while scanning (at most 19 digits cannot overflow).
        let start = self.pos;
        let mut v: u64 = 0;
        while let Some(&c) = self.s.get(self.pos) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            v = v.wrapping_mul(10).wrapping_add(u64::from(d));
            self.pos += 1;
        }
        let n = self.pos - start;
        if n == 0 || (n > 1 && self.s[start] == b'0') {
            return None;
        }
        if n < 20 {
            Some(v)
        } else {
            self.s[start..self.pos].iter().try_fold(0u64, |acc, &c| {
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
        let negative = self.literal(b"-").is_some();
        let int = self.digits();
        if int.is_empty() || (int.len() > 1 && int[0] == b'0') {
            return None;
        }
        let frac = if self.literal(b".").is_some() {
            let f = self.digits();
            if f.is_empty() {
                return None;
            }
            f
        } else {
            &[]
        };
        let mut exp: i64 = 0;
        let mut exp_ok = true;
        if matches!(self.s.get(self.pos), Some(b'e' | b'E')) {
            self.pos += 1;
            let sign = match self.s.get(self.pos) {
                Some(b'-') => {
                    self.pos += 1;
                    -1
                }
                Some(b'+') => {
                    self.pos += 1;
                    1
                }
                _ => 1,
            };
            let e = self.digits();
            if e.is_empty() {
                return None;
            }
            exp_ok = e.len() <= 4;
            exp = sign
                * e.iter()
                    .take(4)
                    .fold(0i64, |a, &c| a * 10 + i64::from(c - b'0'));
        }
        if exp_ok {
            if let Some(v) = fast_f32(negative, int, frac, exp) {
                return Some(v);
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

/// Powers of ten exact in `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `±int.frac × 10^exp` (decimal digits) correctly rounded to `f32`, when that is quick to get
/// exactly; `None` otherwise (the caller parses the text).
///
/// Why it is exact: with at most 15 significant digits and `|e| ≤ 22` the value `m · 10^e` is
/// one correctly rounded `f64` operation on exact operands (Clinger's fast path), so
/// `v = RN64(d)`. Every `f32` and every midpoint between two normal `f32`s is an `f64`, and
/// rounding is monotone, so unless `v` *is* such a midpoint, `d` and `v` lie on the same side of
/// every midpoint and round to the same `f32`. Midpoints, subnormal and out-of-range values go
/// to the slow path.
#[inline]
fn fast_f32(negative: bool, int: &[u8], frac: &[u8], exp: i64) -> Option<f32> {
    let mut m: u64 = 0;
    let mut digits = 0usize;
    for &c in int.iter().chain(frac) {
        if m == 0 && c == b'0' {
            continue;
        }
        digits += 1;
        if digits > 15 {
            return None;
        }
        m = m * 10 + u64::from(c - b'0');
    }
    let e = exp - frac.len() as i64;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&e) {
        m as f64 * POW10[e as usize]
    } else if (-22..0).contains(&e) {
        m as f64 / POW10[(-e) as usize]
    } else {
        return None;
    };
    if v != 0.0 {
        if !(f64::from(f32::MIN_POSITIVE)..=f64::from(f32::MAX)).contains(&v) {
            return None;
        }
        // A midpoint between two f32s: the 29 fraction bits below f32's are 1000…0.
        if v.to_bits() & ((1 << 29) - 1) == 1 << 28 {
            return None;
        }
    }
    let f = v as f32;
    Some(if negative { -f } else { f })
}

/// A raw sensor frame in the recorder's compact JSON form,
/// `{"seq":…,"board_time_us":…,"ranges":[…×5],"encoders":[…,…]}`, exactly as serde_json reads
/// it; `None` for any other text (give it to serde_json then).
pub fn sensor_frame(data: &[u8]) -> Option<SensorFrame> {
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

/// A motor command in the recorder's compact JSON form, `{"seq":…,"wheels":[…,…]}`, exactly as
/// serde_json (`float_roundtrip`) reads it; `None` for any other text (give it to serde_json
/// then).
pub fn motor_command(data: &[u8]) -> Option<MotorCommand> {
    let mut t = Text { s: data, pos: 0 };
    let seq = command_seq(&mut t)?;
    let wheels = command_wheels(&mut t)?;
    Some(MotorCommand { seq, wheels })
}

/// A command's text up to its wheels: `{"seq":N,"wheels":[`; the sequence number.
fn command_seq(t: &mut Text) -> Option<u32> {
    t.literal(b"{\"seq\":")?;
    let seq = u32::try_from(t.unsigned()?).ok()?;
    t.literal(b",\"wheels\":[")?;
    Some(seq)
}

/// The rest of a command's text: `L,R]}` and the end; the two wheels.
fn command_wheels(t: &mut Text) -> Option<[f32; 2]> {
    let left = t.float()?;
    t.literal(b",")?;
    let right = t.float()?;
    t.literal(b"]}")?;
    t.end()?;
    Some([left, right])
}

/// Reads a run of motor commands as [`motor_command`] does, faster when (as usual: a wall
/// follower holds its set-points for many frames) a command's wheels are written exactly as the
/// previous one's: their text is compared with that one's instead of being parsed again.
///
/// Invariant: [`Self::read`] gives what [`motor_command`] gives, whatever came before. The
/// wheels' text (from the `[` to the end) is remembered only when it parsed completely, and it
/// parses on its own (nothing before the `[` changes how it reads), so equal text reads the
/// same.
#[derive(Clone, Debug, Default)]
pub struct MotorCommandReader {
    /// The last wheels' text that parsed, and what it gave.
    text: Vec<u8>,
    wheels: [f32; 2],
}

impl MotorCommandReader {
    /// A reader that remembers nothing yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The command in `data` (recorder's compact form); `None` for any other text, as
    /// [`motor_command`].
    #[inline]
    pub fn read(&mut self, data: &[u8]) -> Option<MotorCommand> {
        let mut t = Text { s: data, pos: 0 };
        let seq = command_seq(&mut t)?;
        let rest = &data[t.pos..];
        if !self.text.is_empty() && rest == self.text.as_slice() {
            return Some(MotorCommand {
                seq,
                wheels: self.wheels,
            });
        }
        let wheels = command_wheels(&mut t)?;
        self.text.clear();
        self.text.extend_from_slice(rest);
        self.wheels = wheels;
        Some(MotorCommand {
            seq,
            wheels: self.wheels,
        })
    }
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

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        // Invariant: integers read as `str::parse` reads their digits, whatever follows them
        // and wherever the text ends (JSON's rules: no leading zeros).
        #[test]
        fn integers_read_as_digit_by_digit(
            digits in "[0-9]{0,22}", tail in proptest::collection::vec(any::<u8>(), 0..10),
        ) {
            let mut text = digits.clone().into_bytes();
            text.extend_from_slice(&tail);
            let n = text.iter().take_while(|c| c.is_ascii_digit()).count();
            let want = std::str::from_utf8(&text[..n])
                .ok()
                .filter(|d| !(d.is_empty() || d.len() > 1 && d.starts_with('0')))
                .and_then(|d| d.parse::<u64>().ok());
            let mut t = Text { s: &text, pos: 0 };
            let got = t.unsigned();
            prop_assert_eq!(got, want, "{:?}", String::from_utf8_lossy(&text));
            if got.is_some() {
                prop_assert_eq!(t.pos, n);
            }
        }

        // Invariant: a command reader reads each of a run of texts as `motor_command` does,
        // whatever it read before (runs of repeated, changed, mangled and foreign texts).
        #[test]
        fn a_command_reader_reads_as_motor_command(
            steps in proptest::collection::vec(
                (any::<u32>(), 0usize..4, any::<usize>(), number_byte(), any::<u8>(), 0u8..4),
                1..40,
            ),
        ) {
            let wheels = [[0.6009793f32, 0.59902066], [-0.3, 0.3], [0.0, -0.0], [1e-7, 1.0]];
            let mut reader = MotorCommandReader::new();
            for (seq, w, at, byte, how, kind) in steps {
                let c = MotorCommand { seq, wheels: wheels[w] };
                let text = serde_json::to_vec(&c).unwrap();
                let text = match kind {
                    // Mostly the recorder's own text; sometimes mangled, sometimes other JSON
                    // of the same command.
                    0 | 1 => text,
                    2 => mangle(&text, at, byte, how),
                    _ => {
                        let s = String::from_utf8(text).unwrap();
                        s.replacen(',', ", ", 1).into_bytes()
                    }
                };
                let want = motor_command(&text);
                let got = reader.read(&text);
                prop_assert_eq!(got.map(|c| command_bits(&c)), want.map(|c| command_bits(&c)));
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]

        // Invariant: the fast path of `float` gives the correctly rounded f32 (what `str::parse`
        // gives) of any decimal, including midpoints, the f32 subnormal range and beyond.
        #[test]
        fn floats_are_correctly_rounded(
            negative in any::<bool>(), digits in "[1-9][0-9]{0,17}", point in 0usize..19,
            exp in -50i32..50, near in any::<u32>(), halfway in any::<bool>(),
        ) {
            let point = point.min(digits.len() - 1);
            let (int, frac) = digits.split_at(digits.len() - point);
            let sign = if negative { "-" } else { "" };
            let dot = if frac.is_empty() { String::new() } else { format!(".{frac}") };
            let text = format!("{sign}{int}{dot}e{exp}");
            let mut t = Text { s: text.as_bytes(), pos: 0 };
            let want: f32 = text.parse().unwrap();
            let got = t.float();
            if want.is_finite() {
                prop_assert_eq!(got.map(f32::to_bits), Some(want.to_bits()), "{}", text);
            } else {
                prop_assert_eq!(got, None);
            }
            // The exact midpoint next to an f32, written out in full (17 significant digits
            // are not always enough, so it is the f64 midpoint's shortest text, or that
            // value nudged by one f64 ulp).
            let a = f32::from_bits(near % 0x7f00_0000);
            let b = f32::from_bits(near % 0x7f00_0000 + 1);
            let mid = (f64::from(a) + f64::from(b)) / 2.0;
            let mid = if halfway { mid } else { f64::from_bits(mid.to_bits() + 1) };
            let text = format!("{mid:e}");
            let mut t = Text { s: text.as_bytes(), pos: 0 };
            let want: f32 = text.parse().unwrap();
            prop_assert_eq!(t.float().map(f32::to_bits), Some(want.to_bits()), "{}", text);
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
