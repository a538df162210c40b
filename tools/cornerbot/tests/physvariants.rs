//! `sweep --physics --variant A,B`: every variant runs the whole table on the same seeds and is
//! shown as the idealised sweep shows variants (a grid each, then side by side); JSON, CSV,
//! picture and logs name the variant; shards merge to the unsharded output byte for byte, and
//! parts of another variant list are refused.

mod common;

use common::{cornerbot, physics_sweep_fails, text, Scratch};
use serde_json::Value;

/// `sweep --physics w1 w2 --noise ideal --runs 1 --max-laps 1 -q` and `extra`; it must succeed.
fn sweep(extra: &[&str]) -> (String, String) {
    let mut args = vec![
        "sweep",
        "--physics",
        "w1",
        "w2",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "--max-laps",
        "1",
        "-q",
    ];
    args.extend(extra);
    let o = cornerbot(&args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "cornerbot {args:?}: {err}");
    (out, err)
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn variants_side_by_side_through_every_output() {
    let dir = Scratch::new("physvariants", "outputs");
    let (table, _) = sweep(&[
        "--variant",
        "paper,renormalised",
        "--json",
        &dir.path("all.json"),
        "--csv",
        &dir.path("all.csv"),
        "--svg",
        &dir.path("all.svg"),
        "--log-dir",
        &dir.path("logs"),
    ]);
    for line in [
        "### Physics sweep, variant `paper` — 1 runs a cell, seed 1, lap limit 1",
        "### Physics sweep, variant `renormalised` — 1 runs a cell, seed 1, lap limit 1",
        "| noise | w1-room | w2-l-room | **all** |",
        "### Variants side by side",
        "| variant | % correct (95 % CI) | % false alarm | not made | undecided |",
    ] {
        assert!(table.contains(line), "{line}\n{table}");
    }
    assert!(
        table.find("`paper` |") < table.find("`renormalised` |"),
        "{table}"
    );

    let all = json(&dir.join("all.json"));
    assert_eq!(
        all["header"]["variants"],
        serde_json::json!(["paper", "renormalised"])
    );
    let cells = all["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    assert_eq!(cells[3]["variant"], "renormalised");
    assert_eq!(all["variant_totals"][0]["name"], "paper");

    let csv = std::fs::read_to_string(dir.join("all.csv")).unwrap();
    assert!(csv.starts_with("variant,scenario,noise,runs,"), "{csv}");
    assert!(csv.contains("\nrenormalised,w2-l-room,ideal,1,"), "{csv}");

    let svg = std::fs::read_to_string(dir.join("all.svg")).unwrap();
    assert!(svg.contains("Physics sweep, variant paper: 1 runs a cell, seed 1"));
    assert!(svg.contains("Physics sweep, variant renormalised: 1 runs a cell, seed 1"));

    let logs = common::names_in(&dir.join("logs"));
    assert_eq!(
        logs,
        [
            "w1-room_ideal_paper_run00.mcap",
            "w1-room_ideal_renormalised_run00.mcap",
            "w2-l-room_ideal_paper_run00.mcap",
            "w2-l-room_ideal_renormalised_run00.mcap",
        ]
    );

    // Each variant's cells are the sweep of that variant alone (its seeds, its settings).
    sweep(&["--variant", "renormalised", "--json", &dir.path("one.json")]);
    let one = json(&dir.join("one.json"));
    assert!(one["header"].get("variants").is_none(), "{one}");
    let one_cells = one["cells"].as_array().unwrap();
    for (mine, alone) in cells[2..].iter().zip(one_cells) {
        assert!(alone.get("variant").is_none(), "{alone}");
        assert_eq!(mine["scenario"], alone["scenario"]);
        assert_eq!(mine["stats"], alone["stats"]);
    }
}

#[test]
fn shards_of_variants_merge_to_the_unsharded_sweep() {
    let dir = Scratch::new("physvariants", "shards");
    let variants = ["--variant", "paper", "--variant", "printed-bpa"];
    let whole = |flag: &str, file: &str| {
        let mut a = variants.to_vec();
        let path = dir.path(file);
        a.extend([flag, path.as_str()]);
        sweep(&a)
    };
    let (table, _) = whole("--json", "whole.json");
    whole("--csv", "whole.csv");
    for k in 0..3 {
        let shard = format!("{k}/3");
        let mut a = variants.to_vec();
        let part = dir.path(&format!("part-{k}.json"));
        a.extend(["--shard", shard.as_str(), "--json", part.as_str()]);
        sweep(&a);
    }
    let parts: Vec<String> = (0..3)
        .map(|k| dir.path(&format!("part-{k}.json")))
        .collect();
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(String::as_str));
    let merged_json = dir.path("merged.json");
    let merged_csv = dir.path("merged.csv");
    args.extend(["-q", "--json", &merged_json, "--csv", &merged_csv]);
    let o = cornerbot(&args);
    let (merged_table, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(merged_table, table);
    for (a, b) in [("merged.json", "whole.json"), ("merged.csv", "whole.csv")] {
        assert_eq!(
            std::fs::read(dir.join(a)).unwrap(),
            std::fs::read(dir.join(b)).unwrap(),
            "{a} and {b}"
        );
    }

    // The independent check of the aggregates reads the variants' job blocks (stdlib only).
    let mut check = vec![common::root()
        .join("tools/score-check/aggregate.py")
        .to_str()
        .unwrap()
        .to_owned()];
    check.extend(parts.iter().cloned());
    check.push(merged_json.clone());
    let o = std::process::Command::new("python3")
        .args(&check)
        .output()
        .expect("python3 runs");
    let (out, err) = text(&o);
    assert!(o.status.success(), "aggregate.py: {out}{err}");
    assert!(out.contains("every figure agrees (13 rows of"), "{out}");

    // The whole result is not a part, and is named for what it is.
    let o = cornerbot(&["merge", &dir.path("whole.json")]);
    let (_, err) = text(&o);
    assert!(
        err.contains("the whole result of an unsharded `sweep --physics --json`"),
        "{err}"
    );

    // A shard of another variant list is another sweep.
    let other = dir.path("other-1.json");
    sweep(&[
        "--variant",
        "paper,renormalised",
        "--shard",
        "1/3",
        "--json",
        &other,
    ]);
    let o = cornerbot(&["merge", &parts[0], &other, &parts[2]]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("not the same sweep as")
            && err.contains("header.variants[1]: \"renormalised\" here, \"printed-bpa\" in"),
        "{err}"
    );
}

#[test]
fn variants_are_refused_when_they_cannot_differ() {
    let err = physics_sweep_fails(&["--variant", "paper,n-minus-1,n-minus-one"]);
    assert!(
        err.contains("--variant: `n-minus-1` is given twice"),
        "{err}"
    );
    let err = physics_sweep_fails(&["--variant", "paper,renormalised", "--mapper", "dof=n"]);
    assert!(
        err.contains("--mapper dof=n: dof is set by each --variant"),
        "{err}"
    );
    let err = physics_sweep_fails(&["--variant", "paper,"]);
    assert!(err.contains("--variant: entry 2 of 2 is empty"), "{err}");
    let err = physics_sweep_fails(&["--variant", "paper,fancy"]);
    assert!(err.contains("fancy"), "{err}");
}
