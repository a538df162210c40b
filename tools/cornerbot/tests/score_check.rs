//! Independent check of the physics scores (`tools/score-check`): a run's result.json is
//! recomputed from its MCAP log by `check.py` (the Python `mcap` package, not our reader), and a
//! small physics sweep's rows are recomputed from its per-run summaries by `aggregate.py`.
//!
//! Needs `python3` with the PyPI package `mcap` (`.ci/run` installs it). Where it is missing
//! the test says so and passes — except under CI (`CI` set), where it fails.

mod common;
#[path = "../../../crates/runlog/tests/common/python.rs"]
mod python;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{cornerbot, fresh_dir, root, text};
use python::require_python;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn script(name: &str) -> PathBuf {
    root().join("tools/score-check").join(name)
}

fn python(args: &[&str]) -> Output {
    Command::new("python3")
        .args(args)
        .output()
        .expect("python3 runs")
}

fn all_text(o: &Output) -> String {
    let (out, err) = text(o);
    format!("{out}{err}")
}

/// `cornerbot run ARGS --out DIR` into a fresh folder `name`; the folder.
fn run(name: &str, args: &[&str]) -> PathBuf {
    let dir = fresh_dir("score_check", name);
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", s(&dir), "-q"]);
    let o = cornerbot(&all);
    assert!(o.status.success(), "{args:?}: {}", text(&o).1);
    dir
}

#[test]
fn a_runs_scores_agree_with_its_log_and_a_changed_score_is_caught() {
    if !require_python(&["mcap"]) {
        return;
    }
    // The T-room under the paper's noise: 12 corners, a correct closing, 243 s simulated.
    let dir = run("w3", &["w3-t-room"]);
    let check = script("check.py");
    let o = python(&[s(&check), s(&dir)]);
    assert!(o.status.success(), "check.py failed:\n{}", all_text(&o));
    assert!(all_text(&o).contains("agrees with"), "{}", all_text(&o));

    // The check compares something real: a result.json with one score changed fails, naming it.
    let result = dir.join("result.json");
    let mut value: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    let spurious = value["detection"]["spurious"].as_u64().unwrap();
    value["detection"]["spurious"] = (spurious + 1).into();
    let bad = dir.join("changed.json");
    std::fs::write(&bad, serde_json::to_vec_pretty(&value).unwrap()).unwrap();
    let o = python(&[s(&check), s(&dir), "--result", s(&bad)]);
    assert_eq!(o.status.code(), Some(1), "{}", all_text(&o));
    assert!(
        all_text(&o).contains("FAIL detection.spurious"),
        "{}",
        all_text(&o)
    );
}

#[test]
fn a_physics_sweeps_rows_are_the_documented_aggregates_of_its_runs() {
    if !require_python(&["mcap"]) {
        return;
    }
    let dir = fresh_dir("score_check", "sweep");
    let part = dir.join("part-0.json");
    let table = dir.join("table.json");
    let scenarios = [
        "scenarios/physics/w2-l-room.ron",
        "scenarios/physics/w3-t-room.ron",
    ];
    let mut args = vec!["sweep", "--physics"];
    args.extend_from_slice(&scenarios);
    args.extend_from_slice(&[
        "--noise",
        "paper:4,paper:12",
        "--runs",
        "2",
        "--shard",
        "0/1",
        "--json",
        s(&part),
        "-q",
    ]);
    let o = cornerbot(&args);
    assert!(o.status.success(), "{}", text(&o).1);
    let o = cornerbot(&["merge", s(&part), "--json", s(&table), "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);

    // Job 0's run again with `cornerbot run`, so its summary is checked against its result.json
    // (and that result against its log).
    let parsed: serde_json::Value = serde_json::from_slice(&std::fs::read(&part).unwrap()).unwrap();
    let seed = parsed["runs"][0]["summary"]["seed"]
        .as_u64()
        .unwrap()
        .to_string();
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    let o = cornerbot(&[
        "run",
        scenarios[0],
        "--seed",
        &seed,
        "--noise",
        "paper:4",
        "--out",
        s(&runs.join("0")),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);

    let o = python(&[
        s(&script("aggregate.py")),
        s(&part),
        s(&table),
        "--runs-dir",
        s(&runs),
    ]);
    assert!(o.status.success(), "aggregate.py failed:\n{}", all_text(&o));
    assert!(
        all_text(&o).contains("1 run summaries against their result.json"),
        "{}",
        all_text(&o)
    );
    let o = python(&[s(&script("check.py")), s(&runs.join("0"))]);
    assert!(o.status.success(), "check.py failed:\n{}", all_text(&o));
}

/// A run with slip: its true travel agrees with its log. (It did not while the physics back end
/// summed |Δposition| over every physics step: the slip model's step-to-step jitter while the
/// robot turns in place counted as distance, ~3.5 cm per interior corner on carpet, ~25 cm at
/// 400 Hz physics, inflating the true edge lengths and the odometry error.)
#[test]
fn a_carpet_runs_true_travel_agrees_with_its_log() {
    if !require_python(&["mcap"]) {
        return;
    }
    let dir = run("w1-carpet", &["w1-room", "--noise", "carpet"]);
    let o = python(&[s(&script("check.py")), s(&dir)]);
    assert!(o.status.success(), "check.py failed:\n{}", all_text(&o));
}
