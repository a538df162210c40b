//! Paths in messages are shown readably (`hal::source::shown`): a path with a newline, trailing
//! whitespace or bytes that are not UTF-8 is quoted and escaped as Rust's `{:?}` does, so an error
//! or `wrote …` line stays one line that names the file exactly; a path with spaces prints as it
//! is, as before. Each odd path goes through several commands' `wrote` lines and errors, from the
//! binary's own messages and from the library crates' error types (world, runlog).

mod common;

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Output;

use common::{cornerbot_os, fresh_dir, root};

/// An odd folder (relative to the working directory) and how messages must show a file in it.
struct Case {
    /// What the case is about, for assertion messages.
    what: &'static str,
    /// The folder, relative to the working directory.
    dir: OsString,
    /// The folder as a message writes it (escaped, when it is quoted).
    dir_text: &'static str,
    /// Every path in the folder is quoted.
    quoted: bool,
    /// The files made in the folder have names that end in a space (so they are quoted).
    trailing: bool,
}

fn cases() -> Vec<Case> {
    let mut cases = vec![
        Case {
            what: "a newline",
            dir: OsString::from("My Runs/a\nb"),
            dir_text: r"My Runs/a\nb",
            quoted: true,
            trailing: false,
        },
        Case {
            what: "trailing spaces",
            dir: OsString::from("runs "),
            dir_text: "runs ",
            quoted: false,
            trailing: true,
        },
        Case {
            what: "spaces",
            dir: OsString::from("My Runs/2026-12 (carpet)"),
            dir_text: "My Runs/2026-12 (carpet)",
            quoted: false,
            trailing: false,
        },
    ];
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        cases.push(Case {
            what: "bytes that are not UTF-8",
            dir: OsStr::from_bytes(b"bad\xffname").to_owned(),
            dir_text: r"bad\xFFname",
            quoted: true,
            trailing: false,
        });
    }
    cases
}

impl Case {
    /// `name` with a trailing space in the trailing-space case.
    fn name(&self, name: &str) -> String {
        if self.trailing {
            format!("{name} ")
        } else {
            name.to_owned()
        }
    }

    /// The file [`Case::name`]`(name)` in the case's folder.
    fn file(&self, name: &str) -> PathBuf {
        Path::new(&self.dir).join(self.name(name))
    }

    /// [`Case::file`]`(name)` as a message shows it.
    fn shown(&self, name: &str) -> String {
        let text = format!("{}/{}", self.dir_text, self.name(name));
        if self.quoted || self.trailing {
            format!("\"{text}\"")
        } else {
            text
        }
    }

    /// The file `leaf` in the folder [`Case::file`]`(folder)`, as a message shows it: quoted
    /// only for an odd folder (the path ends in `leaf`, not in a space).
    fn shown_in(&self, folder: &str, leaf: &str) -> String {
        let text = format!("{}/{}/{leaf}", self.dir_text, self.name(folder));
        if self.quoted {
            format!("\"{text}\"")
        } else {
            text
        }
    }
}

/// Standard error, which must be UTF-8 text whatever the paths: a byte that is not UTF-8 is
/// shown as `\xNN`, never written raw nor as U+FFFD.
fn stderr(what: &str, o: &Output) -> String {
    let err = String::from_utf8(o.stderr.clone())
        .unwrap_or_else(|e| panic!("{what}: standard error is not UTF-8: {e}"));
    assert!(!err.contains('\u{FFFD}'), "{what}: {err}");
    err
}

/// Whether one line of `text` is exactly `line` (a path that split it would fail this).
fn has_line(text: &str, line: &str) -> bool {
    text.lines().any(|l| l == line)
}

/// A 5 s w1-room scenario `short.ron` in `dir` that names its world and robot by absolute paths.
fn short_scenario(dir: &Path) -> PathBuf {
    let world = root().join("scenarios/paper/w1-room.ron");
    let robot = root().join("assets/robots/paper.ron");
    let text = std::fs::read_to_string(root().join("scenarios/physics/w1-room.ron"))
        .unwrap()
        .replace(
            "world: File(\"../paper/w1-room.ron\"),",
            &format!(
                "world: File({:?}), robot: {:?},",
                world.to_str().unwrap(),
                robot.to_str().unwrap()
            ),
        )
        .replace("max_time_s: 1000.0", "max_time_s: 5.0");
    assert!(
        text.contains("max_time_s: 5.0") && text.contains("robot:"),
        "the w1 scenario moved"
    );
    let path = dir.join("short.ron");
    std::fs::write(&path, text).unwrap();
    path
}

/// `trace --json --svg`, `sweep --json` and `run --out`: every `wrote` line is one whole line
/// naming the file as shown, and the file is there.
#[test]
fn wrote_lines_show_odd_paths_whole() {
    for (i, case) in cases().into_iter().enumerate() {
        let base = fresh_dir("shown_paths", &format!("wrote-{i}"));
        std::fs::create_dir_all(base.join(&case.dir)).unwrap();
        let what = case.what;

        let (jsonl, svg) = (case.file("t.jsonl"), case.file("b.svg"));
        let o = cornerbot_os(
            &base,
            &[
                OsStr::new("trace"),
                OsStr::new("w1"),
                OsStr::new("--json"),
                jsonl.as_os_str(),
                OsStr::new("--svg"),
                svg.as_os_str(),
            ],
        );
        let err = stderr(what, &o);
        assert!(o.status.success(), "{what}: {err}");
        for (file, name) in [(&jsonl, "t.jsonl"), (&svg, "b.svg")] {
            let line = format!("wrote {}", case.shown(name));
            assert!(has_line(&err, &line), "{what}: no line `{line}` in\n{err}");
            assert!(base.join(file).is_file(), "{what}: {file:?} not written");
        }

        let json = case.file("s.json");
        let o = cornerbot_os(
            &base,
            &[
                OsStr::new("sweep"),
                OsStr::new("w1"),
                OsStr::new("--runs"),
                OsStr::new("1"),
                OsStr::new("--sigma"),
                OsStr::new("4"),
                OsStr::new("-q"),
                OsStr::new("--json"),
                json.as_os_str(),
            ],
        );
        let err = stderr(what, &o);
        assert!(o.status.success(), "{what}: {err}");
        let line = format!("wrote {}", case.shown("s.json"));
        assert!(has_line(&err, &line), "{what}: no line `{line}` in\n{err}");
        assert!(base.join(&json).is_file(), "{what}: {json:?} not written");

        let scenario = short_scenario(&base);
        let out = case.file("out");
        let o = cornerbot_os(
            &base,
            &[
                OsStr::new("run"),
                scenario.as_os_str(),
                OsStr::new("--no-log"),
                OsStr::new("--out"),
                out.as_os_str(),
            ],
        );
        let err = stderr(what, &o);
        assert!(o.status.success(), "{what}: {err}");
        for name in ["map.svg", "belief.svg", "result.json"] {
            let line = format!("wrote {}", case.shown_in("out", name));
            assert!(has_line(&err, &line), "{what}: no line `{line}` in\n{err}");
            assert!(base.join(&out).join(name).is_file(), "{what}: {name}");
        }
    }
}

/// Errors from the world crate (`sweep` of a bad world file), from runlog (`inspect` of a file
/// that is not MCAP), and the binary's own (`merge` of a file that is not a part, `run --out` a
/// file, `inspect` of a file that is not there) name the file as shown, on one line.
#[test]
fn errors_show_odd_paths_whole() {
    for (i, case) in cases().into_iter().enumerate() {
        let base = fresh_dir("shown_paths", &format!("errors-{i}"));
        std::fs::create_dir_all(base.join(&case.dir)).unwrap();
        let what = case.what;
        let bad = case.file("w.ron");
        std::fs::write(base.join(&bad), "(bad").unwrap();
        let shown = case.shown("w.ron");

        let run = |args: &[&OsStr]| {
            let o = cornerbot_os(&base, args);
            let err = stderr(what, &o);
            assert_eq!(o.status.code(), Some(1), "{what}: {args:?}: {err}");
            err
        };
        let has = |err: &str, line: &str| {
            assert!(
                err.lines().any(|l| l.contains(line)),
                "{what}: no line with `{line}` in\n{err}"
            )
        };

        // world::WorldError (a syntax error at 1:2).
        let err = run(&[OsStr::new("sweep"), bad.as_os_str(), OsStr::new("-q")]);
        has(&err, &format!("error: {shown}:1:2: "));

        // The binary's context, and runlog::ReadError beneath it.
        let err = run(&[OsStr::new("inspect"), bad.as_os_str()]);
        has(&err, &format!("error: reading {shown}"));
        has(
            &err,
            &format!("caused by: {shown}: byte 0: not an MCAP file"),
        );

        // The binary's own.
        let err = run(&[OsStr::new("merge"), bad.as_os_str()]);
        has(&err, &format!("error: {shown}: not a part file"));
        let err = run(&[
            OsStr::new("run"),
            OsStr::new("w1-room"),
            OsStr::new("--no-log"),
            OsStr::new("--out"),
            bad.as_os_str(),
        ]);
        has(
            &err,
            &format!("error: --out {shown}: exists and is not a folder"),
        );
        let missing = case.file("none.mcap");
        let err = run(&[OsStr::new("inspect"), missing.as_os_str()]);
        has(&err, &format!("error: reading {}", case.shown("none.mcap")));
    }
}

/// `inspect` (text) of a log in an odd folder names it as shown: its summary kept the name as
/// JSON text only, so bytes that are not UTF-8 came out as U+FFFD.
#[test]
fn inspect_text_shows_the_log_path() {
    let made = fresh_dir("shown_paths", "inspect-made");
    let scenario = short_scenario(&made);
    let o = cornerbot_os(
        &made,
        &[
            OsStr::new("run"),
            scenario.as_os_str(),
            OsStr::new("--out"),
            OsStr::new("out"),
        ],
    );
    assert!(o.status.success(), "{}", stderr("run", &o));
    for (i, case) in cases().into_iter().enumerate() {
        let base = fresh_dir("shown_paths", &format!("inspect-{i}"));
        std::fs::create_dir_all(base.join(&case.dir)).unwrap();
        let log = case.file("run.mcap");
        std::fs::copy(made.join("out/run.mcap"), base.join(&log)).unwrap();
        let o = cornerbot_os(&base, &[OsStr::new("inspect"), log.as_os_str()]);
        let what = case.what;
        stderr(what, &o);
        assert!(o.status.success(), "{what}");
        let out = String::from_utf8(o.stdout).expect("inspect prints UTF-8 text");
        let start = format!("file:      {} (", case.shown("run.mcap"));
        assert!(
            out.lines().any(|l| l.starts_with(&start)),
            "{what}: no line starting `{start}` in\n{out}"
        );
    }
}
