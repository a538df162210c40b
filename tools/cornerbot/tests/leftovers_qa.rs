//! Four small defects earlier sessions left: `inspect`'s advice on a damaged log matches what
//! `recover` then does; `run`'s default folder names one set of settings one way; the `--csv` of
//! `sweep --physics` and `compare` records the mapper settings; their JSON records a start off
//! the behaviour's follow distance.

mod common;

use std::path::{Path, PathBuf};

use common::{out_folders, root, run_in as cornerbot, s, Scratch};
use serde_json::Value;

/// A scratch folder, removed with everything in it when the test ends (passed or failed).
/// A scratch folder of this test file, removed when the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::new("leftovers_qa", name)
}

/// `cornerbot ARGS` in `dir`, which must succeed: its standard output.
fn ok(dir: &Path, args: &[&str]) -> String {
    let (code, out, err) = cornerbot(dir, args);
    assert_eq!(code, Some(0), "cornerbot {args:?}: {err}");
    out
}

/// The w1 room's log (a short run), in `dir`.
fn w1_log(dir: &Path) -> PathBuf {
    let out = dir.join("w1");
    ok(&root(), &["run", "w1-room", "--out", s(&out)]);
    out.join("run.mcap")
}

// --- 1. `inspect` of a damaged log says what `recover` would keep -------------------------

#[test]
fn inspect_of_a_log_cut_inside_its_first_chunk_says_recover_would_keep_nothing() {
    let dir = scratch("cut-first-chunk");
    let bytes = std::fs::read(w1_log(&dir.0)).unwrap();
    let cut = dir.0.join("cut.mcap");
    std::fs::write(&cut, &bytes[..3000]).unwrap();

    let (code, out, err) = cornerbot(&dir.0, &["inspect", s(&cut), "--json"]);
    assert_eq!(code, Some(1), "a damaged log is an error: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // The cut lies inside the first chunk: no chunk is whole.
    assert_eq!(v["chunk_count"], 0, "{out}");
    assert!(v["damage"]["offset"].as_u64().unwrap() < 3000, "{out}");
    assert_eq!(v["recoverable"]["messages"], 0, "{out}");
    assert_eq!(v["recoverable"]["chunks"], 0, "{out}");

    let (code, out, err) = cornerbot(&dir.0, &["inspect", s(&cut)]);
    assert_eq!(code, Some(1));
    assert!(
        out.contains("recover:   would keep nothing: no complete chunk is readable"),
        "{out}"
    );
    assert!(
        err.contains("(`cornerbot recover` would keep nothing: no complete chunk is readable)"),
        "{err}"
    );
    assert!(!err.contains("keeps the complete chunks"), "{err}");
    assert!(!out.contains("run `cornerbot recover`"), "{out}");

    // And so it is: recover keeps nothing and writes nothing.
    let (code, _, err) = cornerbot(&dir.0, &["recover", s(&cut)]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no message could be kept"), "{err}");
    assert!(!dir.0.join("cut.recovered.mcap").exists());
}

#[test]
fn inspect_of_a_log_cut_later_says_what_recover_then_keeps() {
    let dir = scratch("cut-later");
    let bytes = std::fs::read(w1_log(&dir.0)).unwrap();
    let cut = dir.0.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, out, _) = cornerbot(&dir.0, &["inspect", s(&cut), "--json"]);
    assert_eq!(code, Some(1));
    let inspected: Value = serde_json::from_str(&out).unwrap();
    let (code, text_out, err) = cornerbot(&dir.0, &["inspect", s(&cut)]);
    assert_eq!(code, Some(1));

    let out = dir.0.join("kept.mcap");
    let report: Value =
        serde_json::from_str(&ok(&dir.0, &["recover", s(&cut), "-o", s(&out), "--json"])).unwrap();
    let r = &inspected["recoverable"];
    assert!(r["messages"].as_u64().unwrap() > 0, "{inspected}");
    assert_eq!(r["messages"], report["messages_recovered"]);
    assert_eq!(r["chunks"], report["chunks_recovered"]);
    assert_eq!(r["bytes_lost"], report["bytes_lost"]);
    let said = format!(
        "would keep {} messages in {} complete chunks, losing {} bytes",
        r["messages"], r["chunks"], r["bytes_lost"]
    );
    assert!(
        text_out.contains(&format!("recover:   {said}")),
        "{text_out}"
    );
    assert!(
        err.contains(&format!("(`cornerbot recover` {said})")),
        "{err}"
    );

    // A whole log has nothing to recover.
    let (code, out, _) = cornerbot(
        &dir.0,
        &["inspect", s(&dir.0.join("w1/run.mcap")), "--json"],
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["recoverable"].is_null(), "{out}");
}

// --- 2. `run`'s default folder: one name per set of settings -------------------------------

/// The default folder `run w1-room --no-log --mapper M …` writes (alone in a fresh `out/`).
fn folder_of(dir: &Path, mapper: &[&str]) -> String {
    let _ = std::fs::remove_dir_all(dir.join("out"));
    let mut args = vec!["run", "w1-room", "--no-log"];
    for m in mapper {
        args.extend(["--mapper", m]);
    }
    ok(dir, &args);
    let folders = out_folders(dir);
    assert_eq!(folders.len(), 1, "{folders:?}");
    folders[0].clone()
}

#[test]
fn equal_settings_name_one_folder_and_different_ones_never_share_it() {
    let dir = scratch("folders");
    let d = &dir.0;
    // Numbers as their parsed value's shortest form.
    let beta = folder_of(d, &["beta=0.999"]);
    assert_eq!(beta, "run-w1-room-seed1-beta=0.999");
    assert_eq!(folder_of(d, &["beta=0.9990"]), beta);
    assert_eq!(folder_of(d, &["beta=9.99e-1"]), beta);
    assert_eq!(folder_of(d, &["beta = 0.999000"]), beta);
    assert_ne!(folder_of(d, &["beta=0.9991"]), beta);
    // A float's `.0` left out; an integer as it is.
    let r = folder_of(d, &["r*=2"]);
    assert_eq!(r, "run-w1-room-seed1-r_star=2");
    assert_eq!(folder_of(d, &["r_star=2.0"]), r);
    assert_eq!(folder_of(d, &["r_star=2e0"]), r);
    assert_ne!(folder_of(d, &["r_star=2.5"]), r);
    let frame = folder_of(d, &["max_frame=12"]);
    assert_eq!(frame, "run-w1-room-seed1-max_frame=12");
    assert_ne!(folder_of(d, &["max_frame=11"]), frame);
    // Keys in one order, whatever order they are given in.
    let both = folder_of(d, &["alpha=0.95", "max_frame=12"]);
    assert_eq!(both, "run-w1-room-seed1-alpha=0.95-max_frame=12");
    assert_eq!(folder_of(d, &["max_frame=12", "alpha=0.95"]), both);
    assert_ne!(folder_of(d, &["max_frame=12", "alpha=0.96"]), both);
    // Enum spellings, and a variant that replaces a setting given before it: the folder says
    // what the run used, so the two orders (different settings) name different folders.
    assert_eq!(
        folder_of(d, &["dof=n_minus_1"]),
        folder_of(d, &["dof=n-minus-one"])
    );
    let replaced = folder_of(d, &["eta=paper", "variant=renormalised"]);
    assert_eq!(
        replaced,
        "run-w1-room-seed1-eta=renormalised-variant=renormalised"
    );
    assert_eq!(
        folder_of(d, &["variant=renormalized", "eta=renormalised"]),
        replaced
    );
    assert_eq!(
        folder_of(d, &["variant=renormalised", "eta=paper"]),
        "run-w1-room-seed1-eta=paper-variant=renormalised"
    );
}

#[test]
fn a_float_for_an_integer_and_a_key_given_twice_are_still_refused_and_make_no_folder() {
    let dir = scratch("refused");
    for mapper in [
        ["max_frame=12.0", "beta=0.999"],
        ["beta=0.999", "beta=0.9990"],
        ["r*=2", "r_star=2"],
    ] {
        let mut args = vec!["run", "w1-room", "--no-log"];
        for m in mapper {
            args.extend(["--mapper", m]);
        }
        let (code, _, err) = cornerbot(&dir.0, &args);
        assert_eq!(code, Some(1), "{mapper:?}: {err}");
        assert!(err.contains("--mapper"), "{err}");
        assert!(!dir.0.join("out").exists(), "{mapper:?}");
    }
}

// --- 3. the `--csv` of `sweep --physics` and `compare` names the mapper settings -----------

/// The CSV at `path`: its header's columns and its rows' fields (no field here is quoted).
fn csv_lines(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn a_physics_csv_names_the_mapper_settings_it_was_run_with() {
    let dir = scratch("csv");
    let (csv, part, merged) = (
        dir.0.join("beta.csv"),
        dir.0.join("part.json"),
        dir.0.join("merged.csv"),
    );
    let sweep = [
        "sweep",
        "--physics",
        "w1-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--beta",
        "0.999",
        "--mapper",
        "max_frame=12",
    ];
    let mut args = sweep.to_vec();
    args.extend(["--csv", s(&csv)]);
    ok(&root(), &args);
    let rows = csv_lines(&csv);
    assert_eq!(rows[0].len(), 29, "{rows:?}");
    assert_eq!(rows[0].last().unwrap(), "mapper_settings");
    assert_eq!(rows[1].last().unwrap(), "beta = 0.999; max_frame = 12");
    // A merge of the parts writes the same file.
    let mut args = sweep.to_vec();
    args.extend(["--shard", "0/1", "--json", s(&part)]);
    ok(&root(), &args);
    ok(&root(), &["merge", s(&part), "--csv", s(&merged), "-q"]);
    assert_eq!(
        std::fs::read_to_string(&merged).unwrap(),
        std::fs::read_to_string(&csv).unwrap()
    );

    let compared = dir.0.join("compare.csv");
    ok(
        &root(),
        &[
            "compare",
            "w1-room",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "-q",
            "--mapper",
            "beta=0.999",
            "--csv",
            s(&compared),
        ],
    );
    let rows = csv_lines(&compared);
    assert_eq!(rows[0].last().unwrap(), "mapper_settings");
    assert_eq!(rows[1].last().unwrap(), "beta = 0.999");
}

// --- 4. the physics JSON gives a start off the behaviour's follow distance ------------------

#[test]
fn sweep_and_compare_json_give_a_start_off_the_behaviours_follow_distance() {
    let dir = scratch("start");
    let root = root().canonicalize().unwrap();
    let scenario = dir.0.join("off.ron");
    std::fs::write(
        &scenario,
        format!(
            "Scenario(\n    name: \"off\",\n    world: File({:?}),\n    robot: {:?},\n    \
             noise: Paper(sigma_percent: 8.0),\n    limits: (max_time_s: 400.0, max_laps: 1),\n    \
             start: Auto(follow_distance: 0.25, setback: 0.25),\n)\n",
            root.join("scenarios/paper/w1-room.ron"),
            root.join("assets/robots/paper.ron"),
        ),
    )
    .unwrap();
    let run: Value = serde_json::from_str(&ok(
        &dir.0,
        &["run", s(&scenario), "--no-log", "--json", "--out", "run"],
    ))
    .unwrap();
    assert_eq!(run["start_follow_distance"], 0.25);
    let (sweep, compare) = (dir.0.join("sweep.json"), dir.0.join("compare.json"));
    let common = ["--noise", "ideal", "--runs", "1", "-q", "--json"];
    let mut args = vec!["sweep", "--physics", s(&scenario)];
    args.extend(common);
    args.push(s(&sweep));
    ok(&dir.0, &args);
    let mut args = vec!["compare", s(&scenario)];
    args.extend(common);
    args.push(s(&compare));
    ok(&dir.0, &args);
    for file in [&sweep, &compare] {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
        assert_eq!(
            v["header"]["scenarios"][0]["start_follow_distance"],
            run["start_follow_distance"],
            "{}",
            file.display()
        );
    }
    // The bundled scenarios start at their behaviour's distance: nothing to say.
    let plain = dir.0.join("plain.json");
    let mut args = vec!["sweep", "--physics", "w1-room"];
    args.extend(common);
    args.push(s(&plain));
    ok(&dir.0, &args);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&plain).unwrap()).unwrap();
    assert!(
        v["header"]["scenarios"][0]
            .get("start_follow_distance")
            .is_none(),
        "{v}"
    );
}
