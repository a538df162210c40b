//! `--shard K/N` and `cornerbot merge` as a batch scheduler runs them: the merged JSON and table are
//! byte for byte those of the unsharded command.

use std::path::PathBuf;
use std::process::{Command, Output};

fn cornerbot(args: &[&str]) -> Output {
    let o = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .output()
        .expect("cornerbot runs");
    assert!(
        o.status.success(),
        "cornerbot {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn tmp(name: &str) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("shard_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).to_str().unwrap().to_string()
}

fn sharded_equals_whole(command: &[&str], name: &str) {
    let whole = tmp(&format!("{name}-whole.json"));
    let table = cornerbot(&[command, &["-q", "--json", &whole]].concat()).stdout;
    let parts: Vec<String> = (0..3)
        .map(|k| {
            let part = tmp(&format!("{name}-part-{k}.json"));
            let shard = format!("{k}/3");
            cornerbot(&[command, &["-q", "--shard", &shard, "--json", &part]].concat());
            part
        })
        .collect();
    let merged = tmp(&format!("{name}-merged.json"));
    let mut args = vec!["merge", "--json", &merged];
    args.extend(parts.iter().rev().map(String::as_str));
    let merged_table = cornerbot(&args).stdout;
    assert_eq!(
        std::fs::read_to_string(&whole).unwrap(),
        std::fs::read_to_string(&merged).unwrap()
    );
    assert_eq!(table, merged_table);
}

#[test]
fn idealised_sweep_shards_merge_byte_for_byte() {
    sharded_equals_whole(
        &["sweep", "w1", "w6", "--sigma", "4,16", "--runs", "4"],
        "ideal",
    );
}

#[test]
fn physics_sweep_and_compare_shards_merge_byte_for_byte() {
    sharded_equals_whole(
        &[
            "sweep",
            "--physics",
            "w1",
            "w2",
            "--noise",
            "ideal,carpet",
            "--runs",
            "2",
            "--max-laps",
            "1",
        ],
        "physics",
    );
    sharded_equals_whole(
        &[
            "compare",
            "w1",
            "--noise",
            "paper:4,hard-floor",
            "--runs",
            "2",
            "--max-laps",
            "1",
        ],
        "compare",
    );
}

#[test]
fn json_to_stdout_replaces_the_table() {
    let o = cornerbot(&[
        "compare",
        "w1",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "--max-laps",
        "1",
        "-q",
        "--json",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    assert_eq!(v["scenario"], "w1-room");
    assert_eq!(v["rows"][0]["stats"]["runs"], 1);
}
