//! `--csv` of `sweep --physics`, `compare` and `merge` of their parts: one row per cell (per
//! profile for `compare`) with every statistic the JSON holds, written in full, so a study's
//! table can be plotted without a script over the JSON.

mod common;

use std::path::Path;

use common::{cornerbot, fresh_dir, text};
use serde_json::Value;

fn ok(args: &[&str]) {
    let o = cornerbot(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o).1);
}

/// The CSV's rows as maps from column name to text.
fn rows(csv: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            assert_eq!(fields.len(), header.len(), "{l}");
            header
                .iter()
                .cloned()
                .zip(fields.iter().map(|f| f.to_string()))
                .collect()
        })
        .collect()
}

/// Every CSV column of `row` equals the same statistic of `stats` in the JSON (numbers exactly).
fn same_as_json(row: &[(String, String)], scenario: &str, noise: &str, stats: &Value) {
    for (name, value) in row {
        let json = match name.as_str() {
            "scenario" => {
                assert_eq!(value, scenario);
                continue;
            }
            "noise" => {
                assert_eq!(value, noise);
                continue;
            }
            "correct" | "incorrect" | "not_made" | "undecided" => &stats["counts"][name],
            "percent_correct_ci95_low" => &stats["percent_correct_ci95"][0],
            "percent_correct_ci95_high" => &stats["percent_correct_ci95"][1],
            other => &stats[other],
        };
        if json.is_null() {
            assert_eq!(value, "", "{name}");
        } else {
            assert!(!json.is_null(), "{name}: no such statistic in the JSON");
            assert_eq!(
                value.parse::<f64>().unwrap(),
                json.as_f64().unwrap(),
                "{name}"
            );
        }
    }
}

#[test]
fn a_physics_sweep_csv_holds_every_cell_statistic_of_its_json() {
    let dir = fresh_dir("physics-csv", "sweep");
    let (csv, json) = (dir.join("cells.csv"), dir.join("sweep.json"));
    ok(&[
        "sweep",
        "--physics",
        "w1",
        "w2",
        "--noise",
        "ideal,carpet",
        "--runs",
        "2",
        "-q",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cells = v["cells"].as_array().unwrap();
    let rows = rows(&csv);
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[0].len(), 28, "scenario, noise and 26 statistics");
    for (row, cell) in rows.iter().zip(cells) {
        same_as_json(
            row,
            cell["scenario"].as_str().unwrap(),
            cell["noise"].as_str().unwrap(),
            &cell["stats"],
        );
    }
}

#[test]
fn a_comparison_csv_holds_every_profile_statistic_of_its_json() {
    let dir = fresh_dir("physics-csv", "compare");
    let (csv, json) = (dir.join("rows.csv"), dir.join("compare.json"));
    ok(&[
        "compare",
        "w2",
        "--noise",
        "ideal,hard-floor",
        "--runs",
        "2",
        "-q",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = rows(&csv);
    assert_eq!(rows.len(), 2);
    for (row, r) in rows.iter().zip(v["rows"].as_array().unwrap()) {
        same_as_json(
            row,
            v["scenario"].as_str().unwrap(),
            r["noise"].as_str().unwrap(),
            &r["stats"],
        );
    }
}

#[test]
fn merged_shards_give_the_unsharded_csv_and_a_shard_writes_none() {
    let dir = fresh_dir("physics-csv", "shards");
    let whole = dir.join("whole.csv");
    let common_args = [
        "sweep",
        "--physics",
        "w1",
        "--noise",
        "ideal,paper:8",
        "--runs",
        "2",
        "-q",
    ];
    let mut args = common_args.to_vec();
    args.extend(["--csv", whole.to_str().unwrap()]);
    ok(&args);
    let mut parts = Vec::new();
    for k in 0..2 {
        let part = dir.join(format!("part-{k}.json"));
        let shard = format!("{k}/2");
        let mut args = common_args.to_vec();
        args.extend(["--shard", &shard, "--json", part.to_str().unwrap()]);
        ok(&args);
        parts.push(part);
    }
    let mut refused = common_args.to_vec();
    let csv = dir.join("shard.csv");
    let part = dir.join("part-x.json");
    refused.extend([
        "--shard",
        "0/2",
        "--json",
        part.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let o = cornerbot(&refused);
    assert!(!o.status.success());
    assert!(
        text(&o).1.contains("--csv: a shard has no table"),
        "{}",
        text(&o).1
    );
    assert!(!csv.exists());
    let merged = dir.join("merged.csv");
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| p.to_str().unwrap()));
    args.extend(["--csv", merged.to_str().unwrap()]);
    ok(&args);
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        std::fs::read_to_string(&whole).unwrap()
    );
}
