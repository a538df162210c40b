//! A sharded sweep as a batch scheduler runs it (docs/sharding.md): shards killed mid-run,
//! `merge` given its own part files as outputs, part files edited by hand, and `--shard` values
//! a script gets wrong.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{cornerbot_in, fresh_dir, text};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A small idealised sweep: 2 worlds × 2 σ × 2 runs = 8 jobs.
const SWEEP: [&str; 7] = ["sweep", "w1", "w7", "--sigma", "4,12", "--runs", "2"];

/// Shard `k/n` of [`SWEEP`], its part file `dir/part-K.json`.
fn shard(dir: &Path, k: u32, n: u32) -> PathBuf {
    let part = dir.join(format!("part-{k}.json"));
    let shard = format!("{k}/{n}");
    let mut args = SWEEP.to_vec();
    args.extend(["--shard", &shard, "--json", s(&part), "-q"]);
    let o = cornerbot_in(dir, &args);
    assert!(o.status.success(), "{args:?}: {}", text(&o).1);
    part
}

/// `cornerbot merge ARGS` in `dir`, which must fail; its standard error.
fn merge_fails(dir: &Path, args: &[&str]) -> String {
    let o = cornerbot_in(dir, &[&["merge"], args].concat());
    let (out, err) = text(&o);
    assert!(!o.status.success(), "merge {args:?} succeeded: {out}");
    assert!(out.is_empty(), "merge {args:?} printed a table: {out}");
    err
}

#[test]
fn merge_names_every_shard_that_was_killed() {
    let dir = fresh_dir("cluster_qa", "killed");
    let p0 = shard(&dir, 0, 4);
    let p2 = shard(&dir, 2, 4);
    // Shard 1, killed mid-run (SIGKILL, as a scheduler's time limit does): 49,000 runs on one
    // thread do not end before the part file, created before the first run, is seen.
    let p1 = dir.join("part-1.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args([
            "sweep",
            "--runs",
            "1000",
            "--threads",
            "1",
            "--shard",
            "1/4",
        ])
        .args(["--json", s(&p1), "-q"])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    while !p1.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the shard ended early");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read(&p1).unwrap(),
        b"",
        "a killed shard leaves its part empty"
    );
    // Shard 3 still running, say: its part file is just as empty.
    let p3 = dir.join("part-3.json");
    std::fs::write(&p3, "").unwrap();
    let out = dir.join("merged.json");
    let err = merge_fails(&dir, &[s(&p0), s(&p1), s(&p2), s(&p3), "--json", s(&out)]);
    let both = format!("{}, {}: empty;", p1.display(), p3.display());
    assert!(err.contains(&both), "{err}");
    assert!(err.contains("run it again"), "{err}");
    assert!(!out.exists(), "nothing written");

    // Run again, the shards merge.
    shard(&dir, 1, 4);
    shard(&dir, 3, 4);
    let o = cornerbot_in(
        &dir,
        &[
            "merge",
            "part-0.json",
            "part-1.json",
            "part-2.json",
            "part-3.json",
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
}

#[test]
fn merge_never_writes_over_a_part_file() {
    let dir = fresh_dir("cluster_qa", "outputs");
    let parts: Vec<PathBuf> = (0..2).map(|k| shard(&dir, k, 2)).collect();
    let before: Vec<Vec<u8>> = parts.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let names = ["part-0.json", "part-1.json"];
    for (flag, target) in [
        ("--json", "part-0.json"),
        ("--csv", "./part-1.json"),
        ("--svg", s(&parts[0])),
    ] {
        let err = merge_fails(&dir, &[&names[..], &[flag, target]].concat());
        assert!(
            err.contains(&format!("{flag} {target}: that is the part file")),
            "{err}"
        );
    }
    for (p, b) in parts.iter().zip(&before) {
        assert_eq!(&std::fs::read(p).unwrap(), b, "{} changed", p.display());
    }
    // Two outputs in one file: the second would replace the first.
    let err = merge_fails(
        &dir,
        &[&names[..], &["--json", "m.json", "--csv", "./m.json"]].concat(),
    );
    assert!(
        err.contains("--csv ./m.json: also the --json file"),
        "{err}"
    );
    assert!(!dir.join("m.json").exists());
    // Standard output is not a file: `--json -` with `--csv` is fine.
    let o = cornerbot_in(
        &dir,
        &[&["merge"], &names[..], &["--json", "-", "--csv", "m.csv"]].concat(),
    );
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(dir.join("m.csv").exists());
}

#[test]
fn a_hand_edited_part_file_is_refused_with_its_place() {
    let dir = fresh_dir("cluster_qa", "edited");
    let p0 = shard(&dir, 0, 2);
    let p1 = shard(&dir, 1, 2);
    let text1 = std::fs::read_to_string(&p1).unwrap();
    // The first run's outcome, misspelt.
    let at = text1.find("\"outcome\": \"").unwrap();
    let line = text1[..at].lines().count();
    let edited = text1.replacen("\"outcome\": \"", "\"outcome\": \"x", 1);
    std::fs::write(&p1, edited).unwrap();
    let err = merge_fails(&dir, &[s(&p0), s(&p1)]);
    assert!(
        err.contains(&format!("{}: not a part file", p1.display())),
        "{err}"
    );
    assert!(err.contains(&format!("at line {line} column")), "{err}");
}

#[test]
fn a_negative_shard_is_refused_as_a_shard() {
    let dir = fresh_dir("cluster_qa", "negative");
    let part = dir.join("part.json");
    let mut args = SWEEP.to_vec();
    args.extend(["--shard", "-1/4", "--json", s(&part), "-q"]);
    let o = cornerbot_in(&dir, &args);
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(
        err.contains("shard \"-1/4\": K is not a whole number of 0 or more"),
        "{err}"
    );
    assert!(!err.contains("-- -1"), "{err}");
    assert!(!part.exists());
}

#[test]
fn merge_names_the_setting_that_differs() {
    let dir = fresh_dir("cluster_qa", "differs");
    let p0 = shard(&dir, 0, 2);
    // Shard 1 of the same sweep, but with β changed: a script that lost a flag.
    let p1 = dir.join("part-1.json");
    let mut args = SWEEP.to_vec();
    args.extend(["--beta", "0.9", "--shard", "1/2", "--json", s(&p1), "-q"]);
    let o = cornerbot_in(&dir, &args);
    assert!(o.status.success(), "{}", text(&o).1);
    let err = merge_fails(&dir, &[s(&p0), s(&p1)]);
    assert!(
        err.contains("not the same sweep as")
            && err.contains("header.params.beta: 0.9 here, 0.99 in"),
        "{err}"
    );
}
