//! A full disk, a full standard output or standard error, and outputs that are devices or FIFOs:
//! every command fails with an error that names what could not be written, or writes what it can,
//! and never leaves a cut file under an output's name nor loses an earlier one.
//!
//! A full disk is made without privileges: `ulimit -f` (RLIMIT_FSIZE, with SIGXFSZ ignored) makes
//! every write past a size fail with EFBIG, as a quota does, and `/dev/full` fails every write with
//! ENOSPC. The one test that needs a real small file system mounts a tmpfs, and skips, saying
//! why, where mounting is not permitted.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use common::{fresh_dir, root, text};

const GROUP: &str = "disk_full_qa";

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `/dev/full`, opened for writing, as a standard stream.
fn dev_full() -> Stdio {
    Stdio::from(
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full"),
    )
}

/// `cornerbot ARGS` in the repository root with standard output and error as given.
fn cornerbot_with(args: &[&str], stdout: Stdio, stderr: Stdio) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(root())
        .stdout(stdout)
        .stderr(stderr)
        .output()
        .expect("cornerbot runs")
}

/// `cornerbot ARGS` on a "disk" where no file may grow past `kib` KiB (`ulimit -f`).
fn cornerbot_limited(kib: u32, args: &[&str]) -> Output {
    // dash's and bash's `ulimit -f` count different blocks: POSIX sh (dash) counts 512 bytes.
    let blocks = kib * 2;
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "trap '' XFSZ; ulimit -f {blocks} 2>/dev/null || ulimit -f {kib}; exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("sh runs")
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A failure with exit code 1 (not a panic's 101); its standard error.
fn failed(o: &Output, what: &str) -> String {
    let err = text(o).1;
    assert_eq!(o.status.code(), Some(1), "{what}: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    err
}

/// The log of one short L-room run, made the first time a test asks for it.
fn log() -> &'static Path {
    static LOG: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    LOG.get_or_init(|| {
        let dir = fresh_dir(GROUP, "log");
        let o = common::cornerbot(&["run", "w2-l-room", "--out", s(&dir)]);
        assert!(o.status.success(), "{}", text(&o).1);
        dir.join("run.mcap")
    })
}

#[test]
fn a_full_standard_output_is_an_error_that_names_it() {
    let log = s(log());
    let dir = fresh_dir(GROUP, "stdout");
    let recovered = dir.join("r.mcap");
    let run_out = dir.join("run");
    let trace_out = dir.join("trace");
    let commands: [&[&str]; 8] = [
        &["sweep", "w1", "--runs", "1", "-q"],
        &["sweep", "w1", "--runs", "1", "-q", "--json", "-"],
        &["inspect", log],
        &["inspect", "--json", log],
        &["replay", "--json", log],
        &["recover", log, "-o", s(&recovered), "--json"],
        &[
            "run",
            "w2-l-room",
            "--no-log",
            "--json",
            "--out",
            s(&run_out),
        ],
        &["trace", "w1", "--json", "-", "--out", s(&trace_out)],
    ];
    for args in commands {
        let o = cornerbot_with(args, dev_full(), Stdio::piped());
        let err = failed(&o, &args.join(" "));
        assert!(
            err.contains("standard output") && err.contains("No space left on device"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn outputs_that_are_devices_or_fifos_are_written_not_truncated() {
    let sweep = |json: &str| {
        cornerbot_with(
            &["sweep", "w1", "--runs", "1", "-q", "--json", json],
            Stdio::piped(),
            Stdio::piped(),
        )
    };
    // A device takes the text as it comes: no truncation first (ftruncate fails on it).
    let o = sweep("/dev/null");
    assert!(o.status.success(), "{}", text(&o).1);
    let o = sweep("/dev/stdout");
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(text(&o).0.contains("\"sigmas\""), "{}", text(&o).0);
    let err = failed(&sweep("/dev/full"), "--json /dev/full");
    assert!(
        err.contains("/dev/full") && err.contains("No space left on device"),
        "{err}"
    );

    // A FIFO, read by another process.
    let dir = fresh_dir(GROUP, "fifo");
    let fifo = dir.join("json");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let o = sweep(s(&fifo));
    assert!(o.status.success(), "{}", text(&o).1);
    let json: serde_json::Value = serde_json::from_str(&reader.join().unwrap()).unwrap();
    assert_eq!(json["runs"], 1, "{json}");
}

#[test]
fn a_file_that_cannot_be_written_whole_keeps_the_earlier_one() {
    let dir = fresh_dir(GROUP, "sweep");
    let json = dir.join("fig3.json");
    std::fs::write(&json, "an earlier result\n").unwrap();
    // The JSON of 3 runs a cell is far more than 4 KiB; the CSV and picture are never reached.
    let o = cornerbot_limited(
        4,
        &[
            "sweep",
            "--runs",
            "3",
            "-q",
            "--json",
            s(&json),
            "--csv",
            s(&dir.join("fig3.csv")),
            "--svg",
            s(&dir.join("fig3.svg")),
        ],
    );
    let err = failed(&o, "sweep");
    assert!(
        err.contains(s(&json)) && err.contains("File too large"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(&json).unwrap(),
        "an earlier result\n"
    );
    // Nothing half-written beside it, and no empty file for the outputs not reached.
    assert_eq!(names(&dir), ["fig3.json"]);
}

#[test]
fn a_run_or_trace_never_leaves_a_cut_output() {
    // result.json (about 1.5 MB) is written first and does not fit in 64 KiB.
    let dir = fresh_dir(GROUP, "run");
    let o = cornerbot_limited(64, &["run", "w2-l-room", "--no-log", "--out", s(&dir)]);
    let err = failed(&o, "run");
    assert!(
        err.contains(s(&dir.join("result.json"))) && err.contains("File too large"),
        "{err}"
    );
    assert!(
        names(&dir).iter().all(|n| !n.starts_with("result.json")),
        "{:?}",
        names(&dir)
    );

    // σ% 16 leaves w1 undecided for ten laps: far more trace than 4 KiB.
    let dir = fresh_dir(GROUP, "trace");
    let jsonl = dir.join("trace.jsonl");
    let o = cornerbot_limited(
        4,
        &[
            "trace",
            "w1",
            "--sigma",
            "16",
            "--seed",
            "1",
            "--json",
            s(&jsonl),
            "--out",
            s(&dir),
        ],
    );
    let err = failed(&o, "trace");
    assert!(
        err.contains(s(&jsonl)) && err.contains("File too large"),
        "{err}"
    );
    assert_eq!(names(&dir), Vec::<String>::new());
}

#[test]
fn a_full_standard_error_loses_no_result() {
    let dir = fresh_dir(GROUP, "stderr");
    let json = dir.join("fig3.json");
    let o = cornerbot_with(
        &["sweep", "w1", "--runs", "1", "-q", "--json", s(&json)],
        Stdio::null(),
        dev_full(),
    );
    assert!(o.status.success(), "{:?}", o.status);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(written["runs"], 1);

    let out = dir.join("run");
    let o = cornerbot_with(
        &["run", "w2-l-room", "--no-log", "--out", s(&out)],
        Stdio::null(),
        dev_full(),
    );
    assert!(o.status.success(), "{:?}", o.status);
    assert_eq!(names(&out), ["belief.svg", "map.svg", "result.json"]);

    // `trace` too: its summary on a full standard error does not fail a trace whose files are
    // written.
    let out = dir.join("trace");
    let o = cornerbot_with(
        &["trace", "w1", "--out", s(&out)],
        Stdio::null(),
        dev_full(),
    );
    assert!(o.status.success(), "{:?}", o.status);
    assert_eq!(names(&out), ["belief.svg", "trace.jsonl"]);
}

/// A tmpfs of `size` mounted at `dir` until dropped, or why it could not be mounted.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Result<Self, String> {
        let o = Command::new("mount")
            .args([
                "-t",
                "tmpfs",
                "-o",
                &format!("size={size}"),
                "tmpfs",
                s(dir),
            ])
            .output()
            .map_err(|e| format!("mount: {e}"))?;
        if !o.status.success() {
            return Err(String::from_utf8_lossy(&o.stderr).trim().to_owned());
        }
        Ok(Self(dir.to_owned()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_log_that_fills_a_real_disk_is_named_and_recoverable() {
    let mnt = fresh_dir(GROUP, "tmpfs");
    let disk = match Tmpfs::mount(&mnt, "1m") {
        Ok(d) => d,
        Err(why) => {
            eprintln!("skipped: cannot mount a tmpfs ({why})");
            return;
        }
    };
    let out = mnt.join("out");
    let o = common::cornerbot(&["run", "w2-l-room", "--out", s(&out)]);
    let err = failed(&o, "run");
    let log = out.join("run.mcap");
    assert!(
        err.contains(s(&log)) && err.contains("No space left on device"),
        "{err}"
    );
    // No result is claimed for a run whose log could not be finished.
    assert_eq!(names(&out), ["run.mcap"]);
    let copy = fresh_dir(GROUP, "tmpfs-copy").join("run.mcap");
    std::fs::copy(&log, &copy).unwrap();
    drop(disk);

    let o = common::cornerbot(&["recover", s(&copy), "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let report: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert!(
        report["messages_recovered"].as_u64().unwrap() > 1000,
        "{report}"
    );
}

#[test]
fn a_failed_rerun_leaves_no_earlier_result_beside_its_log() {
    // A finished run, then another run into the same folder whose log outgrows a 64 KiB quota.
    let dir = fresh_dir(GROUP, "rerun");
    let o = common::cornerbot(&["run", "w2-l-room", "--seed", "2", "--out", s(&dir)]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(dir.join("result.json").is_file());
    let o = cornerbot_limited(64, &["run", "w2-l-room", "--seed", "7", "--out", s(&dir)]);
    let err = failed(&o, "run");
    assert!(
        err.contains(s(&dir.join("run.mcap")))
            && err
                .contains("the run's results (map.svg, belief.svg, result.json) were not written"),
        "{err}"
    );
    // Only the new run's partial log is left: no result of seed 2 that a script would pair with
    // the log of seed 7.
    assert_eq!(names(&dir), ["run.mcap"]);
}
