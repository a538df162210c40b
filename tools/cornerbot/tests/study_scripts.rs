//! The Python study scripts of `tools/trace-stats/` (stdlib only) on small seeded inputs: they
//! run as their docs say, and what they print agrees with `cornerbot` itself. Skipped, visibly,
//! where there is no `python3` (CI always has one).

mod common;

use std::io::Write;
use std::process::Command;

use common::{cornerbot, root, text, tmp_in};
use serde_json::Value;

/// `python3 SCRIPT ARGS` from the repository root with this build's binary; `None` without python3.
fn script(name: &str, args: &[&str]) -> Option<std::process::Output> {
    let path = root().join("tools/trace-stats").join(name);
    match Command::new("python3")
        .arg(&path)
        .args(["--binary", env!("CARGO_BIN_EXE_cornerbot")])
        .args(args)
        .current_dir(root())
        .output()
    {
        Ok(o) => Some(o),
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "SKIPPED {name}: no python3 ({e})");
            None
        }
    }
}

#[test]
fn beta_per_world_tabulates_the_sweeps_and_picks_each_worlds_best_beta() {
    let json = tmp_in("study-scripts", "beta.json");
    let Some(o) = script(
        "beta_per_world.py",
        &[
            "--runs",
            "3",
            "--betas",
            "0.5,0.99",
            "--json",
            json.to_str().unwrap(),
            "--",
            "w1",
            "w7-comb",
            "--sigma",
            "4,16",
        ],
    ) else {
        return;
    };
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("| best β per world |"), "{out}");
    let study: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = study["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // Each row is the sweep at that β, figure for figure.
    for row in rows {
        let beta = row["beta"].as_f64().unwrap().to_string();
        let o = cornerbot(&[
            "sweep", "w1", "w7-comb", "--sigma", "4,16", "--runs", "3", "--beta", &beta, "--json",
            "-", "-q",
        ]);
        assert!(o.status.success(), "{}", text(&o).1);
        let sweep: Value = serde_json::from_slice(&o.stdout).unwrap();
        for t in sweep["world_totals"].as_array().unwrap() {
            let w = t["world"].as_str().unwrap();
            assert_eq!(row["worlds"][w]["counts"], t["counts"], "β {beta}, {w}");
            assert_eq!(row["worlds"][w]["percent_correct"], t["percent_correct"]);
        }
    }
    // The best β of a world is the one with the most correct closings (the first on a tie), and
    // the mean is over the worlds at their best.
    let mut sum = 0.0;
    for w in ["w1-room", "w7-comb"] {
        let pc = |r: &Value| r["worlds"][w]["percent_correct"].as_f64().unwrap();
        let best = rows
            .iter()
            .fold(&rows[0], |b, r| if pc(r) > pc(b) { r } else { b });
        assert_eq!(study["best"][w]["beta"], best["beta"], "{w}");
        sum += pc(best);
    }
    let mean = study["mean_percent_correct_with_best"].as_f64().unwrap();
    assert!(
        (mean - sum / 2.0).abs() < 1e-9,
        "{mean} against {}",
        sum / 2.0
    );
}

#[test]
fn the_study_scripts_refuse_bad_arguments_with_usage_errors() {
    for (name, args) in [
        ("beta_per_world.py", vec!["--betas", "1.5"]),
        ("beta_per_world.py", vec!["--runs", "0"]),
        ("false_alarms.py", vec!["--seeds", "0"]),
    ] {
        let Some(o) = script(name, &args) else {
            return;
        };
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
        assert!(err.contains("error:"), "{name} {args:?}: {err}");
    }
    // A sweep that fails is reported with cornerbot's own message.
    let Some(o) = script("beta_per_world.py", &["--runs", "1", "--", "no-such-world"]) else {
        return;
    };
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no-such-world"), "{err}");
}

#[test]
fn false_alarms_reads_the_traces_of_a_few_comb_runs() {
    let Some(o) = script("false_alarms.py", &["--sigma", "10", "--seeds", "3"]) else {
        return;
    };
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    // One row for σ% 10 over 3 runs, whose outcomes add up to 3.
    let row = out
        .lines()
        .find(|l| l.starts_with("| 10 "))
        .unwrap_or_else(|| panic!("no σ% 10 row in:\n{out}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[2], "3", "{row}");
    let outcomes: u32 = cells[4..8].iter().map(|c| c.parse::<u32>().unwrap()).sum();
    assert_eq!(outcomes, 3, "{row}");
}
