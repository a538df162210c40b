//! Foxglove's own check (issue 5, "viewable in Foxglove"): a log written by our recorder,
//! uncompressed and with lz4 and zstd chunks, is read by Foxglove's TypeScript MCAP reader
//! (`@mcap/core`'s indexed reader, with Foxglove's wasm lz4/zstd decoders) and every message of a
//! `foxglove.*` channel is validated against the official schema of `@foxglove/schemas` by
//! `tools/foxglove-check/check.mjs`, which also compares the schemas the log embeds with them.
//!
//! Needs `node` and `npm`; the test runs `npm ci` in `tools/foxglove-check` when its
//! `node_modules` was not installed from the current `package-lock.json` (a copy of the lock file
//! in `node_modules` marks a finished install). Where node or npm is missing or the install fails
//! the test says so and passes — except under CI (`CI` set), where it fails.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;

use common::synthetic;
use cornerbot_runlog::{Compression, Recorder, RecorderConfig};

fn tool() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/foxglove-check")
}

fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn run(cmd: &mut Command, what: &str) -> Result<Output, String> {
    cmd.output()
        .map_err(|e| format!("{what} not runnable: {e}"))
}

/// `npm ci` unless `node_modules` already holds the install of the current lock file.
fn install(dir: &Path) -> Result<(), String> {
    run(Command::new("node").arg("--version"), "node")?;
    run(Command::new("npm").arg("--version"), "npm")?;
    let lock = std::fs::read(dir.join("package-lock.json"))
        .map_err(|e| format!("{}: {e}", dir.join("package-lock.json").display()))?;
    let stamp = dir.join("node_modules/.cornerbot-installed-lock.json");
    if std::fs::read(&stamp).is_ok_and(|s| s == lock) {
        return Ok(());
    }
    let out = run(
        Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund"])
            .current_dir(dir),
        "npm",
    )?;
    if !out.status.success() {
        return Err(format!(
            "npm ci in {} failed:\n{}",
            dir.display(),
            text(&out)
        ));
    }
    std::fs::write(&stamp, &lock).map_err(|e| format!("{}: {e}", stamp.display()))
}

/// Whether the checker can run: installs it once per test binary; skips (or fails under CI).
fn require_checker() -> bool {
    static READY: Mutex<Option<Result<(), String>>> = Mutex::new(None);
    let mut ready = READY.lock().unwrap_or_else(|e| e.into_inner());
    let result = ready.get_or_insert_with(|| install(&tool())).clone();
    match result {
        Ok(()) => true,
        Err(why) if std::env::var_os("CI").is_some() => {
            panic!("{why}\n(CI must run this check: it needs node and npm, and `npm ci` in tools/foxglove-check)")
        }
        Err(why) => {
            eprintln!("SKIPPED: {why}");
            false
        }
    }
}

/// Records 5 s of the synthetic run (every channel the recorder has) with `compression`.
fn record(name: &str, compression: Compression) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("foxglove_npm_check");
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join(name);
    let seed = 11;
    let config = RecorderConfig {
        compression,
        ..synthetic::config(seed)
    };
    let mut rec = Recorder::create(&log, config).unwrap();
    synthetic::record(&mut rec, seed, 5 * synthetic::FRAMES_PER_S, |_| {}).unwrap();
    rec.finish().unwrap();
    log
}

fn check(logs: &[PathBuf]) -> String {
    let out = Command::new("node")
        .arg(tool().join("check.mjs"))
        .args(logs)
        .output()
        .unwrap();
    let text = text(&out);
    assert!(out.status.success(), "check.mjs failed:\n{text}");
    text
}

#[test]
fn foxglove_libraries_read_and_validate_our_logs() {
    if !require_checker() {
        return;
    }
    let logs = [
        record("none.mcap", Compression::None),
        record("lz4.mcap", Compression::Lz4),
        record("zstd.mcap", Compression::Zstd),
    ];
    let out = check(&logs);
    for c in ["none", "lz4", "zstd"] {
        assert!(
            out.contains(&format!("(compression: {c})")),
            "no {c} log read:\n{out}"
        );
    }
    // Every Foxglove channel the recorder has was checked, and each message of each was valid.
    for (topic, schema) in [
        ("/tf", "foxglove.FrameTransforms"),
        ("/odom", "foxglove.PoseInFrame"),
        ("/ground_truth", "foxglove.PoseInFrame"),
        ("/scene/walls", "foxglove.SceneUpdate"),
        ("/scene/map", "foxglove.SceneUpdate"),
        ("/log", "foxglove.Log"),
    ] {
        let rows: Vec<&str> = out
            .lines()
            .filter(|l| l.split_whitespace().next() == Some(topic))
            .collect();
        assert_eq!(rows.len(), 3, "{topic} not listed once per log:\n{out}");
        for row in rows {
            assert!(row.contains(schema), "{topic} is not {schema}: {row}");
            assert!(
                row.contains("embedded schema same"),
                "{topic} schema differs: {row}"
            );
            let (valid, all) = row
                .split_whitespace()
                .find_map(|w| {
                    let (v, a) = w.split_once('/')?;
                    (v.parse::<u64>().is_ok() && a.parse::<u64>().is_ok()).then_some((v, a))
                })
                .unwrap_or_else(|| panic!("no valid/all count in {row}"));
            assert_eq!(valid, all, "{topic}: invalid messages: {row}");
            assert_ne!(all, "0", "{topic}: no message: {row}");
        }
    }
    assert!(
        out.lines()
            .any(|l| l.trim_start().starts_with("/scan/") && l.contains("foxglove.LaserScan")),
        "no scan channel checked:\n{out}"
    );
    assert!(out.contains("foxglove-check: all checks passed"), "{out}");
}

#[test]
fn foxglove_checker_passes_its_own_tests() {
    if !require_checker() {
        return;
    }
    let out = Command::new("node")
        .args(["--test", "test.mjs"])
        .current_dir(tool())
        .output()
        .unwrap();
    assert!(out.status.success(), "node --test failed:\n{}", text(&out));
}
