//! A damaged log read for some channels only (`LogReader::open_channels`, whose summary cannot
//! be used, and `open_partial_channels`): the file is mapped and walked as `open_partial` walks
//! it, and only the wanted messages are kept. What it gives must be exactly what `open_partial`
//! gives on those channels — the same damage at the same offset, messages, channels, counts,
//! metadata, attachments — and it must never hold the file in memory (before, the fallback read
//! the whole file: a 583 MB truncated log took 728 MB for `replay --mapper`).

mod common;
#[path = "common/compress.rs"]
mod compress;
#[path = "common/counting_alloc.rs"]
mod counting_alloc;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use common::read_back::{messages, project};
use common::{synthetic, temp_path};
use cornerbot_runlog::{LogReader, PartialLog};

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

/// The tests run one at a time: the memory test counts every thread's allocations.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Removes the test's files, whatever happens.
struct Files(Vec<PathBuf>);

impl Drop for Files {
    fn drop(&mut self) {
        for p in &self.0 {
            let _ = std::fs::remove_file(p);
        }
    }
}

/// Damaged variants of a synthetic recorder log of `seconds`: cut mid-chunk, a bit flipped in a
/// chunk, in the summary and in the footer, garbage appended, and compressed ones cut and
/// flipped.
fn damaged(seconds: u64) -> Vec<(String, Vec<u8>)> {
    let good = synthetic::run_bytes(7, seconds * synthetic::FRAMES_PER_S).0;
    let mut out = Vec::new();
    for pct in [2, 50, 97] {
        out.push((format!("cut{pct}"), good[..good.len() * pct / 100].to_vec()));
    }
    for pct in [20, 55, 90] {
        let mut bad = good.clone();
        bad[good.len() * pct / 100] ^= 0x08;
        out.push((format!("flip{pct}"), bad));
    }
    for back in [12, 200] {
        let mut bad = good.clone();
        let at = good.len() - back;
        bad[at] ^= 0x40;
        out.push((format!("tail-flip{back}"), bad));
    }
    let mut garbage = good.clone();
    garbage.extend((0..3000u32).map(|i| (i * 7919 % 251) as u8));
    out.push(("garbage".into(), garbage));
    for c in ["zstd", "lz4"] {
        let z = compress::compressed_copy(&good, c);
        out.push((format!("{c}-cut60"), z[..z.len() * 3 / 5].to_vec()));
        let mut bad = z.clone();
        bad[z.len() / 3] ^= 0x02;
        out.push((format!("{c}-flip33"), bad));
    }
    out
}

/// Everything a reader of `wanted` can see of a partial log, comparable.
fn seen(p: &PartialLog, wanted: impl Fn(&str) -> bool + Copy) -> String {
    let log = &p.log;
    format!(
        "error {:?} offset {:?}\ndamage {:?} data_complete {} len {} chunks {} {:?}\n\
         library {} profile {}\nchannels {:?}\nmessages {} start {:?} end {:?}\n\
         metadata {:?}\nattachments {:?}\nrun {:?}\nkept {:?}\nframes {:?}",
        p.error.as_ref().map(ToString::to_string),
        p.error.as_ref().and_then(|e| e.offset()),
        log.damage(),
        log.is_data_complete(),
        log.file_len(),
        log.chunk_count(),
        log.chunk_compressions(),
        log.library(),
        log.profile(),
        log.channels(),
        log.message_count(),
        log.start_time_ns(),
        log.end_time_ns(),
        log.metadata(),
        log.attachments(),
        log.run_metadata().map_err(|e| e.to_string()),
        messages(log, wanted),
        wanted("/cornerbot/frames").then(|| {
            log.frames()
                .map(|f| f.map_err(|e| e.to_string()))
                .collect::<Vec<_>>()
        }),
    )
}

fn write(files: &mut Files, name: &str, bytes: &[u8]) -> PathBuf {
    let path = temp_path(&format!(
        "damaged-stream-{}-{name}.mcap",
        std::process::id()
    ));
    std::fs::write(&path, bytes).unwrap();
    files.0.push(path.clone());
    path
}

#[test]
fn a_damaged_log_read_for_some_channels_is_what_the_whole_read_gives_on_them() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut files = Files(Vec::new());
    let corners = |t: &str| t == "/cornerbot/corners" || t == "/cornerbot/mapper";
    for (name, bytes) in damaged(8) {
        let path = write(&mut files, &name, &bytes);
        let whole = LogReader::open_partial(&path).unwrap();
        assert!(whole.error.is_some(), "{name}: the damage is real");
        for (wanted, label) in [
            (&project as &dyn Fn(&str) -> bool, "project"),
            (&corners, "corners"),
        ] {
            let want = seen(&whole, wanted);
            let got = LogReader::open_partial_channels(&path, wanted).unwrap();
            assert_eq!(seen(&got, wanted), want, "{name} {label}");
            assert_eq!(messages(&got.log, |t| !wanted(t)), Vec::new(), "{name}");
            // The indexed read cannot be used on these: it falls back to the same.
            let indexed = LogReader::open_channels(&path, wanted).unwrap();
            if indexed.error.is_some() {
                assert_eq!(seen(&indexed, wanted), want, "{name} {label} open_channels");
            }
        }
    }
    // The walk read again chunk by chunk: the same messages in file order, the same channel
    // checks (an error names the channel's first message).
    let mut schema_errors = 0;
    for (name, bytes) in damaged(3) {
        let path = write(&mut files, &format!("walk-{name}"), &bytes);
        let whole = LogReader::open_partial(&path).unwrap();
        let mut walk = cornerbot_runlog::PartialWalk::open(&path).unwrap();
        let mut got = Vec::new();
        for i in 0..walk.source_count() {
            walk.source(i, |m| {
                got.push((
                    m.topic.to_owned(),
                    m.sequence,
                    m.log_time_ns,
                    m.offset,
                    m.data.to_vec(),
                ))
            })
            .unwrap();
        }
        let mut want: Vec<_> = whole
            .log
            .messages()
            .map(|m| {
                (
                    m.topic.to_owned(),
                    m.sequence,
                    m.log_time_ns,
                    m.offset,
                    m.data.to_vec(),
                )
            })
            .collect();
        want.sort_by_key(|m| m.3);
        got.sort_by_key(|m| m.3);
        assert_eq!(got, want, "{name}");
        assert_eq!(
            walk.error().map(|e| e.to_string()),
            whole.error.as_ref().map(ToString::to_string)
        );
        for schema in [None, Some("cornerbot.SensorFrame"), Some("other.Schema")] {
            let a = walk
                .checked_channels("/cornerbot/frames", schema)
                .map_err(|e| e.to_string());
            let b = whole
                .log
                .json::<serde_json::Value>("/cornerbot/frames", schema)
                .next()
                .map(|r| r.map(|_| ()).map_err(|e| e.to_string()));
            assert_eq!(
                a.clone().map(|_| ()).err(),
                b.and_then(Result::err),
                "{name}"
            );
            schema_errors += usize::from(a.is_err());
        }
    }
    assert!(schema_errors > 5, "{schema_errors} schema errors seen");
    // Not MCAP at all: the same error.
    let path = write(&mut files, "not-mcap", b"not an mcap file at all");
    let a = LogReader::open_partial(&path).unwrap_err().to_string();
    let b = LogReader::open_partial_channels(&path, project)
        .unwrap_err()
        .to_string();
    assert_eq!(a, b);
}

#[test]
fn a_damaged_log_read_for_a_few_channels_never_holds_the_file() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let mut files = Files(Vec::new());
    // About 8 MB; cut in its last chunks, and flipped in its summary.
    let good = synthetic::run_bytes(3, 160 * synthetic::FRAMES_PER_S).0;
    let cut = good[..good.len() - 5000].to_vec();
    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n - 60] ^= 0x01;
    for (name, bytes) in [("cut", cut), ("summary-flip", flipped)] {
        let len = bytes.len();
        let path: &Path = &write(&mut files, name, &bytes);
        drop(bytes);
        let wanted = |t: &str| t == "/cornerbot/corners";
        let before = counting_alloc::NOW.load(Ordering::Relaxed);
        counting_alloc::PEAK.store(before, Ordering::Relaxed);
        let got = LogReader::open_channels(path, wanted).unwrap();
        let peak = counting_alloc::PEAK.load(Ordering::Relaxed) - before;
        assert!(got.error.is_some(), "{name}");
        assert!(len > 4_000_000, "{name}: {len} bytes");
        // Before: the whole file (and more) was held at once.
        assert!(
            peak < len / 8,
            "{name}: {peak} bytes held at once for a {len}-byte log"
        );
    }
}
