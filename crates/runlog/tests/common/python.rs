//! The Python packages an independent check needs (`tools/mcap-check`): present, or the test is
//! skipped — except under CI (`CI` set), where a missing package fails the test, since `.ci/run`
//! installs them. Shared with the cornerbot CLI tests (`#[path]`).

use std::process::Command;

/// Whether `python3` imports every module of `modules` (`"mcap"`, `"lz4.frame"`, …). If not:
/// under CI, panics naming what to `pip install`; elsewhere prints `SKIPPED: …` and returns
/// false.
pub fn require_python(modules: &[&str]) -> bool {
    let why = match Command::new("python3")
        .args(["-c", &format!("import {}", modules.join(", "))])
        .output()
    {
        Ok(out) if out.status.success() => return true,
        Ok(out) => format!(
            "python3 lacks one of {}: {}",
            modules.join(", "),
            String::from_utf8_lossy(&out.stderr).trim()
        ),
        Err(e) => format!("python3 not runnable: {e}"),
    };
    if std::env::var_os("CI").is_some() {
        // The pip package of each module is its top-level name (mcap, jsonschema, zstandard, lz4).
        let mut packages: Vec<&str> = modules
            .iter()
            .map(|m| m.split('.').next().unwrap())
            .collect();
        packages.dedup();
        panic!(
            "{why} (CI must run this check: pip install {})",
            packages.join(" ")
        );
    }
    eprintln!("SKIPPED: {why}");
    false
}
