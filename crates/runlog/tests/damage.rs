//! Truncated, bit-flipped and garbage files are rejected cleanly: a typed error naming a byte
//! offset, never a panic; the whole chunks before the damage are kept and `recover` rebuilds a
//! valid file from them.

mod common;

use std::io::Cursor;

use common::synthetic;
use cornerbot_runlog::foxglove::LogLevel;
use cornerbot_runlog::recover::recover_bytes;
use cornerbot_runlog::{ChunkPolicy, LogReader, ReadError, Recorder, RecorderConfig};
use hal::{CornerEvent, CornerKind, MotorCommand};
use proptest::prelude::*;

/// A small log with many chunks (a chunk per 200 ms) and every kind of record.
fn small_log() -> Vec<u8> {
    let mut config = synthetic::config(77);
    config.sensors.truncate(1);
    config.chunk_policy = ChunkPolicy {
        flush_period_ns: 200_000_000,
        ..ChunkPolicy::default()
    };
    let mut rec = Recorder::new(Cursor::new(Vec::new()), config).unwrap();
    for i in 0..60u64 {
        let t = i * 20_000_000;
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(i);
        rec.record_frame(t, &synthetic::frame(i, &mut rng)).unwrap();
        rec.record_command(
            t,
            &MotorCommand {
                seq: i as u32,
                wheels: [0.25, -0.5],
            },
        )
        .unwrap();
        if i % 15 == 14 {
            let e = CornerEvent {
                kind: CornerKind::Interior,
                path_length: 1.0,
                heading_change: 1.5,
                time: t as f64 * 1e-9,
            };
            rec.record_corner(t, &e).unwrap();
            rec.record_log(t, LogLevel::Info, "test", "corner").unwrap();
        }
    }
    rec.finish().unwrap().into_inner()
}

type Key = (u16, u64, Vec<u8>);

fn keys(log: &LogReader) -> Vec<Key> {
    log.messages()
        .map(|m| (m.channel_id, m.log_time_ns, m.data.to_vec()))
        .collect()
}

/// Whether `got` holds, of every channel, a prefix of that channel's messages in `all` — what
/// whole chunks give: the project channels and the views are chunked separately, so a cut
/// between a period's project chunk and its views chunk keeps the one and not the other, and
/// the kept messages are per-channel prefixes rather than a prefix of the log-time order.
fn is_per_channel_prefix(got: &[Key], all: &[Key]) -> bool {
    fn by_channel(keys: &[Key]) -> std::collections::BTreeMap<u16, Vec<&Key>> {
        let mut m: std::collections::BTreeMap<u16, Vec<&Key>> = Default::default();
        for k in keys {
            m.entry(k.0).or_default().push(k);
        }
        m
    }
    let (got, all) = (by_channel(got), by_channel(all));
    got.iter().all(|(id, g)| {
        all.get(id)
            .is_some_and(|a| a.len() >= g.len() && a[..g.len()] == g[..])
    })
}

fn offset_of(e: &ReadError) -> u64 {
    e.offset()
        .unwrap_or_else(|| panic!("error without offset: {e}"))
}

#[test]
fn truncation_at_every_offset_is_a_clean_error_with_the_prefix_kept() {
    let full = small_log();
    let whole = LogReader::from_bytes("full.mcap", full.clone()).unwrap();
    let all = keys(&whole);
    assert!(whole.chunk_count() >= 7, "{}", whole.chunk_count());
    let mut last_count = 0;
    for k in 0..full.len() {
        let cut = full[..k].to_vec();
        let err = LogReader::from_bytes("cut.mcap", cut.clone()).unwrap_err();
        let off = offset_of(&err);
        assert!(off <= k as u64, "cut at {k}: error at {off}: {err}");
        match LogReader::from_bytes_partial("cut.mcap", cut) {
            Err(e) => assert!(k < 8, "cut at {k}: {e}"),
            Ok(p) => {
                assert!(p.error.is_some());
                let got = keys(&p.log);
                assert!(
                    is_per_channel_prefix(&got, &all),
                    "cut at {k}: not a prefix"
                );
                assert!(
                    got.len() >= last_count,
                    "cut at {k}: fewer messages than before"
                );
                last_count = got.len();
            }
        }
    }
    assert_eq!(
        last_count,
        all.len(),
        "a file cut inside its summary keeps every message"
    );
}

#[test]
fn recovery_of_truncated_files_is_valid_and_keeps_every_whole_chunk() {
    let full = small_log();
    let all = keys(&LogReader::from_bytes("full.mcap", full.clone()).unwrap());
    for k in (8..=full.len()).step_by(97).chain([full.len()]) {
        let cut = &full[..k];
        let partial = LogReader::from_bytes_partial("cut.mcap", cut.to_vec()).unwrap();
        let (out, report) = recover_bytes(cut).unwrap();
        let fixed = LogReader::from_bytes("fixed.mcap", out.clone())
            .unwrap_or_else(|e| panic!("cut at {k}: recovered file is invalid: {e}"));
        let got = keys(&fixed);
        assert_eq!(got, keys(&partial.log), "cut at {k}");
        assert!(is_per_channel_prefix(&got, &all), "cut at {k}");
        assert_eq!(report.messages_recovered, got.len() as u64);
        assert_eq!(report.chunks_recovered, partial.log.chunk_count());
        assert_eq!(report.last_log_time, fixed.end_time_ns());
        assert_eq!(report.output_bytes, out.len() as u64);
        assert!(report.bytes_lost <= k as u64);
        if partial.log.is_data_complete() {
            assert_eq!(report.bytes_lost, 0);
        } else {
            // A cut exactly between records loses no bytes, only the rest of the run.
            assert!(report.damage.is_some());
        }
        // Metadata and attachments come right after the definitions: kept whenever they were
        // written out before the cut.
        let meta: Vec<_> = fixed
            .metadata()
            .iter()
            .map(|m| (&m.name, &m.entries))
            .collect();
        let before: Vec<_> = partial
            .log
            .metadata()
            .iter()
            .map(|m| (&m.name, &m.entries))
            .collect();
        assert_eq!(meta[..before.len()], before[..], "cut at {k}");
        assert_eq!(meta.last().unwrap().0, "cornerbot.recovery");
        assert_eq!(fixed.attachments(), partial.log.attachments());
        if !got.is_empty() {
            assert_eq!(
                fixed.run_metadata().unwrap(),
                synthetic::config(77).metadata
            );
            assert_eq!(fixed.attachments(), synthetic::config(77).attachments);
        }
    }
}

#[test]
fn every_single_bit_flip_is_detected() {
    let full = small_log();
    let mut undetected = Vec::new();
    for i in 0..full.len() {
        let bitset: &[u8] = if i < 256 || i + 256 > full.len() {
            &[0, 1, 2, 3, 4, 5, 6, 7]
        } else {
            &[(i % 8) as u8]
        };
        for &b in bitset {
            let mut bad = full.clone();
            bad[i] ^= 1 << b;
            let bad_copy = if i % 16 == 0 { bad.clone() } else { Vec::new() };
            match LogReader::from_bytes("flip.mcap", bad) {
                Ok(_) => undetected.push((i, b)),
                Err(e) => {
                    let off = offset_of(&e);
                    assert!(off <= full.len() as u64, "flip {i}.{b}: offset {off}");
                }
            }
            // Recovery must not panic either (sampled: it rewrites the file each time).
            if i % 16 == 0 {
                let _ = recover_bytes(&bad_copy);
            }
        }
    }
    assert!(
        undetected.is_empty(),
        "undetected flips (byte, bit): {undetected:?}"
    );
}

#[test]
fn not_an_mcap_file_names_offset_zero() {
    for bytes in [
        Vec::new(),
        b"hello world, not mcap".to_vec(),
        b"\x89MCA".to_vec(),
    ] {
        let e = LogReader::from_bytes("x", bytes.clone()).unwrap_err();
        assert_eq!(e.offset(), Some(0), "{e}");
        assert!(LogReader::from_bytes_partial("x", bytes.clone()).is_err());
        assert!(recover_bytes(&bytes).is_err());
    }
    let e = LogReader::open("/nonexistent/dir/run.mcap").unwrap_err();
    assert!(matches!(e, ReadError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/dir/run.mcap"), "{e}");
}

#[test]
fn an_empty_run_is_a_valid_log() {
    let rec = Recorder::new(Cursor::new(Vec::new()), RecorderConfig::default()).unwrap();
    let bytes = rec.finish().unwrap().into_inner();
    let log = LogReader::from_bytes("empty.mcap", bytes).unwrap();
    assert_eq!(log.message_count(), 0);
    assert_eq!(log.duration_ns(), 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    // Invariant: no input makes the reader or recovery panic; every error names an offset
    // inside the file.
    #[test]
    fn garbage_never_panics(
        prefix_len in 0usize..600,
        noise in prop::collection::vec(any::<u8>(), 0..400),
        at in 0usize..4000,
    ) {
        let full = small_log();
        let mut bytes = full[..prefix_len.min(full.len())].to_vec();
        bytes.extend_from_slice(&noise);
        let mut spliced = full.clone();
        let at = at.min(spliced.len());
        spliced.splice(at..at, noise.iter().copied());
        for b in [bytes, spliced] {
            let len = b.len() as u64;
            if let Err(e) = LogReader::from_bytes("g.mcap", b.clone()) {
                prop_assert!(e.offset().is_some_and(|o| o <= len), "{}", e);
            }
            let _ = recover_bytes(&b);
        }
    }
}
