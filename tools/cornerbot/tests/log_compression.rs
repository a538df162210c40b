//! `--log-compression` of `cornerbot run` and `board`, and `recover --compression`: a compressed
//! run's log inspects with the uncompressed log's channels and counts, replays as a match,
//! re-evaluates `--mapper` as the uncompressed log does, is byte-identical for a seed, recovers
//! keeping (or changing) its compression, and is read by the Python `mcap` package; a bad value
//! is a clean clap error that writes nothing.
//!
//! The Python check needs `python3` with the PyPI packages `mcap`, `jsonschema`, `zstandard` and
//! `lz4` (`.ci/run` installs them). Where they are missing it says so and passes — except under
//! CI (`CI` set), where it fails.

mod common;
#[path = "../../../crates/runlog/tests/common/python.rs"]
mod python;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{cornerbot, text};
use python::require_python;

const COMPRESSED: [&str; 2] = ["lz4", "zstd"];

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("log_compression", name)
}

/// The corridor run into `out` with `--log-compression compression`; its log.
fn corridor(out: &Path, compression: &str) -> PathBuf {
    let o = cornerbot(&[
        "run",
        "corridor",
        "--out",
        s(out),
        "--log-compression",
        compression,
    ]);
    assert!(o.status.success(), "{compression}: {}", text(&o).1);
    out.join("run.mcap")
}

fn json(args: &[&str]) -> serde_json::Value {
    let o = cornerbot(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o).1);
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

/// `value` without the keys that name or size the file.
fn without(mut value: serde_json::Value, keys: &[&str]) -> serde_json::Value {
    for k in keys {
        value.as_object_mut().unwrap().remove(*k);
    }
    value
}

#[test]
fn compressed_run_logs_inspect_replay_reevaluate_and_recover_as_the_uncompressed_one() {
    let plain_dir = fresh_dir("none");
    let plain = corridor(&plain_dir, "none");
    let plain_inspect = json(&["inspect", s(&plain), "--json"]);
    assert_eq!(
        plain_inspect["chunk_compressions"]
            .as_object()
            .unwrap()
            .len(),
        1
    );
    let chunks = plain_inspect["chunk_count"].as_u64().unwrap();
    let reeval = |log: &Path| {
        without(
            json(&["replay", s(log), "--mapper", "beta=0.999", "--json"]),
            &["log"],
        )
    };
    let plain_reeval = reeval(&plain);
    let plain_size = std::fs::metadata(&plain).unwrap().len();
    let plain_result = std::fs::read(plain_dir.join("result.json")).unwrap();
    for c in COMPRESSED {
        let dir = fresh_dir(c);
        let log = corridor(&dir, c);
        // The run itself is the same run.
        assert!(
            std::fs::read(dir.join("result.json")).unwrap() == plain_result,
            "{c}"
        );
        let size = std::fs::metadata(&log).unwrap().len();
        assert!(size * 2 < plain_size, "{c}: {size} of {plain_size} bytes");

        // inspect: every chunk compressed, the same channels, counts and times.
        let inspected = json(&["inspect", s(&log), "--json"]);
        assert_eq!(
            inspected["chunk_compressions"][c].as_u64(),
            Some(chunks),
            "{c}"
        );
        let keys = ["path", "file_bytes", "chunk_compressions", "metadata"];
        assert_eq!(
            without(inspected, &keys),
            without(plain_inspect.clone(), &keys),
            "{c}"
        );
        let o = cornerbot(&["inspect", s(&log)]);
        assert!(
            text(&o).0.contains(&format!("chunks, {c})")),
            "{}",
            text(&o).0
        );

        // replay: identical; --mapper: what the uncompressed log gives.
        let o = cornerbot(&["replay", s(&log)]);
        assert!(o.status.success(), "{c}: {}", text(&o).1);
        assert!(text(&o).0.contains("identical"), "{c}: {}", text(&o).0);
        assert_eq!(reeval(&log), plain_reeval, "{c}");

        // recover of a whole log keeps its compression and every message.
        let report = json(&[
            "recover",
            s(&log),
            "-o",
            s(&dir.join("whole.mcap")),
            "--json",
        ]);
        assert_eq!(report["output_compression"], c);
        assert_eq!(report["bytes_lost"], 0);
        assert_eq!(
            report["messages_recovered"], plain_inspect["message_count"],
            "{c}"
        );
        let again = json(&["inspect", s(&dir.join("whole.mcap")), "--json"]);
        assert_eq!(again["complete"], true);
        assert_eq!(again["chunk_compressions"].as_object().unwrap().len(), 1);
        assert!(again["chunk_compressions"][c].as_u64().is_some(), "{again}");
    }
}

#[test]
fn the_same_seed_gives_a_byte_identical_compressed_log() {
    for c in COMPRESSED {
        // The same --out both times: the command line is in the log's metadata.
        let dir = fresh_dir(&format!("seed-{c}"));
        let first = std::fs::read(corridor(&dir, c)).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let second = std::fs::read(corridor(&dir, c)).unwrap();
        assert!(first == second, "{c}: two runs of one seed differ");
    }
}

#[test]
fn recover_keeps_the_inputs_compression_unless_told() {
    let dir = fresh_dir("recover");
    let log = corridor(&dir.join("run"), "zstd");
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();

    // Kept: the default.
    let o = cornerbot(&["recover", s(&cut)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("chunk compression: input zstd, output zstd (as the input's)"),
        "{out}"
    );
    let kept = dir.join("cut.recovered.mcap");
    let inspected = json(&["inspect", s(&kept), "--json"]);
    assert_eq!(
        inspected["chunk_compressions"].as_object().unwrap().len(),
        1
    );
    assert!(inspected["chunk_compressions"]["zstd"].as_u64().is_some());
    let o = cornerbot(&["replay", s(&kept)]);
    assert!(text(&o).0.contains("identical"), "{}", text(&o).0);

    // Overridden, both ways.
    for (c, name) in [("none", "none"), ("lz4", "lz4")] {
        let to = dir.join(format!("as-{c}.mcap"));
        let report = json(&[
            "recover",
            s(&cut),
            "-o",
            s(&to),
            "--compression",
            c,
            "--json",
        ]);
        assert_eq!(report["output_compression"], c);
        assert_eq!(report["input_compressions"].as_object().unwrap().len(), 1);
        assert!(report["input_compressions"]["zstd"].as_u64().is_some());
        let inspected = json(&["inspect", s(&to), "--json"]);
        assert!(
            inspected["chunk_compressions"][name].as_u64().is_some(),
            "{c}: {inspected}"
        );
        assert_eq!(inspected["message_count"], report["messages_recovered"]);
        let o = cornerbot(&["replay", s(&to)]);
        assert!(text(&o).0.contains("identical"), "{c}: {}", text(&o).0);
    }
    let o = cornerbot(&[
        "recover",
        s(&cut),
        "-o",
        s(&dir.join("x.mcap")),
        "--compression",
        "lz4",
    ]);
    assert!(
        text(&o).0.contains("output lz4 (as asked)"),
        "{}",
        text(&o).0
    );

    // An uncompressed log recovered compressed.
    let plain = corridor(&dir.join("plain"), "none");
    let to = dir.join("plain-zstd.mcap");
    let report = json(&[
        "recover",
        s(&plain),
        "-o",
        s(&to),
        "--compression",
        "zstd",
        "--json",
    ]);
    assert_eq!(report["output_compression"], "zstd");
    assert!(report["output_bytes"].as_u64().unwrap() * 2 < report["input_bytes"].as_u64().unwrap());
    let o = cornerbot(&["replay", s(&to)]);
    assert!(text(&o).0.contains("identical"), "{}", text(&o).0);
}

#[test]
fn a_bad_compression_is_a_clear_clap_error_that_writes_nothing() {
    let dir = fresh_dir("bad");
    let out = dir.join("out");
    for args in [
        vec![
            "run",
            "corridor",
            "--out",
            s(&out),
            "--log-compression",
            "gzip",
        ],
        vec![
            "board",
            "--port",
            "/dev/null",
            "--out",
            s(&out),
            "--log-compression",
            "gzip",
        ],
        vec!["recover", "x.mcap", "-o", s(&out), "--compression", "gzip"],
    ] {
        let o = cornerbot(&args);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("invalid value 'gzip'"), "{err}");
        assert!(err.contains("[possible values: none, lz4, zstd]"), "{err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // With --no-log there is no log to compress.
    let o = cornerbot(&[
        "run",
        "corridor",
        "--out",
        s(&out),
        "--no-log",
        "--log-compression",
        "lz4",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("cannot be used with"), "{}", text(&o).1);
    assert!(!out.exists());
}

#[cfg(unix)]
#[test]
fn a_board_run_records_a_compressed_log() {
    let dir = fresh_dir("board");
    let (mut vb, port) = common::virtual_board();
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--max-time",
        "60",
        "--out",
        s(&dir),
        "--log-compression",
        "lz4",
    ]);
    let _ = vb.kill();
    let _ = vb.wait();
    assert!(o.status.success(), "{}", text(&o).1);
    let log = dir.join("board.mcap");
    let inspected = json(&["inspect", s(&log), "--json"]);
    assert_eq!(
        inspected["chunk_compressions"].as_object().unwrap().len(),
        1
    );
    assert!(inspected["chunk_compressions"]["lz4"].as_u64().is_some());
    let o = cornerbot(&["replay", s(&log)]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(text(&o).0.contains("identical"), "{}", text(&o).0);
}

#[test]
fn python_mcap_reads_and_validates_compressed_run_logs() {
    if !require_python(&["mcap", "jsonschema", "zstandard", "lz4"]) {
        return;
    }
    let check = common::root().join("tools/mcap-check/check.py");
    for c in COMPRESSED {
        let log = corridor(&fresh_dir(&format!("python-{c}")), c);
        let counts = json(&["inspect", s(&log), "--json"]);
        let frames = counts["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|ch| ch["topic"] == "/cornerbot/frames")
            .map(|ch| ch["message_count"].as_u64().unwrap())
            .unwrap();
        let o = Command::new("python3")
            .arg(&check)
            .arg(&log)
            .arg("--count")
            .arg(format!("/cornerbot/frames={frames}"))
            .arg("--schema")
            .arg("/cornerbot/frames=cornerbot.SensorFrame")
            .output()
            .unwrap();
        let (out, err) = text(&o);
        assert!(o.status.success(), "{c}: check.py failed:\n{out}{err}");
        assert!(out.contains("all checks passed"), "{c}: {out}");
    }
}
