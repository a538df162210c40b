//! Mapper settings on the command line of physics runs: `run --mapper`, `compare --mapper` and
//! `sweep --physics --beta/--alpha/--variant/--mapper` change fields over each scenario's
//! `mapper: (…)` section exactly as if the file gave them, so a β study needs no copies of the
//! scenario files. Before, the sweep refused these options and `run`/`compare` had none.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, cornerbot_in, fails, fresh_dir, physics_sweep_fails, root, text};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok_in(dir: &Path, args: &[&str]) -> String {
    let o = cornerbot_in(dir, args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "cornerbot {args:?}: {err}");
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A copy of the bundled physics scenario `w1-room` (same file name, so the same scenario name
/// and seeds) in `dir`, with `mapper` added, naming its world and robot by absolute path (the
/// scratch folder may lie outside the checkout, with `CARGO_TARGET_DIR`).
fn w1_copy(dir: &Path, mapper: &str) -> PathBuf {
    let world = root()
        .join("scenarios/paper/w1-room.ron")
        .canonicalize()
        .unwrap();
    let robot = root()
        .join("assets/robots/paper.ron")
        .canonicalize()
        .unwrap();
    let path = dir.join("w1-room.ron");
    std::fs::write(
        &path,
        format!(
            "Scenario(\n    world: File(\"{}\"),\n    robot: \"{}\",\n    \
             noise: Paper(sigma_percent: 8.0),\n    \
             seed: 1,\n    limits: (max_time_s: 1000.0, max_laps: 10),\n    \
             physics: (physics_hz: 100, frame_period_us: 20000),\n    \
             start: Auto(follow_distance: 0.20, setback: 0.25),\n    mapper: {mapper},\n)\n",
            world.display(),
            robot.display()
        ),
    )
    .unwrap();
    path
}

/// `run --mapper` gives the run that a scenario file with those settings gives, names its
/// default folder after them (a run at another β does not replace it), and its log replays.
#[test]
fn run_mapper_equals_the_setting_in_the_file() {
    let dir = fresh_dir("mapper_options", "run");
    let copy_dir = dir.join("copy");
    std::fs::create_dir_all(&copy_dir).unwrap();
    let copy = w1_copy(&copy_dir, "(beta: 0.9999, max_frame: 12)");
    ok_in(&dir, &["run", s(&copy), "--out", "from-file", "--no-log"]);
    ok_in(
        &dir,
        &[
            "run",
            "w1-room",
            "--mapper",
            "beta=0.9999",
            "--mapper",
            "max_frame=12",
        ],
    );
    let folder = dir.join("out/run-w1-room-seed1-beta=0.9999-max_frame=12");
    assert!(folder.join("run.mcap").is_file());
    let from_file = json(&dir.join("from-file/result.json"));
    let from_flags = json(&folder.join("result.json"));
    assert_eq!(from_flags["mapper"]["beta"], 0.9999);
    assert_eq!(from_flags["mapper"]["max_frame"], 12);
    assert_eq!(from_flags, from_file);
    // The error model and r* are still derived: the same as without --mapper.
    ok_in(&dir, &["run", "w1-room", "--no-log"]);
    let plain = json(&dir.join("out/run-w1-room-seed1/result.json"));
    assert_eq!(plain["mapper"]["beta"], 0.99);
    assert_eq!(plain["mapper_model"], from_flags["mapper_model"]);
    assert_eq!(plain["r_star"], from_flags["r_star"]);
    // The log records the settings the run used, so it replays identically.
    let replay = ok_in(&dir, &["replay", s(&folder.join("run.mcap"))]);
    assert!(replay.contains("identical"), "{replay}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `sweep --physics --beta B --variant V --mapper K=V` is the sweep of scenario files that give
/// those settings: the same JSON, the settings recorded in its header.
#[test]
fn physics_sweep_flags_equal_the_settings_in_the_file() {
    let dir = fresh_dir("mapper_options", "sweep");
    let copy = w1_copy(
        &dir,
        "(beta: 0.999, alpha: 0.95, bpa: printed, max_frame: 10)",
    );
    let common_args = [
        "sweep",
        "--physics",
        "--noise",
        "paper:8",
        "--runs",
        "2",
        "-q",
    ];
    let from_file = dir.join("file.json");
    let mut args = common_args.to_vec();
    args.extend([s(&copy), "--json", s(&from_file)]);
    ok_in(&dir, &args);
    let from_flags = dir.join("flags.json");
    let mut args = common_args.to_vec();
    args.extend([
        "w1-room",
        "--beta",
        "0.999",
        "--alpha",
        "0.95",
        "--variant",
        "printed-bpa",
        "--mapper",
        "max_frame=10",
        "--json",
        s(&from_flags),
    ]);
    ok_in(&dir, &args);
    let (a, b) = (json(&from_file), json(&from_flags));
    let info = &b["header"]["scenarios"][0];
    assert_eq!(info["mapper"]["beta"], 0.999);
    assert_eq!(info["mapper"]["bpa"], "printed");
    assert_eq!(
        info["mapper_fields"],
        serde_json::json!(["alpha", "beta", "bpa", "dof", "eta", "max_frame"])
    );
    // Everything the runs did is the same; the header differs only in the fields the variant
    // names besides `bpa` (`dof`, `eta`, set to the values the file leaves at their defaults).
    assert_eq!(a["cells"], b["cells"]);
    assert_eq!(a["noise_totals"], b["noise_totals"]);
    assert_eq!(
        a["header"]["scenarios"][0]["mapper"],
        b["header"]["scenarios"][0]["mapper"]
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `compare --mapper` applies over the scenario's section and records it in the header.
#[test]
fn compare_mapper_is_recorded() {
    let dir = fresh_dir("mapper_options", "compare");
    let out = dir.join("c.json");
    ok_in(
        &dir,
        &[
            "compare",
            "w1-room",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "--mapper",
            "beta=0.95",
            "--json",
            s(&out),
            "-q",
        ],
    );
    let c = json(&out);
    assert_eq!(c["header"]["scenarios"][0]["mapper"]["beta"], 0.95);
    assert_eq!(
        c["header"]["scenarios"][0]["mapper_fields"],
        serde_json::json!(["beta"])
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What cannot be applied is refused before any run, naming the scenario and saying why.
#[test]
fn settings_that_cannot_apply_are_refused_with_the_reason() {
    // The error model is derived per run unless the file gives one.
    let err = fails(&["run", "w1-room", "--no-log", "--mapper", "sigma_length=0.1"]);
    assert!(
        err.contains("w1-room.ron")
            && err.contains("--mapper sigma_length=0.1")
            && err.contains("derived from each run's noise profile"),
        "{err}"
    );
    // A key given twice, by its flag and by --mapper.
    let err = physics_sweep_fails(&["--beta", "0.999", "--mapper", "beta=0.9"]);
    assert!(err.contains("`beta` is already given"), "{err}");
    // Variants side by side each set η, dof and the b.p.a. reading: not --mapper too.
    let err = physics_sweep_fails(&["--variant", "paper,printed-bpa", "--mapper", "eta=paper"]);
    assert!(err.contains("is set by each --variant"), "{err}");
    // An unknown key or a bad value, on compare.
    let err = fails(&[
        "compare", "w1-room", "--noise", "ideal", "--runs", "1", "--mapper", "beta=1.5",
    ]);
    assert!(
        err.contains("--mapper beta=1.5") && err.contains("beta"),
        "{err}"
    );
    // r* by its idealised flag: say how to fix it with --physics.
    let err = physics_sweep_fails(&["--r-star", "0.5"]);
    assert!(err.contains("--mapper r_star=M"), "{err}");
}

/// `board --mapper` applies over the model of `--sigma`, is recorded in the log (so a replay
/// re-evaluates from it), and a bad one is refused before the port is opened.
#[test]
fn board_mapper_is_used_and_recorded() {
    let err = fails(&["board", "--port", "/dev/no-such-port", "--mapper", "beta=2"]);
    assert!(err.contains("--mapper beta=2"), "{err}");
    let dir = fresh_dir("mapper_options", "board");
    let (mut vb, port) = common::virtual_board();
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--max-time",
        "60",
        "--mapper",
        "beta=0.95",
        "--mapper",
        "odometry.sigma_turn=0.2",
        "--out",
        s(&dir),
    ]);
    let _ = vb.kill();
    let _ = vb.wait();
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let r = cornerbot(&[
        "replay",
        s(&dir.join("board.mcap")),
        "--mapper",
        "max_frame=16",
        "--json",
    ]);
    let (out, err) = text(&r);
    assert!(r.status.success(), "{err}");
    let r: serde_json::Value = serde_json::from_str(&out).unwrap();
    let p = &r["recorded_params"];
    assert_eq!(p["beta"], 0.95);
    // --sigma's default (10 %) for lengths, the override for turns.
    assert_eq!(p["odometry"]["sigma_length"], 0.1);
    assert_eq!(p["odometry"]["sigma_turn"], 0.2);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A table says which settings its runs were given, so two tables of a β study can be told
/// apart; a table at the defaults has no such line.
#[test]
fn tables_name_the_settings_they_were_run_with() {
    let dir = fresh_dir("mapper_options", "tables");
    let table = |args: &[&str]| ok_in(&dir, args);
    let plain = table(&[
        "sweep",
        "--physics",
        "w1",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
    ]);
    assert!(!plain.contains("ettings"), "{plain}");
    let all = table(&[
        "sweep",
        "--physics",
        "w1",
        "w7",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "--beta",
        "0.999",
        "-q",
    ]);
    assert!(
        all.contains("Mapper settings (every scenario): beta = 0.999.\n"),
        "{all}"
    );
    // One scenario whose file gives a section, one without: named each.
    let copy = w1_copy(&dir, "(nth_lap: (window: 2, min_count: 2))");
    let each = table(&[
        "sweep",
        "--physics",
        s(&copy),
        "w7",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
    ]);
    assert!(
        each.contains("Mapper settings: w1-room: nth_lap.min_count = 2, nth_lap.window = 2.\n"),
        "{each}"
    );
    let compare = table(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "--mapper",
        "max_frame=8",
        "-q",
    ]);
    assert!(
        compare.contains("Mapper settings: max_frame = 8.\n"),
        "{compare}"
    );
    let ideal = table(&[
        "sweep",
        "w1",
        "--sigma",
        "8",
        "--runs",
        "1",
        "--beta",
        "0.999",
        "--turn-scale",
        "0",
        "-q",
    ]);
    assert!(
        ideal.contains("Settings: beta = 0.999, turn scale = 0.\n"),
        "{ideal}"
    );
    let ideal_plain = table(&["sweep", "w1", "--sigma", "8", "--runs", "1", "-q"]);
    assert!(!ideal_plain.contains("ettings"), "{ideal_plain}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--beta` and `--alpha` out of range are named as the flags given, not as `--mapper`.
#[test]
fn bad_beta_and_alpha_name_their_flag() {
    for (flag, value) in [("--beta", "nan"), ("--beta", "1"), ("--alpha", "inf")] {
        let err = physics_sweep_fails(&[flag, value]);
        assert!(
            err.contains(&format!("{flag} ")) && err.contains("expected a number with 0 <"),
            "{err}"
        );
        assert!(!err.contains("--mapper"), "{err}");
    }
}
