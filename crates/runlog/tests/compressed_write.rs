//! Logs the recorder writes compressed (`RecorderConfig::compression`: `lz4`, `zstd`): every
//! read path gives what it gives for the uncompressed log of the same run; the same seed gives
//! the same bytes; a SIGKILLed compressed writer leaves whole chunks that `recover` keeps;
//! `recover_with` keeps or changes the compression; and the reference Python `mcap` reader
//! reads and validates every message.
//!
//! The Python check needs `python3` with the PyPI packages `mcap`, `jsonschema`, `zstandard` and
//! `lz4` (`.ci/run` installs them). Where they are missing it says so and passes — except under
//! CI (`CI` set), where it fails.
//!
//! The killed-writer test runs this test binary again as its child (`common::killed`), which
//! records a slow zstd-compressed synthetic run until it is killed.

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

use common::killed::{self, CHILD_FRAMES};
use common::python::require_python;
use common::read_back::{self, messages, project};
use common::synthetic::{self, FRAMES_PER_S};
use cornerbot_runlog::recover::{recover_bytes, recover_bytes_with};
use cornerbot_runlog::{
    recover, recover_with, summarize, Compression, LogReader, Problem, Recorder, RecorderConfig,
    RecoverOptions,
};

const COMPRESSED: [Compression; 2] = [Compression::Lz4, Compression::Zstd];

fn config(seed: u64, compression: Compression) -> RecorderConfig {
    RecorderConfig {
        compression,
        ..synthetic::config(seed)
    }
}

/// A synthetic run of `frames` frames recorded in memory with `compression`.
fn run(seed: u64, frames: u64, compression: Compression) -> Vec<u8> {
    let mut rec =
        Recorder::new(std::io::Cursor::new(Vec::new()), config(seed, compression)).unwrap();
    synthetic::record(&mut rec, seed, frames, |_| {}).unwrap();
    rec.finish().unwrap().into_inner()
}

/// `read_back::streamed`, whose pass must finish clean.
fn streamed(path: &std::path::Path) -> Vec<(u16, u64, Vec<u8>)> {
    let (out, finished) = read_back::streamed(path);
    assert!(finished);
    out
}

fn only(c: Compression, n: u32) -> BTreeMap<String, u32> {
    BTreeMap::from([(c.mcap_name().to_owned(), n)])
}

#[test]
fn compressed_logs_read_as_the_uncompressed_one_on_every_path() {
    let plain = run(21, 4 * FRAMES_PER_S, Compression::None);
    let plain_path = common::temp_path("write-plain.mcap");
    std::fs::write(&plain_path, &plain).unwrap();
    let expect = LogReader::open(&plain_path).unwrap();
    let expect_summary = serde_json::to_value(summarize(&plain_path).unwrap()).unwrap();
    let chunks = expect.chunk_count();
    assert_eq!(
        expect.chunk_compressions(),
        &only(Compression::None, chunks)
    );
    for c in COMPRESSED {
        let bytes = run(21, 4 * FRAMES_PER_S, c);
        assert!(
            bytes.len() * 2 < plain.len(),
            "{c}: {} of {} bytes",
            bytes.len(),
            plain.len()
        );
        let path = common::temp_path(&format!("write-{c}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        // The strict walk and the indexed read.
        let got = LogReader::open(&path).unwrap();
        assert_eq!(got.chunk_count(), chunks, "{c}: the same chunk boundaries");
        assert_eq!(got.chunk_compressions(), &only(c, chunks), "{c}");
        assert_eq!(messages(&got, |_| true), messages(&expect, |_| true), "{c}");
        // The same records (at other offsets: the chunks before them shrank).
        let records = |l: &LogReader| -> Vec<_> {
            l.metadata()
                .iter()
                .map(|m| (m.name.clone(), m.entries.clone()))
                .collect()
        };
        assert_eq!(records(&got), records(&expect), "{c}");
        assert_eq!(got.run_metadata().unwrap(), synthetic::config(21).metadata);
        let wanted = LogReader::open_channels(&path, project).unwrap();
        assert_eq!(
            wanted
                .log
                .frames()
                .map(|f| f.map(|f| (f.log_time_ns, f.value)).unwrap())
                .collect::<Vec<_>>(),
            expect
                .frames()
                .map(|f| f.map(|f| (f.log_time_ns, f.value)).unwrap())
                .collect::<Vec<_>>(),
            "{c}"
        );
        // The streaming read a replay uses.
        assert_eq!(streamed(&path), streamed(&plain_path), "{c}");
        // `inspect`'s summary: the same but for the path, size, compression and metadata offsets.
        let mut summary = serde_json::to_value(summarize(&path).unwrap()).unwrap();
        assert_eq!(summary["chunk_compressions"][c.name()], chunks);
        let mut want = expect_summary.clone();
        for key in ["path", "file_bytes", "chunk_compressions", "metadata"] {
            summary.as_object_mut().unwrap().remove(key);
            want.as_object_mut().unwrap().remove(key);
        }
        assert_eq!(summary, want, "{c}");
    }
}

#[test]
fn the_same_seed_gives_the_same_compressed_bytes() {
    for c in COMPRESSED {
        let a = run(5, 3 * FRAMES_PER_S, c);
        let b = run(5, 3 * FRAMES_PER_S, c);
        assert!(a == b, "{c}: two recordings of seed 5 differ");
        assert!(a != run(6, 3 * FRAMES_PER_S, c), "{c}: another seed");
    }
    // Uncompressed is the default: the same bytes as a configuration that never names it.
    let default = {
        let mut rec =
            Recorder::new(std::io::Cursor::new(Vec::new()), synthetic::config(5)).unwrap();
        synthetic::record(&mut rec, 5, 3 * FRAMES_PER_S, |_| {}).unwrap();
        rec.finish().unwrap().into_inner()
    };
    assert!(default == run(5, 3 * FRAMES_PER_S, Compression::None));
}

#[test]
fn recover_keeps_or_changes_the_compression() {
    let plain = run(8, 4 * FRAMES_PER_S, Compression::None);
    let (plain_recovered, _) = recover_bytes(&plain).unwrap();
    for c in COMPRESSED {
        let bytes = run(8, 4 * FRAMES_PER_S, c);
        // Cut inside the last third: the whole chunks before the cut are kept.
        let cut = &bytes[..bytes.len() * 2 / 3];
        let input = common::temp_path(&format!("recover-{c}.mcap"));
        std::fs::write(&input, cut).unwrap();
        let partial = LogReader::open_partial(&input).unwrap();
        let kept = partial.log.chunk_count();

        // Kept by default.
        let out = common::temp_path(&format!("recover-{c}.kept.mcap"));
        let report = recover_with(&input, &out, &RecoverOptions::default()).unwrap();
        assert_eq!(report.output_compression, c.name());
        assert_eq!(
            report.input_compressions,
            BTreeMap::from([(c.name().to_owned(), kept)])
        );
        assert_eq!(report.output_bytes, std::fs::metadata(&out).unwrap().len());
        let got = LogReader::open(&out).unwrap();
        assert_eq!(
            messages(&got, |_| true),
            messages(&partial.log, |_| true),
            "{c}"
        );
        assert_eq!(got.run_metadata().unwrap(), synthetic::config(8).metadata);
        assert!(got.chunk_compressions().keys().all(|k| k == c.mcap_name()));
        assert_eq!(
            streamed(&out).len() as u64,
            partial.log.frames().count() as u64 * 2 + {
                // Corner and mapper events of the kept part.
                partial
                    .log
                    .messages()
                    .filter(|m| m.topic == "/cornerbot/corners" || m.topic == "/cornerbot/mapper")
                    .count() as u64
            }
        );
        // The file and the in-memory recovery write the same bytes.
        let (in_memory, mem_report) = recover_bytes_with(cut, &RecoverOptions::default()).unwrap();
        assert!(in_memory == std::fs::read(&out).unwrap(), "{c}");
        assert_eq!(mem_report, report);

        // Overridden: uncompressed is exactly what `recover` writes.
        let none = common::temp_path(&format!("recover-{c}.none.mcap"));
        let report = recover_with(
            &input,
            &none,
            &RecoverOptions {
                compression: Some(Compression::None),
            },
        )
        .unwrap();
        assert_eq!(report.output_compression, "none");
        let plain_out = common::temp_path(&format!("recover-{c}.plain.mcap"));
        recover(&input, &plain_out).unwrap();
        assert!(std::fs::read(&none).unwrap() == std::fs::read(&plain_out).unwrap());
        assert_eq!(
            messages(&LogReader::open(&none).unwrap(), |_| true),
            messages(&partial.log, |_| true)
        );

        // And the other way: an uncompressed log recovered compressed.
        let (packed, report) = recover_bytes_with(
            &plain,
            &RecoverOptions {
                compression: Some(c),
            },
        )
        .unwrap();
        assert_eq!(report.output_compression, c.name());
        assert!(packed.len() * 2 < plain_recovered.len());
        let a = LogReader::from_bytes("packed.mcap", packed).unwrap();
        let b = LogReader::from_bytes("plain.mcap", plain_recovered.clone()).unwrap();
        assert_eq!(messages(&a, |_| true), messages(&b, |_| true), "{c}");
        assert!(a.chunk_compressions().keys().all(|k| k == c.mcap_name()));
    }
}

// ---- a killed compressed writer ----

const TEST_NAME: &str = "a_killed_compressed_writer_leaves_recoverable_chunks";

#[test]
fn a_killed_compressed_writer_leaves_recoverable_chunks() {
    if killed::run_as_child(|| config(99, Compression::Zstd)) {
        return;
    }
    let path = common::temp_path("killed-zstd.mcap");
    let fixed_path = common::temp_path("killed-zstd.recovered.mcap");
    let seen = killed::record_and_kill(TEST_NAME, &path);

    assert!(
        LogReader::open(&path).is_err(),
        "a killed file is not complete"
    );
    let partial = LogReader::open_partial(&path).unwrap();
    let readable = partial.log.frames().count() as u64;
    assert!(readable >= seen && readable < CHILD_FRAMES);
    let chunks = partial.log.chunk_count();
    assert_eq!(
        partial.log.chunk_compressions(),
        &only(Compression::Zstd, chunks)
    );

    // `recover` keeps every whole chunk, compressed as they were.
    let report = recover_with(&path, &fixed_path, &RecoverOptions::default()).unwrap();
    assert_eq!(report.output_compression, "zstd");
    assert_eq!(report.chunks_recovered, chunks);
    assert_eq!(report.messages_recovered, partial.log.message_count());
    let damage = report.damage.clone().expect("a killed file is damaged");
    assert!(
        matches!(
            damage.problem,
            Problem::Unfinished | Problem::Truncated { .. }
        ),
        "{damage}"
    );
    let fixed = LogReader::open(&fixed_path).unwrap();
    assert!(fixed.chunk_compressions().keys().all(|k| k == "zstd"));
    // Whole seconds of the run's first frames survive, in order.
    let frames: Vec<_> = fixed.frames().map(|f| f.unwrap()).collect();
    assert_eq!(frames.len() as u64, readable);
    assert_eq!(
        frames.len() as u64 % FRAMES_PER_S,
        0,
        "{} frames",
        frames.len()
    );
    let (_, expected) = synthetic::run_bytes(99, frames.len() as u64);
    for (got, (t, want)) in frames.iter().zip(&expected.frames) {
        assert_eq!((got.log_time_ns, got.value), (*t, *want));
    }
    assert_eq!(
        fixed.run_metadata().unwrap(),
        synthetic::config(99).metadata
    );
}

// ---- the reference Python reader ----

#[test]
fn python_mcap_reads_and_validates_our_compressed_logs() {
    if !require_python(&["mcap", "jsonschema", "zstandard", "lz4"]) {
        return;
    }
    let tools = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/mcap-check");
    for c in COMPRESSED {
        let log = common::temp_path(&format!("python-{c}.mcap"));
        let expect = common::temp_path(&format!("python-{c}.expect.json"));
        let seed = 7;
        let mut rec = Recorder::create(&log, config(seed, c)).unwrap();
        let written =
            synthetic::record(&mut rec, seed, 5 * synthetic::FRAMES_PER_S, |_| {}).unwrap();
        rec.finish().unwrap();
        assert!(LogReader::open(&log)
            .unwrap()
            .chunk_compressions()
            .keys()
            .all(|k| k == c.mcap_name()));
        std::fs::write(
            &expect,
            serde_json::to_string_pretty(&synthetic::expectation(&written, seed)).unwrap(),
        )
        .unwrap();
        let out = Command::new("python3")
            .arg(tools.join("check.py"))
            .arg(&log)
            .arg("--expect")
            .arg(&expect)
            .output()
            .unwrap();
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.status.success(), "{c}: check.py failed:\n{text}");
        assert!(text.contains("all checks passed"), "{c}: {text}");
        // The chunks Python saw are the compressed ones (its own decoders ran).
        let seen = Command::new("python3")
            .args([
                "-c",
                "import sys\nfrom mcap.reader import make_reader\n\
                 r = make_reader(open(sys.argv[1], 'rb'))\n\
                 print(sorted({c.compression for c in r.get_summary().chunk_indexes}))",
            ])
            .arg(&log)
            .output()
            .unwrap();
        assert_eq!(
            String::from_utf8_lossy(&seen.stdout).trim(),
            format!("['{}']", c.mcap_name()),
            "{c}: {}",
            String::from_utf8_lossy(&seen.stderr)
        );
    }
}
