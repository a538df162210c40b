//! Found walking the idealised side as a researcher: `trace` of a folder holding several worlds
//! traced the last of them without a word; it now says it takes one world and names them. `merge`
//! given the JSON of an unsharded sweep says so, not only that a field `kind` is missing.

mod common;

use common::{cornerbot, fresh_dir, text};

#[test]
fn trace_of_a_folder_of_worlds_names_them_instead_of_tracing_the_last() {
    let out = fresh_dir("idealwalk_qa", "folder");
    let o = cornerbot(&[
        "trace",
        "scenarios/paper",
        "--out",
        out.join("t").to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("scenarios/paper: trace takes one world, this folder holds 7 ("),
        "{err}"
    );
    assert!(err.contains("w7-comb.ron"), "{err}");
    // Nothing was traced.
    assert!(!out.join("t").exists());

    // A folder of exactly one world is still that world.
    let one = out.join("one");
    std::fs::create_dir_all(&one).unwrap();
    std::fs::copy(
        common::root().join("scenarios/paper/w1-room.ron"),
        one.join("w1-room.ron"),
    )
    .unwrap();
    let o = cornerbot(&[
        "trace",
        one.to_str().unwrap(),
        "--out",
        out.join("t1").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(out.join("t1/trace.jsonl").is_file());
    std::fs::remove_dir_all(&out).unwrap();
    let _ = std::fs::remove_dir(out.parent().unwrap()); // the group folder, if now empty
}

#[test]
fn merge_of_an_unsharded_result_says_what_it_is() {
    let out = fresh_dir("idealwalk_qa", "whole");
    let whole = out.join("fig3.json");
    let whole = whole.to_str().unwrap();
    let o = cornerbot(&["sweep", "w1", "--runs", "1", "--json", whole, "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);
    // Was only "not a part file" and serde's "missing field `kind` at line 96 column 1".
    let o = cornerbot(&["merge", whole]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains(
            "fig3.json: not a part file (written by `--shard K/N --json FILE`): it is the whole \
             result of an unsharded `sweep --json`, which needs no merge"
        ),
        "{err}"
    );
    std::fs::remove_dir_all(&out).unwrap();
    let _ = std::fs::remove_dir(out.parent().unwrap());
}
