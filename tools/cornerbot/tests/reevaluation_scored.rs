//! `cornerbot replay LOG --mapper …` of a simulated run scores its own decision against the true
//! corners: a log written by `cornerbot run` keeps which true corner each corner event is, so a
//! β study on recorded logs can tell correct closings from false alarms without the runs'
//! result.json files. The check: re-evaluating one long recording at a β gives the outcome that a
//! run at that β gives.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, fresh_dir, root, text};
use serde_json::Value;

/// A copy of the bundled comb scenario (seed 1: a false alarm at the default β) with `mapper`.
fn comb(dir: &Path, name: &str, mapper: &str) -> PathBuf {
    let text = format!(
        "Scenario(\n    world: File({:?}),\n    robot: {:?},\n    noise: Paper(sigma_percent: 8.0),\n    \
         seed: 1,\n    limits: (max_time_s: 3000.0, max_laps: 10),\n    mapper: ({mapper}),\n    \
         start: Auto(follow_distance: 0.20, setback: 0.25),\n)\n",
        root().join("scenarios/paper/w7-comb.ron"),
        root().join("assets/robots/paper.ron").to_str().unwrap(),
    );
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    path
}

/// `cornerbot run FILE --out DIR`, and its result.json.
fn run(file: &Path, out: &Path) -> Value {
    let o = cornerbot(&[
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap()
}

fn reevaluate(log: &Path, beta: &str) -> Value {
    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--mapper",
        &format!("beta={beta}"),
        "--json",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    serde_json::from_str(&text(&o).0).unwrap()
}

#[test]
fn a_reevaluation_scores_its_decision_as_a_run_at_that_beta_would() {
    let dir = fresh_dir("reevaluation-scored", "comb");
    // A recording that goes on to its lap limit, so that any β can be judged on it.
    let long = comb(&dir, "long", "beta: 0.9999999");
    let long_out = dir.join("long");
    run(&long, &long_out);
    let log = long_out.join("run.mcap");
    let mut outcomes = Vec::new();
    for beta in ["0.99", "0.9999"] {
        let file = comb(&dir, &format!("beta-{beta}"), &format!("beta: {beta}"));
        let result = run(&file, &dir.join(format!("beta-{beta}")));
        let r = reevaluate(&log, beta);
        assert_eq!(r["reevaluated_outcome"], result["outcome"], "β {beta}: {r}");
        assert_eq!(
            r["reevaluated"]["accepted_vertex"], result["accepted"]["vertex"],
            "β {beta}"
        );
        outcomes.push(result["outcome"].as_str().unwrap().to_owned());
    }
    // The comb's seed 1 is a false alarm at the default β and closes correctly at a higher
    // one: the score tells the two apart.
    assert_eq!(outcomes, ["incorrect_accepted", "correct"]);
    // The long recording's own decision is scored too.
    let r = reevaluate(&log, "0.9999999");
    let own = run(&long, &dir.join("long-again"));
    assert_eq!(r["recorded_outcome"], own["outcome"]);
    assert_eq!(r["reevaluated_outcome"], own["outcome"]);
    // And the text report says it.
    let o = cornerbot(&["replay", log.to_str().unwrap(), "--mapper", "beta=0.99"]);
    let (out, _) = text(&o);
    assert!(
        out.contains("scored against the true corners: recorded")
            && out.contains("re-evaluated INCORRECT (false alarm)"),
        "{out}"
    );
}

/// `tools/trace-stats/beta_from_logs.py`: the β table of a set of logs, each decision scored.
#[test]
fn the_beta_table_from_logs_counts_what_each_reevaluation_scores() {
    let dir = fresh_dir("reevaluation-scored", "table");
    let long = comb(&dir, "long", "beta: 0.9999999");
    run(&long, &dir.join("long"));
    let short = comb(&dir, "short", "beta: 0.99");
    run(&short, &dir.join("short"));
    let logs = [dir.join("long/run.mcap"), dir.join("short/run.mcap")];
    let json = dir.join("table.json");
    let o = match std::process::Command::new("python3")
        .arg(root().join("tools/trace-stats/beta_from_logs.py"))
        .args(["--binary", env!("CARGO_BIN_EXE_cornerbot")])
        .args(&logs)
        .args(["--betas", "0.99,0.9999", "--json", json.to_str().unwrap()])
        .current_dir(root())
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            eprintln!("SKIPPED beta_from_logs.py: no python3 ({e})");
            return;
        }
    };
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    // β 0.99: both logs accept the same false alarm. β 0.9999: the long log closes correctly;
    // the short one ends 2 corners after its own (false) acceptance, too soon to tell.
    assert!(
        out.contains("| 0.99 | 2 | 0 | 2 | 0 | 0 | 0 | 0 | 0.0 |"),
        "{out}"
    );
    assert!(
        out.contains("| 0.9999 | 2 | 1 | 0 | 0 | 0 | 1 | 0 | 100.0 |"),
        "{out}"
    );
    assert!(
        out.contains("cut short: the log ends before that β decided"),
        "{out}"
    );
    let table: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(table["rows"][1]["per_log"][0]["category"], "correct");
    assert_eq!(table["rows"][1]["per_log"][1]["category"], "cut_short");
}
