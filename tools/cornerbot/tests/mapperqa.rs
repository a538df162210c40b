//! Mapper settings of physics runs, as a β / variant study uses them: a table's `Mapper
//! settings` line names every field of an `odometry` section the file gives (a field at the
//! library's default was left out, so a fixed σ% 10 model read as derived); `run`'s default
//! folder is named after the settings in one spelling (a blank in `beta= 0.999` no longer reads
//! as a minus sign, `r*` is `r_star`), and one too long for a file name is refused saying to use
//! `--out`; `inspect` shows a log's command line whole (it was cut before the
//! settings).

mod common;

use std::path::{Path, PathBuf};

use common::{out_folders, root, run_in as cornerbot, s, Scratch};

/// A scratch folder of this test file, removed when the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::new("mapperqa", name)
}

#[test]
fn run_folder_names_a_setting_in_one_spelling() {
    let dir = scratch("folder");
    let args = [
        "run",
        "w1-room",
        "--no-log",
        "--mapper",
        "beta= 0.999",
        "--mapper",
        "r*=1.5",
        "--mapper",
        "dof = n_minus_1",
    ];
    let (code, _, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(0), "{err}");
    // Before: `run-w1-room-seed1-beta=-0.999-r*=1.5-dof-=-n_minus_1`, a negative β to the eye.
    assert_eq!(
        out_folders(&dir.0),
        ["run-w1-room-seed1-beta=0.999-dof=n-minus-one-r_star=1.5"]
    );
    // The plain spelling of the same settings names the same folder (its run replaces the
    // first one's outputs, as any run of the same settings does).
    let args = [
        "run",
        "w1-room",
        "--no-log",
        "--mapper",
        "beta=0.999",
        "--mapper",
        "r_star=1.5",
        "--mapper",
        "dof=n-minus-one",
    ];
    let (code, _, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out_folders(&dir.0).len(), 1, "{:?}", out_folders(&dir.0));
}

#[test]
fn run_folder_too_long_for_a_file_name_says_to_use_out() {
    let dir = scratch("long");
    let long = format!("beta=0.{}", "9".repeat(14));
    let alpha = format!("alpha=0.{}", "9".repeat(14));
    let mut args = vec!["run", "w1-room", "--no-log"];
    for m in [
        long.as_str(),
        alpha.as_str(),
        "max_frame=4",
        "nth_lap=true",
        "nth_lap.window=3",
        "nth_lap.min_count=3",
        "variant=printed-bpa-n-minus-1",
        "eta=renormalised",
        "r_star=1.234567890123456789",
        "nth_lap.eta_max=0.000000000000123456789",
        "nth_lap.min_phi=0.00000000000000001234567890123",
    ] {
        args.extend(["--mapper", m]);
    }
    let (code, _, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(1), "{err}");
    // Before: "--out out/run-…: cannot create the folder …: File name too long (os error 36)",
    // naming an option that was not given.
    assert!(
        err.contains("default output folder") && err.contains("--out DIR"),
        "{err}"
    );
    assert!(
        !dir.0.join("out").exists(),
        "a refused run leaves no folder"
    );
    // With --out the same settings run.
    args.extend(["--out", "here"]);
    let (code, _, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(0), "{err}");
    assert!(dir.0.join("here/result.json").is_file());
}

/// A copy of the bundled `w1-room` physics scenario (same name and seeds) in `dir` with the
/// mapper section `mapper`, its world and robot named by absolute path.
fn w1_copy(dir: &Path, mapper: &str) -> PathBuf {
    let world = root().join("scenarios/paper/w1-room.ron").canonicalize();
    let robot = root().join("assets/robots/paper.ron").canonicalize();
    let path = dir.join("w1-room.ron");
    std::fs::write(
        &path,
        format!(
            "Scenario(\n    world: File(\"{}\"),\n    robot: \"{}\",\n    \
             noise: Paper(sigma_percent: 8.0),\n    seed: 1,\n    \
             limits: (max_time_s: 1000.0, max_laps: 10),\n    \
             physics: (physics_hz: 100, frame_period_us: 20000),\n    \
             start: Auto(follow_distance: 0.20, setback: 0.25),\n    mapper: {mapper},\n)\n",
            world.unwrap().display(),
            robot.unwrap().display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn settings_line_names_the_whole_error_model_a_file_gives() {
    let dir = scratch("odometry");
    // σ% 10 for lengths and turns: the library's default model, fixed in place of the paper:8
    // model the run would derive.
    let copy = w1_copy(
        &dir.0,
        "(beta: 0.99, odometry: (sigma_length: 0.1, sigma_turn: 0.1), \
         nth_lap: (window: 2, min_count: 2))",
    );
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--physics",
            s(&copy),
            "--noise",
            "paper:8",
            "--runs",
            "1",
            "-q",
        ];
        args.extend(extra);
        let (code, out, err) = cornerbot(&dir.0, &args);
        assert_eq!(code, Some(0), "{err}");
        out
    };
    let odometry = "odometry.sigma_length = 0.1, odometry.sigma_length_floor = 0.0, \
                    odometry.sigma_turn = 0.1, odometry.sigma_turn_floor = 0.0";
    // Before: `odometry` left out entirely (each field is at its default), so the table read as
    // one whose error model follows the noise.
    let plain = sweep(&[]);
    assert!(
        plain.contains(&format!(
            "Mapper settings: beta = 0.99, nth_lap.min_count = 2, nth_lap.window = 2, \
             {odometry}.\n"
        )),
        "{plain}"
    );
    // The command line wins over the file, and the line shows its values.
    let over = sweep(&[
        "--beta",
        "0.999",
        "--variant",
        "printed-bpa",
        "--mapper",
        "sigma_turn=0.2",
        "--mapper",
        "nth_lap.window=3",
    ]);
    assert!(
        over.contains(
            "Mapper settings: beta = 0.999, bpa = printed, dof = n, eta = paper, \
             nth_lap.min_count = 2, nth_lap.window = 3, odometry.sigma_length = 0.1, \
             odometry.sigma_length_floor = 0.0, odometry.sigma_turn = 0.2, \
             odometry.sigma_turn_floor = 0.0.\n"
        ),
        "{over}"
    );
}

#[test]
fn inspect_shows_the_whole_command_line() {
    let dir = scratch("inspect");
    let args = [
        "run",
        "w1-room",
        "--out",
        "o",
        "-q",
        "--mapper",
        "beta=0.9999",
        "--mapper",
        "variant=printed-bpa",
    ];
    let (code, _, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(0), "{err}");
    let (code, out, err) = cornerbot(&dir.0, &["inspect", "o/run.mcap"]);
    assert_eq!(code, Some(0), "{err}");
    // Before: cut after 60 characters, at the program's path, so the settings never showed.
    let line = out
        .lines()
        .find(|l| l.trim_start().starts_with("command_line = "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.ends_with(r#""--mapper","beta=0.9999","--mapper","variant=printed-bpa"]"#),
        "{line}"
    );
}

#[test]
fn pictures_name_the_settings_as_the_tables_do() {
    let dir = scratch("svg");
    let svg = |args: &[&str], file: &str| {
        let mut all = args.to_vec();
        all.extend(["--runs", "1", "-q", "--svg", file]);
        let (code, _, err) = cornerbot(&dir.0, &all);
        assert_eq!(code, Some(0), "{err}");
        std::fs::read_to_string(dir.0.join(file)).unwrap()
    };
    let sweep = ["sweep", "--physics", "w1-room", "--noise", "paper:8"];
    // Before: the pictures of a β study were the same but for their counts.
    let at = svg(&[&sweep[..], &["--beta", "0.999"]].concat(), "beta.svg");
    assert!(
        at.contains(">Mapper settings: beta = 0.999.</text>"),
        "{at}"
    );
    let plain = svg(&sweep, "plain.svg");
    assert!(!plain.contains("Mapper settings"), "{plain}");
    let compare = [
        "compare",
        "w1-room",
        "--noise",
        "ideal",
        "--mapper",
        "max_frame=8",
    ];
    let at = svg(&compare, "compare.svg");
    assert!(
        at.contains(">Mapper settings: max_frame = 8.</text>"),
        "{at}"
    );
}

#[test]
fn idealised_pictures_name_their_settings_too() {
    let dir = scratch("svg-idealised");
    let args = [
        "sweep",
        "w1",
        "--sigma",
        "8",
        "--runs",
        "2",
        "-q",
        "--mapper",
        "max_frame=4",
        "--svg",
        "s.svg",
    ];
    let (code, out, err) = cornerbot(&dir.0, &args);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("Settings: max_frame = 4.\n"), "{out}");
    let svg = std::fs::read_to_string(dir.0.join("s.svg")).unwrap();
    assert!(svg.contains(">Settings: max_frame = 4.</text>"), "{svg}");
}
