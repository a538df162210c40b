//! The reference firmware and its simavr harness, built once per test binary for the tests that
//! run them (`simavr.rs`, `firmware_fuzz.rs`). Without the AVR toolchain or simavr they are
//! skipped with a visible message — unless `CI` is set, where that is a failure.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The Debian packages the tests need.
pub const TOOLS: &str = "gcc-avr avr-libc simavr libsimavr-dev make gcc";

fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

fn have(cmd: &str, arg: &str) -> bool {
    Command::new(cmd)
        .arg(arg)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Build firmware, harness and the host-side C checks into `build_dir` (under the target's
/// temporary directory; each test binary has its own, so they may build at the same time).
/// Returns (harness, firmware ELF); `None` means "skip" (`suite` names the tests skipped).
pub fn build(suite: &str, build_dir: &str) -> Option<(PathBuf, PathBuf)> {
    let tools = have("avr-gcc", "--version")
        && have("make", "--version")
        && have("cc", "--version")
        && Path::new("/usr/include/simavr/sim_avr.h").exists();
    if !tools {
        assert!(
            !in_ci(),
            "CI is set but the AVR toolchain or simavr is missing: apt-get install -y {TOOLS}"
        );
        // Written to the stderr handle, not with eprintln!, so the test harness does not
        // capture it: the skip must be visible.
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED firmware-bridge {suite} tests: avr-gcc/simavr not found \
             (apt-get install -y {TOOLS}); set CI=true to make this an error"
        );
        return None;
    }
    let firmware = Path::new(env!("CARGO_MANIFEST_DIR")).join("firmware");
    let build = Path::new(env!("CARGO_TARGET_TMPDIR")).join(build_dir);
    let out = Command::new("make")
        .arg("-C")
        .arg(&firmware)
        .arg(format!("BUILD={}", build.display()))
        .args(["all", "harness", "check"])
        .output()
        .expect("run make");
    assert!(
        out.status.success(),
        "firmware build failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some((build.join("harness"), build.join("cornerbot.elf")))
}
