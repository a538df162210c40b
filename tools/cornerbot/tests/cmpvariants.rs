//! `compare SCENARIO --variant A,B`: every variant runs every profile on the same seeds, in one
//! table with a `variant` column and then side by side; JSON, CSV (that of `sweep --physics`),
//! picture and logs name the variant; shards merge to the unsharded output byte for byte, parts
//! of another variant list are refused; one variant is `--mapper variant=NAME`, byte for byte.

mod common;

use common::{cornerbot, fails, text, Scratch};
use serde_json::Value;

/// `cornerbot ARGS… EXTRA…`; it must succeed: its standard output.
fn ok(args: &[&str], extra: &[&str]) -> String {
    let mut all = args.to_vec();
    all.extend(extra);
    let o = cornerbot(&all);
    let (out, err) = text(&o);
    assert!(o.status.success(), "cornerbot {all:?}: {err}");
    out
}

/// `compare w1 --noise ideal --runs 1 --max-laps 1 -q` and `extra`; it must succeed.
fn compare(extra: &[&str]) -> String {
    ok(
        &[
            "compare",
            "w1",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "--max-laps",
            "1",
            "-q",
        ],
        extra,
    )
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `--json`, `--csv` and `--svg` into `dir` named `stem.*`.
fn outputs(dir: &Scratch, stem: &str) -> Vec<String> {
    ["json", "csv", "svg"]
        .iter()
        .flat_map(|ext| [format!("--{ext}"), dir.path(&format!("{stem}.{ext}"))])
        .collect()
}

fn same_files(dir: &Scratch, a: &str, b: &str) {
    for ext in ["json", "csv", "svg"] {
        let (x, y) = (format!("{a}.{ext}"), format!("{b}.{ext}"));
        assert_eq!(
            std::fs::read(dir.join(&x)).unwrap(),
            std::fs::read(dir.join(&y)).unwrap(),
            "{x} and {y}"
        );
    }
}

#[test]
fn variants_side_by_side_through_every_output() {
    let dir = Scratch::new("cmpvariants", "outputs");
    let mut extra = outputs(&dir, "all");
    extra.extend(["--variant".into(), "paper,renormalised".into()]);
    extra.extend(["--log-dir".into(), dir.path("logs")]);
    let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
    let table = compare(&extra);
    for line in [
        "### w1-room — 1 runs a profile and variant, seed 1, lap limit 1",
        "| noise | variant | runs | c/i/n/u |",
        "| ideal | `paper` | 1 |",
        "| ideal | `renormalised` | 1 |",
        "### Variants side by side",
        "| variant | % correct (95 % CI) | % false alarm | not made | undecided |",
    ] {
        assert!(table.contains(line), "{line}\n{table}");
    }

    let all = json(&dir.join("all.json"));
    assert_eq!(
        all["header"]["variants"],
        serde_json::json!(["paper", "renormalised"])
    );
    let rows = all["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (&rows[0]["variant"], &rows[1]["variant"]),
        (&"paper".into(), &"renormalised".into())
    );
    assert_eq!(all["variant_totals"][1]["name"], "renormalised");

    // The CSV is what `sweep --physics` writes for the one scenario and these variants.
    let sweep_csv = dir.path("sweep.csv");
    ok(
        &[
            "sweep",
            "--physics",
            "w1",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "--max-laps",
            "1",
            "-q",
            "--variant",
            "paper,renormalised",
            "--csv",
            &sweep_csv,
        ],
        &[],
    );
    let csv = std::fs::read_to_string(dir.join("all.csv")).unwrap();
    assert!(csv.starts_with("variant,scenario,noise,runs,"), "{csv}");
    assert!(csv.contains("\nrenormalised,w1-room,ideal,1,"), "{csv}");
    assert_eq!(csv, std::fs::read_to_string(&sweep_csv).unwrap());

    // The picture: one grid, a column per variant.
    let svg = std::fs::read_to_string(dir.join("all.svg")).unwrap();
    assert!(
        svg.contains("w1-room: 1 runs a profile and variant, seed 1"),
        "{svg}"
    );
    assert!(svg.contains(">renormalised</text>"), "{svg}");

    let logs = common::names_in(&dir.join("logs"));
    assert_eq!(
        logs,
        [
            "w1-room_ideal_paper_run00.mcap",
            "w1-room_ideal_renormalised_run00.mcap"
        ]
    );

    // `--variant` repeated is the comma-separated list.
    let mut again = outputs(&dir, "again");
    again.extend(["--variant", "paper", "--variant", "renormalised"].map(String::from));
    let again: Vec<&str> = again.iter().map(String::as_str).collect();
    assert_eq!(compare(&again), table);
    same_files(&dir, "all", "again");
}

#[test]
fn no_variant_or_one_leaves_every_output_as_it_was() {
    let dir = Scratch::new("cmpvariants", "one");
    let one: Vec<String> = outputs(&dir, "one");
    let mut with_flag: Vec<&str> = one.iter().map(String::as_str).collect();
    with_flag.extend(["--variant", "renormalised"]);
    let by_flag = compare(&with_flag);
    let over: Vec<String> = outputs(&dir, "over");
    let mut with_mapper: Vec<&str> = over.iter().map(String::as_str).collect();
    with_mapper.extend(["--mapper", "variant=renormalised"]);
    assert_eq!(by_flag, compare(&with_mapper));
    same_files(&dir, "one", "over");
    assert!(!by_flag.contains("| variant |"), "{by_flag}");

    let plain: Vec<String> = outputs(&dir, "plain");
    let plain: Vec<&str> = plain.iter().map(String::as_str).collect();
    let table = compare(&plain);
    assert!(table.starts_with("### w1-room — 1 runs a profile, seed 1, lap limit 1\n"));
    assert!(!table.contains("side by side"), "{table}");
    let plain = json(&dir.join("plain.json"));
    assert!(plain.get("variant_totals").is_none(), "{plain}");
    assert!(plain["header"].get("variants").is_none(), "{plain}");
    assert!(plain["rows"][0].get("variant").is_none(), "{plain}");
    let csv = std::fs::read_to_string(dir.join("plain.csv")).unwrap();
    assert!(csv.starts_with("scenario,noise,runs,"), "{csv}");
}

#[test]
fn shards_of_variants_merge_to_the_unsharded_comparison() {
    let dir = Scratch::new("cmpvariants", "shards");
    // Carpet on the L-room: `paper` leaves the loop undecided where `printed-bpa` closes it,
    // so the independent check below sees each variant's own runs.
    let base = [
        "compare",
        "w2",
        "--noise",
        "carpet",
        "--runs",
        "1",
        "--max-laps",
        "2",
        "-q",
        "--variant",
        "paper,printed-bpa",
    ];
    let whole = outputs(&dir, "whole");
    let whole: Vec<&str> = whole.iter().map(String::as_str).collect();
    let table = ok(&base, &whole);
    let parts: Vec<String> = (0..2)
        .map(|k| dir.path(&format!("part-{k}.json")))
        .collect();
    for (k, part) in parts.iter().enumerate() {
        let shard = format!("{k}/2");
        ok(&base, &["--shard", &shard, "--json", part]);
    }
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(String::as_str));
    let merged = outputs(&dir, "merged");
    args.extend(merged.iter().map(String::as_str));
    assert_eq!(ok(&args, &[]), table);
    same_files(&dir, "merged", "whole");

    let whole = json(&dir.join("whole.json"));
    assert_ne!(
        whole["rows"][0]["stats"]["counts"], whole["rows"][1]["stats"]["counts"],
        "{whole}"
    );
    // The independent check of the aggregates reads each row's variant (stdlib only).
    let mut check = vec![common::root()
        .join("tools/score-check/aggregate.py")
        .to_str()
        .unwrap()
        .to_owned()];
    check.extend(parts.iter().cloned());
    check.push(dir.path("merged.json"));
    let o = std::process::Command::new("python3")
        .args(&check)
        .output()
        .expect("python3 runs");
    let (out, err) = text(&o);
    assert!(o.status.success(), "aggregate.py: {out}{err}");
    assert!(out.contains("every figure agrees (4 rows of"), "{out}");

    // A shard of another variant list is another comparison.
    let other = dir.path("other-1.json");
    let mut base = base.to_vec();
    let last = base.len() - 1;
    base[last] = "paper,renormalised";
    ok(&base, &["--shard", "1/2", "--json", &other]);
    let err = fails(&["merge", &parts[0], &other]);
    assert!(
        err.contains("not the same sweep as")
            && err.contains("header.variants[1]: \"renormalised\" here, \"printed-bpa\" in"),
        "{err}"
    );
}

#[test]
fn variants_are_refused_when_they_cannot_differ() {
    let refused = |extra: &[&str]| {
        let mut args = vec!["compare", "w1", "--noise", "ideal", "--runs", "1"];
        args.extend(extra);
        fails(&args)
    };
    let err = refused(&["--variant", "paper,renormalised", "--mapper", "eta=paper"]);
    assert!(
        err.contains("--mapper eta=paper: eta is set by each --variant"),
        "{err}"
    );
    let err = refused(&["--variant", "paper,n-minus-1,n-minus-one"]);
    assert!(
        err.contains("--variant: `n-minus-1` is given twice"),
        "{err}"
    );
    let err = refused(&["--variant", "paper,"]);
    assert!(err.contains("--variant: entry 2 of 2 is empty"), "{err}");
    let err = refused(&["--variant", "paper,fancy"]);
    assert!(err.contains("fancy"), "{err}");
    // One variant is an override: a second `variant` key is refused as for `--mapper`.
    let err = refused(&["--variant", "paper", "--mapper", "variant=renormalised"]);
    assert!(err.contains("`variant` is already given"), "{err}");
}
