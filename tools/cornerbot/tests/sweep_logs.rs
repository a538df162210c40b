//! `sweep --physics --log-dir DIR` and `compare --log-dir DIR`: every run recorded to its own
//! log, named after its scenario, profile and run; the tables are those of a sweep without logs;
//! each log replays and scores its re-evaluation; the same command writes the same bytes; a
//! sharded sweep writes the same files; nothing that is not a log is replaced.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{cornerbot, fresh_dir, text};
use serde_json::Value;

const GROUP: &str = "sweep-logs";

fn ok(args: &[&str]) -> String {
    let o = cornerbot(args);
    assert!(o.status.success(), "{args:?}: {}", text(&o).1);
    text(&o).0
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The files of `dir`, by name, with their bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().into_string().unwrap(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

const SWEEP: [&str; 8] = [
    "sweep",
    "--physics",
    "w1-room",
    "w2-l-room",
    "--noise",
    "paper:8,hard-floor",
    "--runs",
    "2",
];

#[test]
fn a_sweep_records_every_run_and_its_table_is_unchanged() {
    let dir = fresh_dir(GROUP, "sweep");
    let logs = dir.join("logs");
    let (plain, logged) = (dir.join("plain.json"), dir.join("logged.json"));
    let mut args = SWEEP.to_vec();
    args.extend(["-q", "--json", s(&plain)]);
    ok(&args);
    let mut args = SWEEP.to_vec();
    args.extend(["-q", "--json", s(&logged), "--log-dir", s(&logs)]);
    ok(&args);
    assert_eq!(json(&plain), json(&logged), "the logs changed the results");

    let names: Vec<String> = files(&logs).into_keys().collect();
    assert_eq!(
        names,
        [
            "w1-room_hard-floor_run00.mcap",
            "w1-room_hard-floor_run01.mcap",
            "w1-room_paper-8_run00.mcap",
            "w1-room_paper-8_run01.mcap",
            "w2-l-room_hard-floor_run00.mcap",
            "w2-l-room_hard-floor_run01.mcap",
            "w2-l-room_paper-8_run00.mcap",
            "w2-l-room_paper-8_run01.mcap",
        ]
    );
    // Each log replays identically, and its corner truth scores each run as the table did.
    let table = json(&plain);
    for scenario in ["w1-room", "w2-l-room"] {
        for (noise, file_noise) in [("paper:8", "paper-8"), ("hard-floor", "hard-floor")] {
            let mut counts = BTreeMap::<String, u64>::new();
            for run in ["00", "01"] {
                let log = logs.join(format!("{scenario}_{file_noise}_run{run}.mcap"));
                // Exits non-zero on the first difference.
                ok(&["replay", s(&log)]);
                let report: Value = serde_json::from_str(&ok(&[
                    "replay",
                    s(&log),
                    "--mapper",
                    "beta=0.99",
                    "--json",
                ]))
                .unwrap();
                let outcome = report["recorded_outcome"].as_str().unwrap().to_owned();
                assert_eq!(
                    report["reevaluated_outcome"].as_str(),
                    Some(outcome.as_str())
                );
                *counts.entry(outcome).or_default() += 1;
            }
            let cell = table["cells"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["scenario"] == scenario && c["noise"] == noise)
                .unwrap_or_else(|| panic!("no cell {scenario} × {noise}: {}", table["cells"]));
            let want = &cell["stats"]["counts"];
            for (key, outcome) in [
                ("correct", "correct"),
                ("incorrect", "incorrect_accepted"),
                ("not_made", "correct_never_made"),
                ("undecided", "undecided"),
            ] {
                assert_eq!(
                    counts.get(outcome).copied().unwrap_or(0),
                    want[key].as_u64().unwrap(),
                    "{scenario} × {noise}: {key} ({counts:?})"
                );
            }
        }
    }
}

#[test]
fn the_same_command_writes_the_same_logs_and_shards_write_the_same_files() {
    let dir = fresh_dir(GROUP, "again");
    let logs = dir.join("logs");
    let args = [
        "sweep",
        "--physics",
        "w1-room",
        "--noise",
        "hard-floor",
        "--runs",
        "3",
        "-q",
        "--log-dir",
        s(&logs),
    ];
    ok(&args);
    let first = files(&logs);
    assert_eq!(first.len(), 3);
    // Again, into the same folder: the earlier logs are replaced, by the same bytes.
    ok(&args);
    assert!(first == files(&logs), "the same command wrote other bytes");

    let sharded = dir.join("sharded");
    for shard in ["0/2", "1/2"] {
        let part = dir.join(format!("part{}.json", &shard[..1]));
        ok(&[
            "sweep",
            "--physics",
            "w1-room",
            "--noise",
            "hard-floor",
            "--runs",
            "3",
            "-q",
            "--shard",
            shard,
            "--json",
            s(&part),
            "--log-dir",
            s(&sharded),
        ]);
    }
    assert_eq!(
        files(&sharded).into_keys().collect::<Vec<_>>(),
        first.into_keys().collect::<Vec<_>>()
    );
}

#[test]
fn compare_records_every_run() {
    let dir = fresh_dir(GROUP, "compare");
    let logs = dir.join("nested/logs");
    ok(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal,carpet",
        "--runs",
        "1",
        "-q",
        "--log-dir",
        s(&logs),
        "--log-compression",
        "lz4",
    ]);
    let names: Vec<String> = files(&logs).into_keys().collect();
    assert_eq!(
        names,
        ["w1-room_carpet_run00.mcap", "w1-room_ideal_run00.mcap"]
    );
    let out = cornerbot(&["replay", s(&logs.join("w1-room_carpet_run00.mcap"))]);
    assert!(out.status.success(), "{}", text(&out).1);
}

#[test]
fn nothing_but_a_log_is_replaced_and_wrong_uses_are_refused() {
    let dir = fresh_dir(GROUP, "refused");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let notes = logs.join("w1-room_hard-floor_run01.mcap");
    std::fs::write(&notes, "my notes").unwrap();
    let o = cornerbot(&[
        "sweep",
        "--physics",
        "w1-room",
        "--noise",
        "hard-floor",
        "--runs",
        "2",
        "-q",
        "--log-dir",
        s(&logs),
    ]);
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(
        err.contains("w1-room_hard-floor_run01.mcap") && err.contains("not an MCAP log"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "my notes");
    // Refused before any run: the first run's log was not written either.
    assert!(!logs.join("w1-room_hard-floor_run00.mcap").exists());

    // A file where the folder should be.
    let o = cornerbot(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--log-dir",
        s(&notes),
    ]);
    let err = text(&o).1;
    assert!(!o.status.success() && err.contains("not a folder"), "{err}");

    // The idealised sweep has no frames to log.
    let o = cornerbot(&["sweep", "--runs", "1", "--log-dir", s(&logs)]);
    let err = text(&o).1;
    assert!(!o.status.success() && err.contains("--physics"), "{err}");

    // --log-compression without --log-dir.
    let o = cornerbot(&["compare", "w1-room", "--log-compression", "lz4"]);
    assert!(!o.status.success());
}
