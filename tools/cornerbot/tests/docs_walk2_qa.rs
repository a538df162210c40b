//! Second docs walk (session 15): `tools/trace-stats/beta_from_logs.py` as a new user runs it —
//! from the folder the logs are in, with relative paths, and with a log among them that a killed
//! run left cut short. Skipped, visibly, where there is no `python3` (CI always has one).

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{cornerbot_in, root, text, Scratch};

/// A scratch folder of this test file (in the system's temporary directory), removed when
/// the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::outside("cornerbot-docs-walk2", name)
}

/// `python3 tools/trace-stats/beta_from_logs.py ARGS` run in `dir`; `None` without python3.
fn beta_from_logs(dir: &Path, args: &[&str]) -> Option<Output> {
    match Command::new("python3")
        .arg(root().join("tools/trace-stats/beta_from_logs.py"))
        .args(["--binary", env!("CARGO_BIN_EXE_cornerbot")])
        .args(args)
        .current_dir(dir)
        .output()
    {
        Ok(o) => Some(o),
        Err(e) => {
            eprintln!("SKIPPED beta_from_logs.py: no python3 ({e})");
            None
        }
    }
}

#[test]
fn beta_from_logs_takes_relative_paths_and_counts_a_cut_log_as_unscored() {
    let scratch = scratch("beta");
    let dir = &scratch.0;
    let o = cornerbot_in(dir, &["run", "corridor", "--out", "room", "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);
    // A run killed mid-write: its log ends inside a chunk, without the corner matching.
    let whole = std::fs::read(dir.join("room/run.mcap")).unwrap();
    std::fs::write(dir.join("cut.mcap"), &whole[..whole.len() / 2]).unwrap();

    // Before, the script ran `cornerbot replay` in the repository's root, so a log named
    // relative to the user's folder was "No such file or directory".
    let Some(o) = beta_from_logs(dir, &["room/run.mcap", "--betas", "0.99"]) else {
        return;
    };
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        out.contains("| 0.99 | 1 | 1 | 0 | 0 | 0 | 0 | 0 | 100.0 |"),
        "{out}"
    );

    // Before, one cut log ended the whole table with exit status 2, though the docs count such
    // logs as unscored; replay reads its readable part, so the script does too and names it.
    let o = beta_from_logs(dir, &["room/run.mcap", "cut.mcap", "--betas", "0.99"]).unwrap();
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(
        out.contains("| 0.99 | 2 | 1 | 0 | 0 | 0 | 0 | 1 | 100.0 |"),
        "{out}"
    );
    assert!(out.contains("damaged: 1 log(s) read in part"), "{out}");
    assert!(out.contains("- cut.mcap: byte "), "{out}");

    // A run's folder given for its log: said so, and where the log is (was "no such file").
    let o = beta_from_logs(dir, &["room"]).unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("room: a folder; give the log in it (e.g. room/run.mcap)"),
        "{err}"
    );

    // A file that is no log at all still stops it, naming the file.
    std::fs::write(dir.join("notes.mcap"), "not a log").unwrap();
    let o = beta_from_logs(dir, &["notes.mcap"]).unwrap();
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("notes.mcap: byte 0: not an MCAP file"),
        "{err}"
    );
}
