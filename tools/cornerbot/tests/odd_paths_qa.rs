//! Odd file paths: folders with spaces, quotes and accents, names that are not UTF-8, names near
//! the file-name limit, symlinked folders, and names from files that contain `/..`. Every command
//! must work with such a path or refuse it clearly: never panic, never write somewhere else, never
//! record a wrong name.

mod common;

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};

use common::{cornerbot_os, fresh_dir, root, text};

fn os(s: &str) -> &OsStr {
    OsStr::new(s)
}

/// A short (5 s) w1-room scenario `scenario.ron` in `dir`, whose world and robot are copies in
/// the folders `worlds/` and `robots/` beside it, named by relative paths with spaces and accents.
fn scenario_in(dir: &Path, name: &str) -> PathBuf {
    std::fs::create_dir_all(dir.join("worlds")).unwrap();
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        dir.join("worlds/w1 room é.ron"),
    )
    .unwrap();
    std::fs::copy(
        root().join("assets/robots/paper.ron"),
        dir.join("robots/my robot.ron"),
    )
    .unwrap();
    let text = std::fs::read_to_string(root().join("scenarios/physics/w1-room.ron"))
        .unwrap()
        .replace(
            "world: File(\"../paper/w1-room.ron\"),",
            &format!(
                "name: {name:?}, world: File(\"worlds/w1 room é.ron\"), \
                 robot: \"robots/my robot.ron\","
            ),
        )
        .replace("max_time_s: 1000.0", "max_time_s: 5.0");
    assert!(text.contains("max_time_s: 5.0"), "the w1 scenario moved");
    let path = dir.join("scenario.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// A complete short log, made in `dir` (a plain folder).
fn short_log(dir: &Path) -> PathBuf {
    let scenario = scenario_in(dir, "odd");
    let out = dir.join("out");
    let o = cornerbot_os(
        dir,
        &[
            os("run"),
            scenario.as_os_str(),
            os("--out"),
            out.as_os_str(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    out.join("run.mcap")
}

/// The `inspect --json` summary of `log`.
fn inspect(dir: &Path, log: &Path) -> serde_json::Value {
    let o = cornerbot_os(dir, &[os("inspect"), os("--json"), log.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o).1);
    serde_json::from_slice(&o.stdout).unwrap()
}

fn attachment_names(summary: &serde_json::Value) -> Vec<String> {
    summary["attachments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["name"].as_str().unwrap().to_owned())
        .collect()
}

/// A folder named with spaces, quotes, `$`, `*`, accents: the run works, and the log records
/// the command line and the attached files' names exactly as given.
#[test]
fn a_folder_with_spaces_quotes_and_accents_is_recorded_as_it_is() {
    let base = fresh_dir("odd_paths", "plain");
    let odd = base.join("My Runs/2026-12 (carpet)/données $HOME *'q\"x");
    let scenario = scenario_in(&odd, "odd");
    // Relative to the working directory, as a user types it.
    let rel = Path::new("My Runs/2026-12 (carpet)/données $HOME *'q\"x");
    let o = cornerbot_os(
        &base,
        &[
            os("run"),
            rel.join("scenario.ron").as_os_str(),
            os("--out"),
            rel.join("out 1").as_os_str(),
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(scenario.exists());
    let summary = inspect(&base, &rel.join("out 1/run.mcap"));
    let dir = rel.to_str().unwrap();
    assert_eq!(
        attachment_names(&summary),
        [
            format!("{dir}/scenario.ron"),
            format!("{dir}/robots/my robot.ron"),
            format!("{dir}/worlds/w1 room é.ron"),
        ]
    );
    let run = summary["metadata"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "cornerbot.run")
        .unwrap();
    let command: Vec<String> =
        serde_json::from_str(run["entries"]["command_line"].as_str().unwrap()).unwrap();
    assert_eq!(
        command[1..],
        [
            "run".to_owned(),
            format!("{dir}/scenario.ron"),
            "--out".to_owned(),
            format!("{dir}/out 1"),
        ]
    );
}

/// A scenario in a folder whose name is not UTF-8: a run with a log is refused with an error
/// that shows the name's bytes (the log's command line and attachment names are UTF-8 text),
/// rather than a panic; with --no-log it runs.
#[cfg(unix)]
#[test]
fn a_name_that_is_not_utf8_is_refused_for_the_log_not_a_panic() {
    use std::os::unix::ffi::OsStrExt;
    let base = fresh_dir("odd_paths", "not_utf8");
    let bad = base.join(OsStr::from_bytes(b"bad\xffname"));
    let scenario = scenario_in(&bad, "bad");
    let out = base.join("out");
    let o = cornerbot_os(
        &base,
        &[
            os("run"),
            scenario.as_os_str(),
            os("--out"),
            out.as_os_str(),
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(r"bad\xFFname") && err.contains("not valid UTF-8"),
        "{err}"
    );
    assert!(!out.exists(), "a refused run made its output folder");

    // Only the output folder's name is odd: the same.
    let o = cornerbot_os(
        &base,
        &[
            os("run"),
            os("w1-room"),
            os("--out"),
            bad.join("out").as_os_str(),
        ],
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o).1);
    assert!(!bad.join("out").exists());

    // The board: refused before the port is opened (there is no board at this path).
    let o = cornerbot_os(
        &base,
        &[
            os("board"),
            os("--port"),
            os("/nonexistent/tty"),
            os("--robot"),
            bad.join("robots/my robot.ron").as_os_str(),
            os("--out"),
            out.as_os_str(),
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("not valid UTF-8") && !err.contains("opening the board"),
        "{err}"
    );

    // No log, nothing to record: the run works.
    let o = cornerbot_os(
        &base,
        &[
            os("run"),
            scenario.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("--no-log"),
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(out.join("result.json").is_file());
}

/// A log whose path is not UTF-8: `inspect --json` and `replay --json` refuse it at once,
/// naming it, instead of printing U+FFFD for its bytes (inspect) or failing after the whole
/// replay with "path contains invalid UTF-8 characters" (replay); without --json both work.
#[cfg(unix)]
#[test]
fn a_log_path_that_is_not_utf8_is_not_given_lossily_in_json() {
    use std::os::unix::ffi::OsStrExt;
    let base = fresh_dir("odd_paths", "json_not_utf8");
    let log = short_log(&base.join("made"));
    let bad = base.join(OsStr::from_bytes(b"caf\xe9"));
    std::fs::create_dir_all(&bad).unwrap();
    let moved = bad.join("run.mcap");
    std::fs::rename(&log, &moved).unwrap();
    for args in [
        &["inspect", "--json"][..],
        &["replay", "--json"][..],
        &["replay", "--json", "--mapper", "beta=0.9"][..],
    ] {
        let mut all: Vec<&OsStr> = args.iter().map(|a| os(a)).collect();
        all.push(moved.as_os_str());
        let o = cornerbot_os(&base, &all);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(r"caf\xE9") && err.contains("--json"),
            "{args:?}: {err}"
        );
        assert!(!out.contains('\u{FFFD}'), "{args:?}: {out}");
    }
    for args in [&["inspect"][..], &["replay"][..]] {
        let mut all: Vec<&OsStr> = args.iter().map(|a| os(a)).collect();
        all.push(moved.as_os_str());
        let o = cornerbot_os(&base, &all);
        assert!(o.status.success(), "{args:?}: {}", text(&o).1);
    }
}

/// `recover LOG` without `-o` replaces only a final `.mcap`: `run.1.mcap` and `run.2.mcap` used
/// to both become `run.recovered.mcap`, the second recovery replacing the first.
#[test]
fn recover_names_the_output_after_the_whole_name() {
    let base = fresh_dir("odd_paths", "recover_names");
    let log = short_log(&base.join("made"));
    let dir = base.join("logs");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, recovered) in [
        ("run.1.mcap", "run.1.recovered.mcap"),
        ("run.2.mcap", "run.2.recovered.mcap"),
        ("v1.5 final", "v1.5 final.recovered.mcap"),
        ("run.mcap", "run.recovered.mcap"),
    ] {
        std::fs::copy(&log, dir.join(name)).unwrap();
        let o = cornerbot_os(&dir, &[os("recover"), os(name)]);
        assert!(o.status.success(), "{name}: {}", text(&o).1);
        assert!(dir.join(recovered).is_file(), "{name}: no {recovered}");
    }
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names.len(), 8, "{names:?}");
}

/// Output files whose names are valid but near the 255-byte limit: written, although the
/// temporary file beside them (`NAME.partial-PID-N`, `NAME.recovering-PID-N`) would not fit.
#[test]
fn outputs_with_names_near_the_limit_are_written() {
    let base = fresh_dir("odd_paths", "long_names");
    let json = format!("{}.json", "a".repeat(250));
    let csv = format!("{}.csv", "é".repeat(124));
    let o = cornerbot_os(
        &base,
        &[
            os("sweep"),
            os("w1"),
            os("--runs"),
            os("1"),
            os("-q"),
            os("--json"),
            os(&json),
            os("--csv"),
            os(&csv),
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(base.join(&json).is_file() && base.join(&csv).is_file());

    let log = short_log(&base.join("made"));
    let out = format!("{}.mcap", "r".repeat(250));
    let o = cornerbot_os(&base, &[os("recover"), log.as_os_str(), os("-o"), os(&out)]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(base.join(&out).is_file());
    // Only the outputs are left: no temporary file.
    let mut left: Vec<OsString> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    left.sort();
    assert_eq!(left.len(), 4, "{left:?}");
}

/// A scenario reached through a symlinked folder whose world is `../w.ron`: the world read is
/// beside the link's target, so the attachment must name that file, not the `w.ron` beside the
/// link that dropping `sub/..` by text would name.
#[cfg(unix)]
#[test]
fn attachments_through_a_symlinked_folder_name_the_file_read() {
    let base = fresh_dir("odd_paths", "symlink");
    std::fs::create_dir_all(base.join("real/deep/sub")).unwrap();
    std::fs::create_dir_all(base.join("S")).unwrap();
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        base.join("real/deep/w.ron"),
    )
    .unwrap();
    // A decoy where `S/sub/../w.ron` would be if `sub` were a folder.
    let decoy = std::fs::read_to_string(root().join("scenarios/paper/w2-l-room.ron")).unwrap();
    std::fs::write(base.join("S/w.ron"), decoy).unwrap();
    std::os::unix::fs::symlink("../real/deep/sub", base.join("S/sub")).unwrap();
    let robot = root()
        .join("assets/robots/paper.ron")
        .canonicalize()
        .unwrap();
    let scenario_text = std::fs::read_to_string(root().join("scenarios/physics/w1-room.ron"))
        .unwrap()
        .replace(
            "world: File(\"../paper/w1-room.ron\"),",
            &format!(
                "world: File(\"../w.ron\"), robot: {:?},",
                robot.to_str().unwrap()
            ),
        )
        .replace("max_time_s: 1000.0", "max_time_s: 5.0");
    std::fs::write(base.join("real/deep/sub/s.ron"), scenario_text).unwrap();
    let o = cornerbot_os(&base, &[os("run"), os("S/sub/s.ron"), os("--out"), os("o")]);
    assert!(o.status.success(), "{}", text(&o).1);
    let names = attachment_names(&inspect(&base, Path::new("o/run.mcap")));
    let world = base.join(&names[2]).canonicalize().unwrap();
    assert_eq!(
        world,
        base.join("real/deep/w.ron").canonicalize().unwrap(),
        "{names:?}"
    );
    // Without `..` through the link, the name stays as given.
    assert_eq!(names[0], "S/sub/s.ron");
}

/// A scenario or world whose name has `/..` in it: the default output folder stays in `out/`
/// (it went to `../../escaped-seed1`, outside the working directory).
#[test]
fn a_name_with_slashes_stays_inside_out() {
    let base = fresh_dir("odd_paths", "escape");
    let cwd = base.join("a/b");
    scenario_in(&cwd, "x/../../../escaped");
    let o = cornerbot_os(&cwd, &[os("run"), os("scenario.ron"), os("--no-log")]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(cwd
        .join("out/run-x-..-..-..-escaped-seed1/result.json")
        .is_file());

    let world = std::fs::read_to_string(root().join("scenarios/paper/w1-room.ron"))
        .unwrap()
        .replace("name: \"w1-room\"", "name: \"../../../../tr\"");
    std::fs::write(cwd.join("w.ron"), world).unwrap();
    let o = cornerbot_os(&cwd, &[os("trace"), os("./w.ron")]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(cwd
        .join("out/trace-..-..-..-..-tr-sigma8-seed1/trace.jsonl")
        .is_file());
    // Nothing outside the working directory's `out/` (and the scenario's files).
    let mut around: Vec<OsString> = std::fs::read_dir(&base)
        .unwrap()
        .chain(std::fs::read_dir(base.join("a")).unwrap())
        .map(|e| e.unwrap().file_name())
        .collect();
    around.sort();
    assert_eq!(around, [OsString::from("a"), OsString::from("b")]);
}
