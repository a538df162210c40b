//! A small noise/slip study as a researcher runs it: own `Custom(…)` profiles, `compare` and
//! `sweep --physics` on them, shards merged, and the study's bad inputs refused before any work.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, fails, physics_sweep_fails, root, text};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("study_qa", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A one-lap scenario of the small room in `dir/NAME.ron` with `noise`, kept outside the
/// checkout (so its world and robot are named by absolute path).
fn scenario(dir: &str, name: &str, noise: &str) -> PathBuf {
    let dir = tmp(dir);
    std::fs::create_dir_all(&dir).unwrap();
    let root = root().canonicalize().unwrap();
    let path = dir.join(format!("{name}.ron"));
    std::fs::write(
        &path,
        format!(
            "Scenario(\n    name: \"{name}\",\n    world: File(\"{}\"),\n    robot: \"{}\",\n    \
             noise: {noise},\n    limits: (max_time_s: 400.0, max_laps: 2),\n)\n",
            root.join("scenarios/paper/w1-room.ron").display(),
            root.join("assets/robots/paper.ron").display(),
        ),
    )
    .unwrap();
    path
}

fn ok(args: &[&str]) -> String {
    let o = cornerbot(args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "cornerbot {args:?}: {err}");
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn compare_own_row_is_named_own_with_the_seeds_of_the_sweep() {
    let file = scenario(
        "own",
        "slippy",
        "Custom((slip_sigma: 0.03, wheel_scale_sigma: 0.01))",
    );
    let (c, sw) = (tmp("own-compare.json"), tmp("own-sweep.json"));
    let table = ok(&[
        "compare",
        s(&file),
        "--noise",
        "ideal,own",
        "--runs",
        "1",
        "-q",
        "--json",
        s(&c),
    ]);
    let dir = file.parent().unwrap();
    ok(&[
        "sweep",
        "--physics",
        s(dir),
        "--noise",
        "ideal,own",
        "--runs",
        "1",
        "-q",
        "--json",
        s(&sw),
    ]);
    let (c, sw) = (json(&c), json(&sw));
    // The row asked for as `own` is called `own`, not `custom`.
    assert_eq!(c["header"]["noises"], serde_json::json!(["ideal", "own"]));
    assert!(table.contains("| own |"), "{table}");
    // A comparison is the sweep's column for its scenario: same header, same runs.
    assert_eq!(c["header"], sw["header"]);
    for (row, total) in c["rows"]
        .as_array()
        .unwrap()
        .iter()
        .zip(sw["noise_totals"].as_array().unwrap())
    {
        assert_eq!(row["stats"], total["stats"]);
    }
    // Every column of the table is explained under it.
    for word in [
        "Precision:",
        "recall:",
        "bias:",
        "turn error:",
        "drift:",
        "sim time",
    ] {
        assert!(table.contains(word), "{word} not explained:\n{table}");
    }
}

#[test]
fn compare_own_beside_the_same_named_profile() {
    let file = scenario("same", "hard", "HardFloor");
    let out = ok(&[
        "compare",
        s(&file),
        "--noise",
        "hard-floor,own",
        "--runs",
        "1",
        "-q",
    ]);
    assert!(
        out.contains("| hard-floor |") && out.contains("| own |"),
        "{out}"
    );
}

#[test]
fn a_profile_too_noisy_for_the_mapper_is_refused_at_its_place() {
    let file = scenario(
        "wild",
        "wild",
        "Custom((base_scale_sigma: 5.0, wheel_scale_sigma: 5.0))",
    );
    let err = fails(&["compare", s(&file), "--noise", "own", "--runs", "1", "-q"]);
    assert!(err.contains("wild.ron:5:"), "{err}");
    assert!(
        err.contains("noise") && err.contains("sigma_turn_floor"),
        "{err}"
    );
    assert!(!err.contains("run 0"), "refused before any run: {err}");
}

#[test]
fn an_empty_noise_entry_is_named() {
    let err = fails(&[
        "compare",
        "w1-room",
        "--noise",
        "ideal,,carpet",
        "--runs",
        "1",
    ]);
    assert!(err.contains("--noise: entry 2 of 3 is empty"), "{err}");
}

#[test]
fn a_bad_paper_sigma_is_named_as_such() {
    for args in [
        &[
            "compare",
            "w1-room",
            "--noise",
            "ideal,paper:-1",
            "--runs",
            "1",
        ][..],
        &["run", "w1-room", "--noise", "paper:x"][..],
    ] {
        let err = fails(args);
        assert!(err.contains("σ% must be a number of at least 0"), "{err}");
    }
}

/// Part files of a 2-shard comparison of the small room.
fn parts(group: &str) -> [PathBuf; 2] {
    let file = scenario(group, "room", "Carpet");
    [0, 1].map(|k| {
        let part = tmp(&format!("{group}-part-{k}.json"));
        ok(&[
            "compare",
            s(&file),
            "--noise",
            "ideal,own",
            "--runs",
            "1",
            "-q",
            "--shard",
            &format!("{k}/2"),
            "--json",
            s(&part),
        ]);
        part
    })
}

#[test]
fn merge_refuses_a_hand_edited_shard_count_without_aborting() {
    let [p0, _] = parts("edited");
    let mut part = json(&p0);
    part["shard"]["count"] = serde_json::json!(u32::MAX);
    let edited = tmp("edited-huge-count.json");
    std::fs::write(&edited, part.to_string()).unwrap();
    let err = fails(&["merge", s(&edited)]);
    assert!(
        err.contains("shards missing: 4294967294 of 4294967295"),
        "{err}"
    );
}

#[test]
fn merge_names_a_file_given_twice_and_refuses_a_bad_csv_before_writing() {
    let [p0, p1] = parts("twice");
    let err = fails(&["merge", s(&p0), s(&p1), s(&p0)]);
    assert!(
        err.contains(&format!("{}: given twice", p0.display())),
        "{err}"
    );
    // An output that cannot be made (a CSV "in" a part file, whose folder cannot be made) is
    // refused before any other is written. (A physics merge once refused --csv itself; it now
    // writes the physics CSV.)
    let (out_json, out_csv) = (tmp("twice-merged.json"), p0.join("merged.csv"));
    let _ = std::fs::remove_file(&out_json);
    let err = fails(&[
        "merge",
        s(&p1),
        s(&p0),
        "--json",
        s(&out_json),
        "--csv",
        s(&out_csv),
    ]);
    assert!(err.contains("--csv"), "{err}");
    assert!(
        !out_json.exists(),
        "the JSON was written before --csv was refused"
    );
    // Without --csv the same parts merge (and `-q`, which every table command takes, is fine).
    ok(&["merge", s(&p1), s(&p0), "--json", s(&out_json), "-q"]);
    assert_eq!(json(&out_json)["header"]["noises"][1], "own");
}

#[test]
fn run_takes_q_like_the_table_commands() {
    let out = tmp("run-q");
    let _ = std::fs::remove_dir_all(&out);
    let file = scenario("run-q", "room", "Ideal");
    ok(&["run", s(&file), "--out", s(&out), "--no-log", "-q"]);
    assert!(out.join("result.json").exists());
}

// Second study pass: a follow-distance study and a β study from the first idea to the tables.

/// A physics sweep or comparison of scenarios that set their own behaviour or mapper sections
/// records those sections in its header. Before, the header held only each scenario's name,
/// limits, timing and noise, and `params.behavior` said follow_distance 0.2 for runs that used
/// 0.15: the JSON of a follow-distance study could not be traced back to its settings.
#[test]
fn physics_sweep_header_records_each_scenarios_behavior_and_mapper_sections() {
    let dir = "sections";
    // `noise` is the last field the helper writes, so the sections can follow it.
    let own = scenario(
        dir,
        "fd015",
        "Ideal,\n    behavior: (follow_distance: 0.15),\n    mapper: (beta: 0.999)",
    );
    scenario(dir, "plain", "Ideal");
    let (sw, c) = (tmp("sections-sweep.json"), tmp("sections-compare.json"));
    let folder = own.parent().unwrap();
    ok(&[
        "sweep",
        "--physics",
        s(folder),
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--json",
        s(&sw),
    ]);
    ok(&[
        "compare",
        s(&own),
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--json",
        s(&c),
    ]);
    let (sw, c) = (json(&sw), json(&c));
    let scenarios = sw["header"]["scenarios"].as_array().unwrap();
    let by_name = |n: &str| {
        scenarios
            .iter()
            .find(|x| x["name"] == n)
            .unwrap_or_else(|| panic!("no scenario {n} in {scenarios:?}"))
    };
    let fd = by_name("fd015");
    assert_eq!(fd["behavior"]["follow_distance"], 0.15);
    // Fields the section leaves out are at their defaults, the side is the circuit's.
    assert_eq!(fd["behavior"]["speed"], 0.18);
    assert_eq!(fd["behavior"]["side"], "Right");
    assert_eq!(fd["mapper"]["beta"], 0.999);
    assert_eq!(fd["mapper_fields"], serde_json::json!(["beta"]));
    // A scenario without sections keeps the header it had (no new keys).
    let plain = by_name("plain").as_object().unwrap();
    let keys: Vec<&str> = plain.keys().map(String::as_str).collect();
    assert_eq!(keys, ["limits", "name", "noise", "physics"], "{plain:?}");
    // A comparison's header says the same.
    assert_eq!(c["header"]["scenarios"][0], *fd);
}

/// The idealised-only flags of `sweep` are refused with `--physics` for their own reason, and
/// say what to do instead. Before, every one was refused because "the mapper's error model
/// follows each noise profile", which says nothing about β. (`--csv` was refused the same way;
/// it now writes the physics CSV, tests/physics_csv.rs; `--beta`, `--alpha`, `--variant` and
/// `--mapper` now apply over each scenario's mapper section, tests/mapper_options.rs.)
#[test]
fn idealised_only_flags_with_physics_say_what_to_use_instead() {
    let err = physics_sweep_fails(&["--r-star", "0.5"]);
    assert!(
        err.contains("--r-star applies to the idealised sweep only")
            && err.contains("`mapper: (…)` section"),
        "{err}"
    );
    let err = physics_sweep_fails(&["--turn-scale", "0"]);
    assert!(
        err.contains("error model follows each noise profile"),
        "{err}"
    );
}
