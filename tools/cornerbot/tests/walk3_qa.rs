//! Walk 3: the hardware side and the log tools as a new user meets them. First-day mistakes
//! (a file or folder in the wrong place, a scenario given as the robot, parts of two
//! comparisons) get errors that name the flag, the file and the reason, before a board is
//! connected to.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{cornerbot, cornerbot_in, fails, root, s, text, Scratch};

/// A scratch folder of this test file (in the system's temporary directory), removed when
/// the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::outside("cornerbot-walk3", name)
}

/// A port that cannot be opened: any error about it comes after the checks of the arguments.
const NO_PORT: &str = "/dev/cornerbot-walk3-no-such-port";

/// `cornerbot ARGS` fails; its standard error.
#[test]
fn a_board_log_folder_that_is_a_file_is_refused_before_the_port_is_opened() {
    let tmp = scratch("out-file");
    let file = tmp.join("notes.txt");
    std::fs::write(&file, "my notes\n").unwrap();
    let e = fails(&["board", "--port", NO_PORT, "--out", s(&file)]);
    assert!(
        e.contains(&format!("--out {}: exists and is not a folder", s(&file))),
        "{e}"
    );
    assert!(!e.contains("opening the board"), "{e}");
    let below = file.join("sub");
    let e = fails(&["board", "--port", NO_PORT, "--out", s(&below)]);
    assert!(
        e.contains(&format!(
            "--out {}: {} exists and is not a folder",
            s(&below),
            s(&file)
        )),
        "{e}"
    );
    let log = file.join("run.mcap");
    let e = fails(&["board", "--port", NO_PORT, "--log", s(&log)]);
    assert!(
        e.contains(&format!(
            "--log {}: {} exists and is not a folder",
            s(&log),
            s(&file)
        )),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "my notes\n");
    // A folder that does not exist yet is still made by the run: only the port fails here.
    let e = fails(&[
        "board",
        "--port",
        NO_PORT,
        "--out",
        s(&tmp.join("new/board")),
    ]);
    assert!(e.contains("opening the board"), "{e}");
    assert!(
        !tmp.join("new").exists(),
        "a board that was never reached left a folder"
    );
}

#[test]
fn a_robot_that_is_a_folder_a_scenario_or_a_world_is_named_as_such() {
    let e = fails(&["board", "--port", NO_PORT, "--robot", "assets/robots"]);
    assert!(
        e.contains("--robot assets/robots: a folder, not a robot description"),
        "{e}"
    );
    assert!(e.contains("--robot assets/robots/paper.ron"), "{e}");
    let e = fails(&[
        "board",
        "--port",
        NO_PORT,
        "--robot",
        "scenarios/physics/w2-l-room.ron",
    ]);
    assert!(
        e.contains("w2-l-room.ron: this is a scenario file, not a robot description"),
        "{e}"
    );
    assert!(e.contains("`robot:` field"), "{e}");
    let e = fails(&[
        "board",
        "--port",
        NO_PORT,
        "--robot",
        "scenarios/paper/w2-l-room.ron",
    ]);
    assert!(
        e.contains("w2-l-room.ron: this is a world file, not a robot description"),
        "{e}"
    );
    assert!(!e.contains("opening the board"), "{e}");
}

#[test]
fn log_commands_given_a_folder_name_the_logs_in_it() {
    let tmp = scratch("log-folder");
    let out = tmp.join("board");
    std::fs::create_dir_all(&out).unwrap();
    // Not read: only the names are listed, sorted.
    std::fs::write(out.join("board.mcap"), b"x").unwrap();
    std::fs::write(out.join("board-2.mcap"), b"x").unwrap();
    std::fs::write(out.join("notes.txt"), b"x").unwrap();
    for command in ["inspect", "replay", "recover"] {
        let e = fails(&[command, s(&out)]);
        assert!(
            e.contains(&format!(
                "{}: a folder, not a log file; give one of its logs: {}, {}",
                s(&out),
                s(&out.join("board-2.mcap")),
                s(&out.join("board.mcap"))
            )),
            "{command}: {e}"
        );
        assert!(!e.contains("notes.txt") && !e.contains("os error"), "{e}");
    }
    let empty = tmp.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let e = fails(&["inspect", s(&empty)]);
    assert!(
        e.contains(&format!(
            "{}: a folder, not a log file (it holds no .mcap file)",
            s(&empty)
        )),
        "{e}"
    );
}

#[test]
fn recover_of_a_complete_log_says_nothing_was_lost() {
    let tmp = scratch("recover-complete");
    let o = cornerbot(&["run", "w2-l-room", "--out", s(&tmp.0), "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let out = tmp.join("copy.mcap");
    let o = cornerbot(&["recover", s(&tmp.join("run.mcap")), "-o", s(&out)]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        stdout.contains("the input was complete: no damage"),
        "{stdout}"
    );
    assert!(!stdout.contains("(damaged, or after"), "{stdout}");
    // The output is still written, and whole.
    let o = cornerbot(&["inspect", s(&out)]);
    assert!(text(&o).0.contains("status:    complete"), "{}", text(&o).0);
}

#[test]
fn merge_names_a_log_or_a_folder_among_the_parts_as_not_a_part_file() {
    let tmp = scratch("merge-not-part");
    let log = tmp.join("board.mcap");
    let mut bytes = b"\x89MCAP0\r\n".to_vec();
    bytes.extend_from_slice(&[0xff, 0x00, 0x13]);
    std::fs::write(&log, bytes).unwrap();
    let e = fails(&["merge", s(&log), s(&tmp.join("part-1.json"))]);
    assert!(
        e.contains(&format!(
            "{}: not a part file (written by `--shard K/N --json FILE`): it is an MCAP log",
            s(&log)
        )),
        "{e}"
    );
    assert!(!e.contains("UTF-8"), "{e}");
    let e = fails(&["merge", s(&tmp.0), s(&log)]);
    assert!(
        e.contains(&format!(
            "{}: not a part file (written by `--shard K/N --json FILE`): it is a folder",
            s(&tmp.0)
        )),
        "{e}"
    );
}

#[test]
fn merge_of_parts_of_two_scenarios_names_the_scenarios() {
    let tmp = scratch("merge-two-scenarios");
    let part = |scenario: &str, shard: &str, file: &str| {
        let path = tmp.join(file);
        let o = cornerbot(&[
            "compare",
            scenario,
            "--noise",
            "ideal",
            "--runs",
            "1",
            "--shard",
            shard,
            "--json",
            s(&path),
            "-q",
        ]);
        assert!(o.status.success(), "{}", text(&o).1);
        path
    };
    let a = part("w1-room", "0/2", "part-0.json");
    let b = part("w2-l-room", "1/2", "part-1.json");
    let e = fails(&["merge", s(&a), s(&b)]);
    assert!(
        e.contains(&format!(
            "{}: not the same sweep as {}: header.scenarios[0].name: \"w2-l-room\" here, \"w1-room\" in",
            s(&b),
            s(&a)
        )),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn a_virtual_board_link_in_a_missing_folder_names_the_flag_and_the_folder() {
    let tmp = scratch("link");
    let link = tmp.join("no-such-folder/cornerbot");
    let mut vb = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args([
            "virtual-board",
            "w2-l-room",
            "--link",
            s(&link),
            "--time-limit",
            "5",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while vb.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let _ = vb.kill();
            panic!("the virtual board served despite its link");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = vb.wait_with_output().unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{err}");
    assert!(
        err.contains(&format!(
            "--link {}: the folder {} does not exist",
            s(&link),
            s(&tmp.join("no-such-folder"))
        )),
        "{err}"
    );
    assert!(out.is_empty(), "a pseudo-terminal was announced: {out}");
    let file = tmp.join("file");
    std::fs::write(&file, "").unwrap();
    let o = cornerbot_in(
        &root(),
        &[
            "virtual-board",
            "w2-l-room",
            "--link",
            s(&file.join("x")),
            "--time-limit",
            "5",
        ],
    );
    let err = text(&o).1;
    assert!(
        err.contains(&format!(
            "--link {}: {} is not a folder",
            s(&file.join("x")),
            s(&file)
        )),
        "{err}"
    );
}

#[test]
fn a_bad_sigma_or_time_limit_is_refused_before_the_board_is_connected_to() {
    // Found only by the run before: after the handshake, with an empty log already recorded.
    for (flag, shown) in [
        ("--sigma=0", "--sigma 0: "),
        ("--sigma=-5", "--sigma -5: "),
        ("--sigma=nan", "--sigma NaN: "),
        (
            "--max-time=0",
            "--max-time 0: must be a positive number of seconds",
        ),
        (
            "--max-time=-1",
            "--max-time -1: must be a positive number of seconds",
        ),
        (
            "--max-time=nan",
            "--max-time NaN: must be a positive number of seconds",
        ),
    ] {
        let e = fails(&["board", "--port", NO_PORT, "--no-log", flag]);
        assert!(e.contains(shown), "{flag}: {e}");
        assert!(!e.contains("opening the board"), "{flag}: {e}");
    }
    // A bad --sigma is not blamed on a good --mapper setting applied over it.
    let e = fails(&[
        "board",
        "--port",
        NO_PORT,
        "--no-log",
        "--sigma=0",
        "--mapper",
        "beta=0.9",
    ]);
    assert!(e.contains("--sigma 0: "), "{e}");
    assert!(!e.contains("--mapper beta=0.9"), "{e}");
}

#[test]
fn virtual_board_times_that_mean_nothing_are_refused_by_their_flags() {
    // A negative or NaN --host-gone served until Ctrl-C, as 0 does; --time-limit was named by
    // its field. `--time-limit 2` ends the board if the check is missing.
    for (args, shown) in [
        (
            ["--host-gone=-1", "--time-limit=2"],
            "--host-gone -1: must be a number of seconds",
        ),
        (
            ["--host-gone=nan", "--time-limit=2"],
            "--host-gone NaN: must be a number of seconds",
        ),
        (
            ["--time-limit=0", "--host-gone=1"],
            "--time-limit 0: must be a positive number",
        ),
        (
            ["--time-limit=nan", "--host-gone=1"],
            "--time-limit NaN: must be a positive number",
        ),
    ] {
        let mut all = vec!["virtual-board", "w2-l-room"];
        all.extend(args);
        let e = fails(&all);
        assert!(e.contains(shown), "{args:?}: {e}");
    }
}

/// A robot description given where a scenario goes (`run`, `virtual-board`, …) says what it
/// is, as a world file there does, instead of only "unexpected field `chassis` in `Scenario`".
#[test]
fn a_robot_file_in_a_scenarios_place_is_named_as_such() {
    for command in ["run", "virtual-board", "compare"] {
        let err = fails(&[command, "assets/robots/paper.ron"]);
        assert!(
            err.contains("this is a robot description, not a scenario")
                && err.contains("`robot:` field"),
            "{command}: {err}"
        );
    }
}

/// An output given as a folder is refused before the work, not after it (`replay --svg DIR`
/// replayed the whole log first).
#[test]
fn an_output_that_is_a_folder_is_refused_before_the_work() {
    let dir = common::fresh_dir("walk3_qa", "output_folder");
    let log = common::corridor_log("walk3_qa");
    for args in [
        vec!["replay", s(log), "--svg", s(&dir)],
        vec!["sweep", "w1", "--runs", "1", "--json", s(&dir)],
        vec!["compare", "w1-room", "--runs", "1", "--csv", s(&dir)],
    ] {
        let o = cornerbot(&args);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("a folder; give a file name"),
            "{args:?}: {err}"
        );
        // Refused before the replay ran (its report goes to standard output).
        assert!(out.is_empty(), "{args:?}: {out}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
