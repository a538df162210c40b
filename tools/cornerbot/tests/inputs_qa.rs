//! Input consistency on the command line: every output option makes the missing folders of its
//! path (`run --out` and `--log-dir` did; `--json`, `--csv`, `--svg`, `run --log`, `replay
//! --svg` and `recover -o` refused them); a folder that cannot be made is an error naming it,
//! nothing written before is lost and nothing made is left behind. And σ% 0: the physics
//! pipeline takes it from `--sigma` as from `--noise paper:0` (it refused `--sigma 0`), the
//! idealised one refuses it saying why.

mod common;

use std::path::Path;

use common::{cornerbot, text, Scratch};

/// A scratch folder of this test file, removed when the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::new("inputs_qa", name)
}

fn ok(args: &[&str]) -> String {
    let o = cornerbot(args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{args:?}: {err}");
    out
}

fn fails(args: &[&str]) -> String {
    let o = cornerbot(args);
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    err
}

fn exists(p: &str) -> bool {
    Path::new(p).is_file()
}

#[test]
fn every_output_option_makes_its_missing_folders() {
    let s = scratch("made");
    let p = |rel: &str| s.path(rel);
    // The idealised sweep, its shards and their merge.
    ok(&[
        "sweep",
        "w1",
        "--sigma",
        "4",
        "--runs",
        "1",
        "-q",
        "--json",
        &p("a/b/f.json"),
        "--csv",
        &p("c/f.csv"),
        "--svg",
        &p("d/e/f.svg"),
    ]);
    for f in ["a/b/f.json", "c/f.csv", "d/e/f.svg"] {
        assert!(exists(&p(f)), "{f}");
    }
    for k in ["0/2", "1/2"] {
        let part = p(&format!("parts/{}/p.json", &k[..1]));
        ok(&[
            "sweep", "w1", "--sigma", "4", "--runs", "2", "-q", "--shard", k, "--json", &part,
        ]);
    }
    ok(&[
        "merge",
        &p("parts/0/p.json"),
        &p("parts/1/p.json"),
        "-q",
        "--json",
        &p("m/j/m.json"),
        "--csv",
        &p("m/c/m.csv"),
        "--svg",
        &p("m/s/m.svg"),
    ]);
    for f in ["m/j/m.json", "m/c/m.csv", "m/s/m.svg"] {
        assert!(exists(&p(f)), "{f}");
    }
    // The physics sweep and the comparison, with their logs.
    ok(&[
        "sweep",
        "--physics",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--json",
        &p("ps/j/r.json"),
        "--csv",
        &p("ps/c/r.csv"),
        "--svg",
        &p("ps/s/r.svg"),
        "--log-dir",
        &p("ps/logs"),
    ]);
    for f in ["ps/j/r.json", "ps/c/r.csv", "ps/s/r.svg"] {
        assert!(exists(&p(f)), "{f}");
    }
    ok(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--json",
        &p("cmp/j/r.json"),
        "--csv",
        &p("cmp/c/r.csv"),
        "--svg",
        &p("cmp/s/r.svg"),
    ]);
    for f in ["cmp/j/r.json", "cmp/c/r.csv", "cmp/s/r.svg"] {
        assert!(exists(&p(f)), "{f}");
    }
    // One run with its log elsewhere, its replay's picture and its recovery.
    ok(&[
        "run",
        "w1-room",
        "-q",
        "--out",
        &p("run/o"),
        "--log",
        &p("run/logs/r.mcap"),
    ]);
    assert!(exists(&p("run/o/result.json")) && exists(&p("run/logs/r.mcap")));
    ok(&["replay", &p("run/logs/r.mcap"), "--svg", &p("replay/b.svg")]);
    assert!(exists(&p("replay/b.svg")));
    ok(&["recover", &p("run/logs/r.mcap"), "-o", &p("rec/x/r.mcap")]);
    assert!(exists(&p("rec/x/r.mcap")));
    // The trace (which made its folders already).
    ok(&[
        "trace",
        "w1",
        "--sigma",
        "8",
        "--seed",
        "3",
        "--json",
        &p("t/j/t.jsonl"),
        "--svg",
        &p("t/s/b.svg"),
    ]);
    assert!(exists(&p("t/j/t.jsonl")) && exists(&p("t/s/b.svg")));
}

#[test]
fn a_folder_that_cannot_be_made_is_named_and_nothing_is_lost_or_left() {
    let s = scratch("refused");
    let p = |rel: &str| s.path(rel);
    std::fs::write(p("blocker"), "a file, not a folder").unwrap();
    std::fs::write(p("earlier.json"), "an earlier result").unwrap();
    let named = |err: &str, flag: &str| {
        assert!(err.contains(flag), "{err}");
        assert!(
            err.contains(&format!("{} exists and is not a folder", p("blocker"))),
            "{err}"
        );
    };
    // Outputs opened before the refused one: a new file (in new folders) goes again, folders and
    // all; an earlier file keeps its content.
    let err = fails(&[
        "sweep",
        "w1",
        "--sigma",
        "4",
        "--runs",
        "1",
        "-q",
        "--svg",
        &p("new/a/f.svg"),
        "--json",
        &p("earlier.json"),
        "--csv",
        &p("blocker/sub/f.csv"),
    ]);
    named(&err, "--csv");
    assert!(
        !Path::new(&p("new")).exists(),
        "a refused sweep left a folder"
    );
    assert_eq!(
        std::fs::read_to_string(p("earlier.json")).unwrap(),
        "an earlier result"
    );
    for k in ["0/2", "1/2"] {
        let part = p(&format!("p{}.json", &k[..1]));
        ok(&[
            "sweep", "w1", "--sigma", "4", "--runs", "2", "-q", "--shard", k, "--json", &part,
        ]);
    }
    let err = fails(&[
        "merge",
        &p("p0.json"),
        &p("p1.json"),
        "-q",
        "--svg",
        &p("new/m.svg"),
        "--json",
        &p("blocker/m.json"),
    ]);
    named(&err, "--json");
    assert!(
        !Path::new(&p("new")).exists(),
        "a refused merge left a folder"
    );
    // `run`: its --out folder is not left behind when its log's folder cannot be made.
    let err = fails(&[
        "run",
        "w1-room",
        "-q",
        "--out",
        &p("new/run"),
        "--log",
        &p("blocker/r.mcap"),
    ]);
    named(&err, "--log");
    assert!(!Path::new(&p("new")).exists());
    let err = fails(&["run", "w1-room", "-q", "--out", &p("blocker/o"), "--no-log"]);
    named(&err, "--out");
    // A physics sweep refused after its --log-dir was made (a shard needs --json) leaves no
    // empty log folder (it did).
    let err = fails(&[
        "sweep",
        "--physics",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "2",
        "-q",
        "--shard",
        "0/2",
        "--log-dir",
        &p("new/logs"),
    ]);
    assert!(err.contains("--shard K/N needs --json"), "{err}");
    assert!(
        !Path::new(&p("new")).exists(),
        "a refused sweep left its log folder"
    );
    let err = fails(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--log-dir",
        &p("new/logs"),
        "--svg",
        &p("blocker/c.svg"),
    ]);
    named(&err, "--svg");
    assert!(
        !Path::new(&p("new")).exists(),
        "a refused compare left its log folder"
    );
    // The file in the way is as it was.
    assert_eq!(
        std::fs::read_to_string(p("blocker")).unwrap(),
        "a file, not a folder"
    );
}

#[test]
fn sigma_0_is_the_physics_pipelines_paper_0_and_refused_by_the_idealised_one() {
    let physics = |noise: &[&str]| {
        let mut args = vec![
            "sweep",
            "--physics",
            "w1-room",
            "--runs",
            "2",
            "-q",
            "--json",
            "-",
        ];
        args.extend_from_slice(noise);
        ok(&args)
    };
    let by_sigma = physics(&["--sigma", "0"]);
    let by_name = physics(&["--noise", "paper:0"]);
    assert_eq!(by_sigma, by_name);
    let json: serde_json::Value = serde_json::from_str(&by_sigma).unwrap();
    assert_eq!(json["header"]["noises"][0], "paper:0", "{json}");
    // It runs as the ideal profile does: every run closes its loop correctly.
    assert!(by_sigma.contains("\"correct\": 2"), "{by_sigma}");
    // The idealised sweep and trace say why not, and what to use.
    for args in [
        vec!["sweep", "w1", "--sigma", "0", "--runs", "1", "-q"],
        vec!["trace", "w1", "--sigma", "0"],
    ] {
        let err = fails(&args);
        assert!(err.contains("--sigma 0: σ% must be > 0 here"), "{err}");
        assert!(err.contains("sweep --physics --sigma 0"), "{err}");
    }
    // The bounds are one rule for both spellings.
    for (noise, why) in [
        ("--sigma=-1", "--sigma: σ% must be a number of at least 0"),
        (
            "--noise=paper:-1",
            "--noise paper:-1: σ% must be a number of at least 0",
        ),
        ("--sigma=1001", "--sigma: σ% must be at most 1000"),
        (
            "--noise=paper:1001",
            "--noise paper:1001: σ% must be at most 1000",
        ),
    ] {
        let args = ["sweep", "--physics", "w1-room", "--runs", "1", "-q", noise];
        let err = fails(&args);
        assert!(err.contains(why), "{err}");
    }
    // `run --noise` too (the mapper refused it after the run had begun).
    let err = fails(&["run", "w1-room", "--noise", "paper:1001", "--no-log"]);
    assert!(err.contains("σ% must be at most 1000"), "{err}");
}
