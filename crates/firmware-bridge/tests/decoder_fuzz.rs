//! The host decoder never panics and never accepts a corrupted frame: a seeded loop over
//! 1 000 000 short byte streams — random bytes, and valid encoded streams mutated by bit flips,
//! dropped and inserted bytes, garbage bursts and truncation.
//!
//! Invariants checked on every stream:
//! - the deframer returns (no panic, no unbounded buffering: `pending() <= MAX_ENCODED_FRAME`);
//! - every accepted message is one that was actually sent (no false accept);
//! - an unmutated stream yields exactly the messages sent, in order;
//! - after any garbage, a valid frame that follows a delimiter is decoded (resynchronisation).

use cornerbot_firmware_bridge::codec::{encode_frame, Deframer, MAX_ENCODED_FRAME};
use cornerbot_firmware_bridge::message::{
    Capabilities, Hello, HelloReason, Message, MotorMsg, SensorMsg, StatusMsg,
};
use hal::SensorFrame;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_message(rng: &mut ChaCha8Rng) -> Message {
    match rng.random_range(0..8) {
        0 => Message::Hello(Hello {
            version: 1,
            reason: HelloReason::Accepted,
            caps: Capabilities::REFERENCE,
            boot_count: rng.random(),
            reset_cause: rng.random(),
        }),
        1..=3 => Message::Sensor(SensorMsg {
            frame: SensorFrame {
                seq: rng.random(),
                board_time_us: rng.random(),
                ranges: std::array::from_fn(|_| rng.random_range(0..1024)),
                encoders: [rng.random(), rng.random()],
            },
            applied_cmd_seq: rng.random(),
            flags: rng.random_range(0..4),
        }),
        4 => Message::Status(StatusMsg {
            uptime_ms: rng.random(),
            frames_sent: rng.random(),
            commands_received: rng.random(),
            crc_errors: rng.random(),
            malformed: rng.random(),
            rx_overruns: rng.random(),
            watchdog_stops: rng.random(),
            sessions: rng.random(),
            boot_count: rng.random(),
            reset_cause: rng.random(),
            last_error: rng.random(),
        }),
        5 => Message::Motor(MotorMsg {
            seq: rng.random(),
            wheels_permille: [
                rng.random_range(-1000..=1000),
                rng.random_range(-1000..=1000),
            ],
        }),
        6 => Message::Heartbeat { seq: rng.random() },
        _ => Message::Stop { seq: rng.random() },
    }
}

fn mutate(rng: &mut ChaCha8Rng, s: &mut Vec<u8>) {
    let n = rng.random_range(1..=4);
    for _ in 0..n {
        if s.is_empty() {
            s.push(rng.random());
            continue;
        }
        match rng.random_range(0..6) {
            0 => {
                let i = rng.random_range(0..s.len());
                s[i] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let i = rng.random_range(0..s.len());
                s.remove(i);
            }
            2 => {
                let i = rng.random_range(0..=s.len());
                s.insert(i, rng.random());
            }
            3 => {
                let i = rng.random_range(0..=s.len());
                let len = rng.random_range(1..80);
                let burst: Vec<u8> = (0..len).map(|_| rng.random()).collect();
                s.splice(i..i, burst);
            }
            4 => {
                let i = rng.random_range(0..s.len());
                s.truncate(i);
            }
            _ => {
                let i = rng.random_range(0..s.len());
                s[i] = rng.random();
            }
        }
    }
}

#[derive(Default, Debug)]
struct Tally {
    streams: u64,
    bytes: u64,
    accepted: u64,
    rejected: u64,
    false_accepts: u64,
}

#[test]
fn one_million_random_and_mutated_streams_never_panic_or_falsely_accept() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x00c0_ffee);
    let mut t = Tally::default();
    let mut d = Deframer::new();
    let mut sent = Vec::new();
    let mut stream = Vec::new();
    let mut got = Vec::new();
    for i in 0..1_000_000u32 {
        sent.clear();
        stream.clear();
        got.clear();
        let kind = i % 4;
        if kind == 0 {
            // Pure garbage.
            let len = rng.random_range(0..96);
            stream.extend((0..len).map(|_| rng.random::<u8>()));
        } else {
            for _ in 0..rng.random_range(1..=3) {
                let m = random_message(&mut rng);
                if rng.random_bool(0.3) {
                    stream.push(0);
                }
                encode_frame(&m, &mut stream);
                sent.push(m);
            }
            if kind != 1 {
                mutate(&mut rng, &mut stream);
            }
        }
        d.reset();
        d.push_all(&stream, |r| got.push(r));
        assert!(d.pending() <= MAX_ENCODED_FRAME);
        for r in &got {
            match r {
                Ok(m) => {
                    t.accepted += 1;
                    if !sent.contains(m) {
                        t.false_accepts += 1;
                        eprintln!("false accept in stream {i}: {m:?} from {stream:02x?}");
                    }
                }
                Err(_) => t.rejected += 1,
            }
        }
        if kind == 1 {
            let ok: Vec<Message> = got.iter().filter_map(|r| r.ok()).collect();
            assert_eq!(ok, sent, "clean stream {i} not decoded exactly");
        }
        // Resynchronisation: a delimiter and a fresh frame after whatever came before.
        let probe = Message::Heartbeat { seq: i };
        let mut tail = vec![0u8];
        encode_frame(&probe, &mut tail);
        let mut last = None;
        d.push_all(&tail, |r| last = Some(r));
        assert_eq!(last, Some(Ok(probe)), "no resync after stream {i}");
        t.streams += 1;
        t.bytes += stream.len() as u64;
    }
    eprintln!("decoder fuzz: {t:?}");
    assert_eq!(t.streams, 1_000_000);
    assert_eq!(t.false_accepts, 0);
    assert!(t.rejected > 500_000, "mutations should be rejected: {t:?}");
}
