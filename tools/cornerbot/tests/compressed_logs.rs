//! Logs whose chunks are compressed, from the command line: a real run's log compressed with
//! `zstd` and `lz4` (as `mcap compress` leaves it, and as the Python `mcap` writer writes it)
//! inspects with the same channels and counts, replays as a match, re-evaluates `--mapper` as
//! the original does, and recovers every complete chunk when cut; damage in a compressed chunk
//! is a clean error with its byte offset.
//!
//! The Python check needs `python3` with the PyPI packages `mcap`, `zstandard` and `lz4`
//! (`.ci/run` installs them). Where they are missing it says so and passes — except under CI
//! (`CI` set), where it fails.

mod common;
#[path = "../../../crates/runlog/tests/common/compress.rs"]
mod compress;
#[path = "../../../crates/runlog/tests/common/python.rs"]
mod python;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use common::{cornerbot, text};
use compress::{chunks, compressed_copy};
use python::require_python;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("compressed_logs", name)
}

/// The corridor run's log, made once for all tests.
fn corridor_log() -> &'static Path {
    common::corridor_log("compressed_logs")
}

/// The corridor log compressed with `compression`, made once each.
fn copy(compression: &str) -> PathBuf {
    static COPIES: OnceLock<std::sync::Mutex<Vec<(String, PathBuf)>>> = OnceLock::new();
    let copies = COPIES.get_or_init(Default::default);
    let mut copies = copies.lock().unwrap();
    if let Some((_, p)) = copies.iter().find(|(c, _)| c == compression) {
        return p.clone();
    }
    let path = fresh_dir(&format!("copy-{compression}")).join("run.mcap");
    let bytes = std::fs::read(corridor_log()).unwrap();
    std::fs::write(&path, compressed_copy(&bytes, compression)).unwrap();
    copies.push((compression.to_owned(), path.clone()));
    path
}

fn json(args: &[&str]) -> (serde_json::Value, std::process::Output) {
    let o = cornerbot(args);
    let v = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", text(&o).1));
    (v, o)
}

/// `value` without its `key` field (the file name, which differs between copies).
fn without(mut value: serde_json::Value, key: &str) -> serde_json::Value {
    value.as_object_mut().unwrap().remove(key);
    value
}

/// `log` inspects, replays and re-evaluates as the corridor log does; `compression` is the one
/// `inspect` must name.
fn same_as_the_original(log: &Path, compression: &str) {
    let orig = corridor_log();
    let (a, o) = json(&["inspect", s(orig), "--json"]);
    assert!(o.status.success());
    let (b, o) = json(&["inspect", s(log), "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    for key in ["channels", "message_count", "start_time_ns", "end_time_ns"] {
        assert_eq!(a[key], b[key], "{compression}: {key}");
    }
    assert_eq!(a["chunk_compressions"].as_object().unwrap().len(), 1);
    assert!(a["chunk_compressions"]["none"].as_u64().is_some());
    let by = b["chunk_compressions"].as_object().unwrap();
    assert_eq!(by.keys().collect::<Vec<_>>(), [compression], "{b}");
    assert_eq!(by[compression], b["chunk_count"]);
    let o = cornerbot(&["inspect", s(log)]);
    let (out, _) = text(&o);
    assert!(out.contains(&format!("chunks, {compression})")), "{out}");

    let o = cornerbot(&["replay", s(log)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{compression}: {err}");
    assert!(out.contains("identical"), "{out}");
    let (ra, _) = json(&["replay", s(orig), "--json"]);
    let (rb, _) = json(&["replay", s(log), "--json"]);
    assert!(rb["divergence"].is_null(), "{rb}");
    assert_eq!(without(ra, "log"), without(rb, "log"), "{compression}");

    let mapper = ["--mapper", "beta=0.999", "--json"];
    let (ea, o) = json(&[&["replay", s(orig)][..], &mapper].concat());
    assert!(o.status.success(), "{}", text(&o).1);
    let (eb, o) = json(&[&["replay", s(log)][..], &mapper].concat());
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(without(ea, "log"), without(eb, "log"), "{compression}");
}

#[test]
fn compressed_copies_inspect_replay_and_reevaluate_as_the_original() {
    for c in ["zstd", "lz4"] {
        same_as_the_original(&copy(c), c);
    }
}

#[test]
fn a_cut_compressed_log_is_recovered_with_every_complete_chunk() {
    for c in ["zstd", "lz4"] {
        let dir = fresh_dir(&format!("cut-{c}"));
        let bytes = std::fs::read(copy(c)).unwrap();
        let at = chunks(&bytes);
        let k = at.len() * 2 / 3;
        let (p, n) = at[k].payload;
        let input = dir.join("cut.mcap");
        std::fs::write(&input, &bytes[..p + n / 2]).unwrap();
        let o = cornerbot(&["inspect", s(&input)]);
        let (out, err) = text(&o);
        assert!(!o.status.success());
        assert!(out.contains(&format!("chunks, {c})")), "{out}");
        assert!(err.contains("cornerbot recover"), "{err}");

        let (report, o) = json(&["recover", s(&input), "--json"]);
        assert!(o.status.success(), "{}", text(&o).1);
        assert_eq!(
            report["chunks_recovered"].as_u64(),
            Some(k as u64),
            "{report}"
        );
        assert_eq!(report["input_compressions"][c].as_u64(), Some(k as u64));
        let recovered = dir.join("cut.recovered.mcap");
        let (inspected, _) = json(&["inspect", s(&recovered), "--json"]);
        assert_eq!(inspected["message_count"], report["messages_recovered"]);
        // `recover` keeps the input's compression (`--compression` overrides it).
        assert!(inspected["chunk_compressions"][c].as_u64().is_some());
        assert_eq!(report["output_compression"], c);
        let o = cornerbot(&["replay", s(&recovered)]);
        assert!(o.status.success(), "{}", text(&o).1);
        assert!(text(&o).0.contains("identical"));

        // The text report says what each uses.
        let o = cornerbot(&["recover", s(&input), "-o", s(&dir.join("again.mcap"))]);
        let (out, _) = text(&o);
        assert!(
            out.contains(&format!("input {c}, output {c} (as the input's)")),
            "{out}"
        );
    }
}

/// The index of a chunk that `replay` reads (one holding sensor frames) midway through the
/// corridor log.
fn frames_chunk() -> usize {
    let orig = std::fs::read(corridor_log()).unwrap();
    let at = chunks(&orig);
    let frames: Vec<usize> = (0..at.len())
        .filter(|&i| {
            let (p, n) = at[i].payload;
            orig[p..p + n]
                .windows(15)
                .any(|w| w == b"\"board_time_us\"")
        })
        .collect();
    frames[frames.len() / 2]
}

#[test]
fn damage_in_a_compressed_chunk_is_a_clean_error_with_its_offset() {
    for c in ["zstd", "lz4"] {
        let dir = fresh_dir(&format!("damage-{c}"));
        let bytes = std::fs::read(copy(c)).unwrap();
        let all = chunks(&bytes);
        let chunk = all[frames_chunk()];
        let size = chunk.uncompressed_size;
        let (p, n) = chunk.payload;
        let name = chunk.compression + c.len() - 1;
        let told = u64::from_le_bytes(bytes[size..size + 8].try_into().unwrap());
        for what in ["flip", "huge", "plus1", "minus1", "name"] {
            let mut bad = bytes.clone();
            let mut lie = |v: u64| bad[size..size + 8].copy_from_slice(&v.to_le_bytes());
            match what {
                "huge" => lie(u64::MAX / 3),
                "plus1" => lie(told + 1),
                "minus1" => lie(told - 1),
                "flip" => bad[p + n / 3] ^= 0x04,
                _ => bad[name] += 1,
            }
            let log = dir.join(format!("{what}.mcap"));
            std::fs::write(&log, &bad).unwrap();
            let at = format!("byte offset {}", chunk.offset);
            let o = cornerbot(&["inspect", s(&log)]);
            let (_, err) = text(&o);
            assert_eq!(o.status.code(), Some(1), "{c} {what}: {err}");
            assert!(err.contains(&at), "{c} {what}: {err}");
            if what == "name" {
                assert!(
                    err.contains("unreadable") && err.contains("`zstd` or `lz4`"),
                    "{err}"
                );
            } else {
                assert!(
                    err.contains(c) && err.contains("cornerbot recover"),
                    "{c} {what}: {err}"
                );
            }
            // Replay reads through the index, then (on any problem) the whole file: it
            // stops at the damage with an error, never a panic.
            let o = cornerbot(&["replay", s(&log)]);
            let (_, err) = text(&o);
            assert_eq!(o.status.code(), Some(1), "{c} {what}: {err}");
            assert!(
                err.contains(&format!("byte {}", chunk.offset)),
                "{c} {what}: {err}"
            );
            if what != "name" {
                let o = cornerbot(&["recover", s(&log), "--json"]);
                assert!(o.status.success(), "{c} {what}: {}", text(&o).1);
                let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                assert_eq!(
                    report["chunks_recovered"].as_u64(),
                    Some(all.len() as u64 - 1),
                    "{c} {what}: only the damaged chunk is lost"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Independent encoder: the Python `mcap` writer.

/// Re-write a log with the Python `mcap` writer: every schema, channel, message, metadata
/// record and attachment, chunks compressed with argv[3] (`ZSTD` or `LZ4`).
const REWRITE: &str = r#"
import sys
from mcap.reader import make_reader
from mcap.writer import Writer, CompressionType

src, dst, compression = sys.argv[1], sys.argv[2], sys.argv[3]
with open(src, "rb") as f, open(dst, "wb") as out:
    reader = make_reader(f)
    header = reader.get_header()
    summary = reader.get_summary()
    w = Writer(out, compression=CompressionType[compression])
    w.start(profile=header.profile, library=header.library)
    schemas = {}
    for sid, schema in sorted(summary.schemas.items()):
        schemas[sid] = w.register_schema(schema.name, schema.encoding, schema.data)
    channels = {}
    for cid, ch in sorted(summary.channels.items()):
        channels[cid] = w.register_channel(
            ch.topic, ch.message_encoding, schemas.get(ch.schema_id, 0), dict(ch.metadata))
    for m in reader.iter_metadata():
        w.add_metadata(m.name, dict(m.metadata))
    for a in reader.iter_attachments():
        w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
    n = 0
    for _schema, ch, msg in reader.iter_messages(log_time_order=False):
        w.add_message(channels[ch.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        n += 1
    w.finish()
print(n)
"#;

#[test]
fn logs_the_python_mcap_writer_compresses_replay_identically() {
    if !require_python(&["mcap", "zstandard", "lz4.frame"]) {
        return;
    }
    let dir = fresh_dir("python");
    for (c, name) in [("ZSTD", "zstd"), ("LZ4", "lz4")] {
        let log = dir.join(format!("python-{name}.mcap"));
        let out = Command::new("python3")
            .args(["-c", REWRITE, s(corridor_log()), s(&log), c])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "python rewrite failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        same_as_the_original(&log, name);
    }
}
