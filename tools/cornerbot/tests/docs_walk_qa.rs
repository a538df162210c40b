//! A new user's first-day mistakes, as found by walking the docs: each error names the file and
//! points to the fix — a world file given to `run` (or a scenario to `sweep`), a misspelt or
//! extension-suffixed bundled name, a README path typed in another folder, an output in a folder
//! that cannot be made, and `board`'s default robot from outside the checkout.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, cornerbot_in, fresh_dir, root, text};

/// A scratch folder in the system's temporary directory (outside the checkout, unlike Cargo's
/// target folder by default), removed when the test ends.
struct Elsewhere(PathBuf);

impl Elsewhere {
    fn new(name: &str) -> Self {
        let dir =
            std::env::temp_dir().join(format!("cornerbot-docs-walk-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        assert!(
            !dir.canonicalize()
                .unwrap()
                .starts_with(root().canonicalize().unwrap()),
            "the temporary directory must lie outside the checkout"
        );
        Self(dir)
    }
}

impl Drop for Elsewhere {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn failure(o: &std::process::Output) -> String {
    let (_, err) = text(o);
    assert!(!o.status.success(), "expected a failure: {err}");
    err
}

/// `cornerbot run scenarios/paper/w1-room.ron`: the two formats look alike, so the error says
/// which one this is and which commands take each, not only ron's "found `World`".
#[test]
fn a_world_file_given_where_a_scenario_goes_says_so_and_what_takes_it() {
    for args in [
        vec!["run", "scenarios/paper/w1-room.ron", "--no-log"],
        vec!["compare", "scenarios/paper/w1-room.ron", "--runs", "1"],
        vec![
            "sweep",
            "--physics",
            "scenarios/paper/w1-room.ron",
            "--runs",
            "1",
        ],
    ] {
        let err = failure(&cornerbot(&args));
        assert!(
            err.contains("scenarios/paper/w1-room.ron"),
            "{args:?}: {err}"
        );
        assert!(
            err.contains("this is a world file, not a scenario"),
            "{args:?}: {err}"
        );
        assert!(err.contains("scenarios/physics/"), "{args:?}: {err}");
        // The parser's own words and place are still there.
        assert!(
            err.contains("9:1: Expected struct `Scenario`"),
            "{args:?}: {err}"
        );
    }
}

/// A folder of world files where scenarios go, and one of scenarios where worlds go: what the
/// folder holds, and which commands take it.
#[test]
fn a_folder_of_the_other_kind_says_what_it_holds_and_what_takes_it() {
    let err = failure(&cornerbot(&[
        "sweep",
        "--physics",
        "scenarios/paper",
        "--runs",
        "1",
    ]));
    assert!(
        err.contains(
            "scenarios/paper: none of the 7 .ron files in this folder is a scenario file (they \
             are world files)"
        ),
        "{err}"
    );
    assert!(
        err.contains("world files are for the idealised `sweep` and `trace`"),
        "{err}"
    );
    assert!(err.contains("scenarios/physics/"), "{err}");
    let n = std::fs::read_dir(common::root().join("scenarios/physics"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "ron")
        })
        .count();
    let err = failure(&cornerbot(&["sweep", "scenarios/physics", "-q"]));
    assert!(
        err.contains(&format!(
            "scenarios/physics: none of the {n} .ron files in this folder is a world file (they \
             are scenario files)"
        )),
        "{err}"
    );
    assert!(
        err.contains("scenario files are for `sweep --physics`, `compare` and `run`"),
        "{err}"
    );
}

/// `cornerbot sweep scenarios/physics/corridor.ron` (or `trace` of a scenario): the idealised commands take
/// world files, and the error says so and names `sweep --physics`.
#[test]
fn a_scenario_given_where_a_world_goes_says_so_and_what_takes_it() {
    for (args, file) in [
        (
            vec!["sweep", "scenarios/physics/corridor.ron", "-q"],
            "scenarios/physics/corridor.ron",
        ),
        (
            vec!["trace", "scenarios/physics/w1-room.ron"],
            "scenarios/physics/w1-room.ron",
        ),
    ] {
        let err = failure(&cornerbot(&args));
        assert!(
            err.contains(&format!("{file}: this is a scenario file, not a world")),
            "{args:?}: {err}"
        );
        assert!(err.contains("sweep --physics"), "{args:?}: {err}");
        assert!(err.contains("Expected struct `World`"), "{args:?}: {err}");
    }
    // A world file that is simply broken gets no such hint.
    let dir = fresh_dir("docs_walk_qa", "broken-world");
    let broken = dir.join("b.ron");
    std::fs::write(
        &broken,
        "World(name: \"b\", boundary: [(0, 0), (1, 0)], bad: 1)\n",
    )
    .unwrap();
    let err = failure(&cornerbot(&["sweep", broken.to_str().unwrap()]));
    assert!(!err.contains("scenario file"), "{err}");
}

/// A misspelt bundled name (`coridor`), a scenario's name given to `trace`, or a bundled file's
/// name with its extension: the error lists the bundled names, and suggests the file meant.
#[test]
fn a_name_that_is_not_bundled_lists_the_bundled_names() {
    let err = failure(&cornerbot(&["run", "coridor", "--no-log"]));
    assert!(
        err.contains("coridor: no such file, and nothing of that name bundled in"),
        "{err}"
    );
    assert!(err.contains("bundled names: corridor, w1-room,"), "{err}");

    let err = failure(&cornerbot(&["trace", "corridor"]));
    assert!(err.contains("bundled names: w1-room, w2-l-room,"), "{err}");
    assert!(!err.contains("did you mean"), "{err}");

    let err = failure(&cornerbot(&["run", "w1-room.ron", "--no-log"]));
    assert!(
        err.contains("did you mean scenarios/physics/w1-room.ron"),
        "{err}"
    );
}

/// The README's commands are written from the repository root; typed in another folder, a
/// relative path is not found, and the error says where the file is.
#[test]
fn a_readme_path_typed_in_another_folder_points_to_the_checkouts_file() {
    let elsewhere = Elsewhere::new("paths");
    let o = cornerbot_in(
        &elsewhere.0,
        &["run", "scenarios/physics/corridor.ron", "--no-log"],
    );
    let err = failure(&o);
    assert!(
        err.contains("scenarios/physics/corridor.ron: no such file"),
        "{err}"
    );
    // The checkout's file, by its absolute path.
    assert!(
        err.contains("did you mean /")
            && err.contains("/scenarios/physics/corridor.ron (a relative"),
        "{err}"
    );
    assert!(err.contains("taken from the working directory"), "{err}");
    // Nothing was made in the working directory.
    assert_eq!(std::fs::read_dir(&elsewhere.0).unwrap().count(), 0);
}

/// An output in a folder that cannot be made (a file is in its place; a missing folder is made,
/// tools/cornerbot/tests/inputs_qa.rs): the error names the file in the way, and the command
/// leaves nothing behind.
#[test]
fn an_output_in_a_missing_folder_names_the_folder() {
    let dir = fresh_dir("docs_walk_qa", "missing-folder");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let missing = blocker.join("not-made");
    let path = |name: &str| missing.join(name).to_str().unwrap().to_string();
    let shown_blocker = blocker.to_str().unwrap();
    for args in [
        vec![
            "sweep".to_string(),
            "w1".into(),
            "--json".into(),
            path("fig3.json"),
        ],
        vec![
            "sweep".into(),
            "w1".into(),
            "--csv".into(),
            path("fig3.csv"),
        ],
        vec![
            "compare".into(),
            "w1".into(),
            "--runs".into(),
            "1".into(),
            "--svg".into(),
            path("c.svg"),
        ],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let err = failure(&cornerbot(&args));
        assert!(
            err.contains(&format!("{shown_blocker} exists and is not a folder")),
            "{args:?}: {err}"
        );
    }
    // `run --log` in a folder that cannot be made: its --out folder is not left behind.
    let out = dir.join("out");
    let err = failure(&cornerbot(&[
        "run",
        "w1",
        "--out",
        out.to_str().unwrap(),
        "--log",
        &path("run.mcap"),
    ]));
    assert!(err.contains("--log"), "{err}");
    assert!(
        err.contains(&format!("{shown_blocker} exists and is not a folder")),
        "{err}"
    );
    assert!(!out.exists(), "a refused run leaves no folder behind");
}

/// `cornerbot board --port PATH` with the default `--robot assets/robots/paper.ron`, from a
/// folder outside the checkout: the checkout's robot is used, as a bundled scenario name is
/// found from any folder (before, the run failed reading `assets/robots/paper.ron`). Here the
/// port does not exist, so the run gets as far as opening it.
#[test]
fn board_finds_its_default_robot_from_outside_the_checkout() {
    let elsewhere = Elsewhere::new("board");
    let port = elsewhere.0.join("no-such-port");
    let o = cornerbot_in(
        &elsewhere.0,
        &["board", "--port", port.to_str().unwrap(), "--no-log"],
    );
    let err = failure(&o);
    assert!(err.contains("opening the board on"), "{err}");
    assert!(!err.contains("paper.ron"), "{err}");

    // A robot file of one's own that is nowhere: where it was looked for, and an example.
    let o = cornerbot_in(
        &elsewhere.0,
        &[
            "board",
            "--port",
            port.to_str().unwrap(),
            "--no-log",
            "--robot",
            "robots/mine.ron",
        ],
    );
    let err = failure(&o);
    assert!(
        err.contains("--robot robots/mine.ron: no such file (looked in"),
        "{err}"
    );
    assert!(err.contains("e.g. --robot /"), "{err}");
    assert!(Path::new(&elsewhere.0).read_dir().unwrap().count() == 0);
}

/// `--help` agrees with the docs: the program says what it is for (not the package's "thin
/// layer" description), and `--log-compression zstd` is not sold as "~10× lz4's work" — the
/// measured cost is +540 … +780 % of a simulated run against lz4's +5 … +17 % (README,
/// docs/logging-performance.md).
#[test]
fn help_texts_say_what_the_docs_say() {
    let o = cornerbot(&["--help"]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    assert!(out.contains("Dempster-Shafer"), "{out}");
    assert!(!out.contains("thin layer"), "{out}");
    for command in ["run", "board"] {
        let o = cornerbot(&[command, "--help"]);
        let (out, _) = text(&o);
        assert!(o.status.success());
        let zstd = &out[out.find("zstd (").expect("the zstd choice is described")..];
        assert!(!zstd.contains("10×"), "{command}: {out}");
        assert!(zstd.contains("slow"), "{command}: {out}");
    }
}
