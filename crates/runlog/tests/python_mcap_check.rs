//! Independent check (issue: "CI reads a log … with the Python `mcap` package"): a log written by
//! our recorder is read by the reference Python MCAP reader and every JSON message is validated
//! against its channel's schema by `tools/mcap-check/check.py`.
//!
//! Needs `python3` with the PyPI packages `mcap` and `jsonschema` (`.ci/run` installs them). Where
//! they are missing the test says so and passes — except under CI (`CI` set), where it fails.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::python::require_python;
use common::synthetic;

fn tools() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/mcap-check")
}

#[test]
fn python_mcap_reads_and_validates_our_log() {
    if !require_python(&["mcap", "jsonschema"]) {
        return;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("python_mcap_check");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("sample.mcap");
    let expect = dir.join("sample.expect.json");
    let seed = 7;
    let mut rec = cornerbot_runlog::Recorder::create(&log, synthetic::config(seed)).unwrap();
    let written = synthetic::record(&mut rec, seed, 5 * synthetic::FRAMES_PER_S, |_| {}).unwrap();
    rec.finish().unwrap();
    std::fs::write(
        &expect,
        serde_json::to_string_pretty(&synthetic::expectation(&written, seed)).unwrap(),
    )
    .unwrap();

    let out = Command::new("python3")
        .arg(tools().join("check.py"))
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
    assert!(out.status.success(), "check.py failed:\n{text}");
}

#[test]
fn python_checker_passes_its_own_tests() {
    if !require_python(&["mcap", "jsonschema"]) {
        return;
    }
    let out = Command::new("python3")
        .arg(tools().join("test_check.py"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "test_check.py failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
