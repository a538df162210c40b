//! Ctrl-C finishes the log (issue 5, "Ctrl-C finishes the file properly"): `cornerbot run` on a
//! run that would go on for a long time gets SIGINT mid-run, stops at the next frame, and leaves
//! a complete, indexed log of everything up to there. SIGTERM (what Slurm's `scancel` and a job's
//! time limit send, and `kill` by default) and SIGHUP (a closed terminal or dropped ssh session)
//! do the same.

#![cfg(unix)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use testbed::runlog::{topic, LogReader};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ctrlc");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A run that takes minutes: the corridor ring for 100 laps with a mapper that never makes a
/// hypothesis (α so small that v_0 is never inside a confidence region; a β near 1 alone was
/// reached once, when a loaded machine delivered the Ctrl-C late), so only the time limit would
/// end it.
fn long_scenario(name: &str) -> PathBuf {
    let world = root().join("scenarios/paper/w5-corridor-loop.ron");
    let robot = root().join("assets/robots/paper.ron");
    let text = format!(
        r#"Scenario(
    name: "ctrlc-long",
    description: "A run that only Ctrl-C ends.",
    world: File({world:?}),
    robot: {robot:?},
    noise: HardFloor,
    seed: 5,
    limits: (max_time_s: 100000.0, max_laps: 100),
    physics: (physics_hz: 100, frame_period_us: 20000),
    circuit: (wall: Boundary, corner: 0, side: Right),
    start: Auto(follow_distance: 0.20, setback: 0.25),
    mapper: Some((alpha: 0.000000000001, beta: 0.999999999999)),
)
"#
    );
    let path = tmp(&format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn ctrl_c_finishes_the_log() {
    signal_finishes_the_log("INT");
}

#[test]
fn sigterm_finishes_the_log() {
    signal_finishes_the_log("TERM");
}

#[test]
fn sighup_finishes_the_log() {
    signal_finishes_the_log("HUP");
}

/// Send `signal` (a `kill -SIGNAL` name) to a long run once it is well under way, and check that
/// it stopped there with a complete log and a result saying so.
fn signal_finishes_the_log(signal: &str) {
    let scenario = long_scenario(&format!("long-{signal}"));
    let out = tmp(&format!("run-{signal}"));
    let log = out.join("run.mcap");
    let _ = std::fs::remove_file(&log);
    let mut child = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(["run", scenario.to_str().unwrap(), "--out"])
        .arg(&out)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cornerbot runs");

    // Wait until the run is well under way: 20 s of log time on disk (flushed every second).
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let frames = LogReader::open_partial(&log)
            .map(|p| p.log.frames().count())
            .unwrap_or(0);
        if frames >= 1000 {
            break;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended by itself ({status}) before SIG{signal}");
        }
        assert!(
            Instant::now() < deadline,
            "the run wrote too little in 120 s"
        );
    }

    let pid = child.id().to_string();
    let killed = Command::new("kill")
        .args([&format!("-{signal}"), &pid])
        .status()
        .unwrap();
    assert!(killed.success());
    let done = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{}: {err}", done.status);

    // A complete log: summary and index present, every message of the data section read.
    let reader = LogReader::open(&log).unwrap_or_else(|e| panic!("{e}\n{err}"));
    assert!(reader.is_data_complete());
    let frames = reader.frames().count();
    assert!(frames >= 1000, "{frames} frames");
    // Stopped by the signal, long before the limits (100 000 s = 5 000 000 frames).
    assert!(frames < 1_000_000, "{frames} frames");
    // Every frame's command is in, up to the last frame: nothing recorded was lost.
    assert_eq!(reader.commands().count(), frames);
    let last = reader.frames().last().unwrap().unwrap();
    assert_eq!(reader.end_time_ns(), Some(last.log_time_ns));
    assert!(reader
        .channel(topic::TF)
        .is_some_and(|c| c.message_count > 0));
    assert_eq!(reader.run_metadata().unwrap().scenario_name, "ctrlc-long");
    // The result says the run was stopped, not that it reached its time limit.
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["end"], "stopped", "{result}");
    eprintln!("stopped by SIG{signal} after {frames} frames; the log is complete");
}

/// A virtual board given SIGTERM (a service manager stopping it) ends as on Ctrl-C: it stops
/// serving, prints its report and exits with success, instead of dying mid-frame.
#[test]
fn sigterm_ends_a_virtual_board_with_its_report() {
    use std::io::{BufRead, BufReader};
    let mut vb = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(["virtual-board", "w2-l-room", "--lock-step"])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cornerbot runs");
    let mut line = String::new();
    BufReader::new(vb.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(
        line.starts_with("/dev/"),
        "no pseudo-terminal printed: {line:?}"
    );
    let pid = vb.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let done = vb.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{}: {err}", done.status);
    assert!(err.contains("virtual board ended"), "{err}");
}
