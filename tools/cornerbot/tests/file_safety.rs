//! What the commands refuse to overwrite: a run's own inputs and outputs, files that are not MCAP
//! logs, a log another run is writing, a damaged log being recovered, earlier board recordings,
//! and files in the way of a link.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{cornerbot, cornerbot_in, root};

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("file_safety")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scenario in `dir` whose world and robot are files beside it (copies of the bundled ones),
/// so a test that goes wrong cannot damage the repository's files.
fn scenario_in(dir: &Path) -> PathBuf {
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        dir.join("world.ron"),
    )
    .unwrap();
    std::fs::copy(
        root().join("assets/robots/paper.ron"),
        dir.join("robot.ron"),
    )
    .unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/physics/w1-room.ron"))
        .unwrap()
        .replace(
            "world: File(\"../paper/w1-room.ron\"),",
            "name: \"safety\", world: File(\"world.ron\"), robot: \"robot.ron\",",
        )
        .replace("max_time_s: 1000.0", "max_time_s: 5.0");
    assert!(
        text.contains("max_time_s: 5.0"),
        "the w1 scenario's time limit moved"
    );
    let path = dir.join("scenario.ron");
    std::fs::write(&path, text).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn run_log_refuses_the_runs_inputs_and_outputs() {
    let dir = fresh_dir("run-inputs");
    let scenario = scenario_in(&dir);
    let out = dir.join("out");
    let inputs = ["scenario.ron", "world.ron", "robot.ron"];
    let before: Vec<Vec<u8>> = inputs
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    // Other spellings of the same files: compared by identity, not by string.
    let spellings = [
        dir.join("scenario.ron"),
        dir.join(".").join("world.ron"),
        dir.join("../run-inputs/robot.ron"),
    ];
    for log in &spellings {
        let o = cornerbot(&["run", s(&scenario), "--out", s(&out), "--log", s(log)]);
        assert!(!o.status.success(), "--log {} accepted", log.display());
        assert!(stderr(&o).contains("refusing"), "{}", stderr(&o));
    }
    for (f, b) in inputs.iter().zip(&before) {
        assert_eq!(&std::fs::read(dir.join(f)).unwrap(), b, "{f} changed");
    }
    // The run's other outputs.
    for f in ["result.json", "map.svg", "belief.svg"] {
        let log = out.join(".").join(f);
        let o = cornerbot(&["run", s(&scenario), "--out", s(&out), "--log", s(&log)]);
        assert!(!o.status.success(), "--log {f} accepted");
        assert!(stderr(&o).contains("output"), "{}", stderr(&o));
    }
    assert!(!out.join("result.json").exists(), "something was written");
}

#[test]
fn run_log_replaces_an_mcap_log_but_no_other_file() {
    let dir = fresh_dir("run-replace");
    let scenario = scenario_in(&dir);
    let precious = dir.join("notes.txt");
    std::fs::write(&precious, "keep me\n").unwrap();
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("a")),
        "--log",
        s(&precious),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not an MCAP log"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "keep me\n");
    assert!(!dir.join("a/result.json").exists());

    // An earlier log (here just its magic) may be replaced: runs are reproducible.
    let old = dir.join("old.mcap");
    std::fs::write(&old, MCAP_MAGIC).unwrap();
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("b")),
        "--log",
        s(&old),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&old).unwrap().len() > 1000);
}

#[test]
fn run_log_refuses_a_log_another_run_is_writing() {
    let dir = fresh_dir("run-busy");
    let scenario = scenario_in(&dir);
    let log = dir.join("shared.mcap");
    let mut content = MCAP_MAGIC.to_vec();
    content.extend_from_slice(b"another run's data so far");
    std::fs::write(&log, &content).unwrap();
    // This process stands for the other run: it holds the lock a recorder takes.
    let other = std::fs::OpenOptions::new().write(true).open(&log).unwrap();
    other.try_lock().expect("the test takes the log's lock");
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("a/b/c")),
        "--log",
        s(&log),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("another run is writing this log"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read(&log).unwrap(),
        content,
        "the other run's log was touched"
    );
    // The refused run leaves no empty output folders behind, parents included.
    assert!(!dir.join("a").exists(), "the refused run left its folders");
    // An output folder that existed before is kept, even empty.
    std::fs::create_dir(dir.join("kept")).unwrap();
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("kept")),
        "--log",
        s(&log),
    ]);
    assert!(!o.status.success());
    assert!(dir.join("kept").is_dir());
    // An output "folder" that is a file is named as such (not "File exists").
    std::fs::write(dir.join("plain"), "x").unwrap();
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("plain")),
        "--no-log",
    ]);
    assert!(
        stderr(&o).contains("exists and is not a folder"),
        "{}",
        stderr(&o)
    );
    drop(other);
}

#[test]
fn run_default_folder_names_the_noise_profile() {
    let dir = fresh_dir("run-noise");
    let scenario = scenario_in(&dir);
    for noise in ["ideal", "paper:8"] {
        let o = cornerbot_in(&dir, &["run", s(&scenario), "--noise", noise, "--no-log"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert!(dir.join("out/run-safety-seed1-ideal/result.json").is_file());
    assert!(dir
        .join("out/run-safety-seed1-paper-8/result.json")
        .is_file());
}

/// A log with one chunk of messages, made by a short run.
fn short_log(dir: &Path) -> PathBuf {
    let scenario = scenario_in(dir);
    let log = dir.join("victim.mcap");
    let o = cornerbot(&[
        "run",
        s(&scenario),
        "--out",
        s(&dir.join("out")),
        "--log",
        s(&log),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    log
}

#[test]
fn recover_refuses_the_input_by_identity_and_non_mcap_outputs() {
    let dir = fresh_dir("recover");
    let log = short_log(&dir);
    let original = std::fs::read(&log).unwrap();
    let parent = dir.file_name().unwrap().to_str().unwrap();
    for spelling in [
        dir.join(".").join("victim.mcap"),
        dir.join("..").join(parent).join("victim.mcap"),
    ] {
        let o = cornerbot(&["recover", s(&log), "-o", s(&spelling)]);
        assert!(!o.status.success(), "-o {} accepted", spelling.display());
        assert!(stderr(&o).contains("damaged input"), "{}", stderr(&o));
    }
    // Relative to the working directory.
    let o = cornerbot_in(&dir, &["recover", "victim.mcap", "-o", "./victim.mcap"]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&log).unwrap(), original);

    let precious = dir.join("precious.txt");
    std::fs::write(&precious, "keep me\n").unwrap();
    let o = cornerbot(&["recover", s(&log), "-o", s(&precious)]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not an MCAP log"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&precious).unwrap(), "keep me\n");

    // Another MCAP file may be replaced.
    let fixed = dir.join("fixed.mcap");
    std::fs::write(&fixed, MCAP_MAGIC).unwrap();
    let o = cornerbot(&["recover", s(&log), "-o", s(&fixed)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(&fixed).unwrap().len() > 1000);
}

#[test]
fn recover_fails_and_writes_nothing_when_no_message_is_kept() {
    let dir = fresh_dir("recover-empty");
    let input = dir.join("empty.mcap");
    std::fs::write(&input, MCAP_MAGIC).unwrap();
    let output = dir.join("empty.recovered.mcap");
    let o = cornerbot(&["recover", s(&input), "-o", s(&output)]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("no message could be kept"),
        "{}",
        stderr(&o)
    );
    assert!(!output.exists());
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "a file was left"
    );
}

#[cfg(unix)]
#[test]
fn virtual_board_link_refuses_a_file_that_is_not_a_symlink() {
    let dir = fresh_dir("link");
    let link = dir.join("dev.txt");
    std::fs::write(&link, "keep me\n").unwrap();
    let o = cornerbot(&[
        "virtual-board",
        "scenarios/physics/w1-room.ron",
        "--link",
        s(&link),
        "--time-limit",
        "0.1",
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not a symlink"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&link).unwrap(), "keep me\n");

    // An earlier link is re-pointed.
    let old = dir.join("old-link");
    std::os::unix::fs::symlink("/nonexistent/pty", &old).unwrap();
    let o = cornerbot(&[
        "virtual-board",
        "scenarios/physics/w1-room.ron",
        "--link",
        s(&old),
        "--time-limit",
        "0.1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(
        std::fs::read_link(&old).unwrap(),
        PathBuf::from("/nonexistent/pty")
    );
}

#[cfg(unix)]
#[test]
fn board_never_replaces_an_earlier_recording() {
    let dir = fresh_dir("board");
    let earlier = dir.join("board.mcap");
    std::fs::write(&earlier, b"\x89MCAP0\r\nan earlier board run").unwrap();
    let explicit = dir.join("mine.mcap");
    std::fs::write(&explicit, MCAP_MAGIC).unwrap();

    // An explicit --log that exists is refused before the port is opened.
    let o = cornerbot(&[
        "board",
        "--port",
        "/nonexistent/port",
        "--log",
        s(&explicit),
    ]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("mine.mcap") && err.contains("--log"), "{err}");
    assert_eq!(std::fs::read(&explicit).unwrap(), MCAP_MAGIC);

    // A board that cannot be reached leaves no log behind (so no board-N is used up).
    let unreached = dir.join("unreached.mcap");
    let o = cornerbot(&[
        "board",
        "--port",
        "/nonexistent/port",
        "--log",
        s(&unreached),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("/nonexistent/port"), "{}", stderr(&o));
    assert!(!unreached.exists());

    // The default name picks the first free board-N.mcap and says so.
    let (mut vb, port) = common::virtual_board();
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--max-time",
        "5",
        "--out",
        s(&dir),
    ]);
    let _ = vb.kill();
    let _ = vb.wait();
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("board-2.mcap"), "{err}");
    assert_eq!(
        std::fs::read(&earlier).unwrap(),
        b"\x89MCAP0\r\nan earlier board run"
    );
    assert!(dir.join("board-2.mcap").is_file());
}

/// No output may replace one of the command's inputs, nor another output's file: each command
/// refuses before anything is written, and the input is left as it was.
#[test]
fn outputs_never_replace_the_inputs_or_each_other() {
    let dir = fresh_dir("outputs-vs-inputs");
    let scenario = scenario_in(&dir);
    let (world, robot) = (dir.join("world.ron"), dir.join("robot.ron"));
    let before: Vec<Vec<u8>> = [&scenario, &world, &robot]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    let refused = |args: &[&str], says: &str| {
        let o = cornerbot(args);
        assert!(!o.status.success(), "{args:?} was not refused");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    };
    let (sc, w, r) = (s(&scenario), s(&world), s(&robot));
    refused(
        &["sweep", w, "--runs", "1", "--json", w, "-q"],
        "that is the world file",
    );
    refused(
        &["sweep", w, "--runs", "1", "--csv", w, "-q"],
        "that is the world file",
    );
    let a = dir.join("a.json");
    refused(
        &[
            "sweep",
            w,
            "--runs",
            "1",
            "--json",
            s(&a),
            "--csv",
            s(&a),
            "-q",
        ],
        "also the --json file",
    );
    refused(
        &["trace", w, "--json", w, "--out", s(&dir.join("t"))],
        "that is the world file",
    );
    refused(
        &["sweep", "--physics", sc, "--runs", "1", "--json", sc, "-q"],
        "that is the scenario file",
    );
    refused(
        &["sweep", "--physics", sc, "--runs", "1", "--svg", r, "-q"],
        "that is the robot file of scenario safety",
    );
    refused(
        &[
            "compare", sc, "--noise", "ideal", "--runs", "1", "--json", w, "-q",
        ],
        "that is the world file of scenario safety",
    );
    let after: Vec<Vec<u8>> = [&scenario, &world, &robot]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(before == after, "an input was changed");
    assert!(!a.exists());
}
