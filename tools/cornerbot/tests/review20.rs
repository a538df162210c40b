//! Review of sessions 19–20 (variants, mixed folders) from the command line: each test failed
//! before its fix.

mod common;
#[path = "../../../crates/runlog/tests/common/python.rs"]
mod python;

use common::{fails, paper_robot, physics_sweep_fails, root, run_in, s, Scratch};

#[test]
fn the_idealised_sweep_refuses_a_variant_given_twice() {
    // Before: `n-minus-1,n-minus-one` (one variant, two spellings) ran two tables of it, each
    // of whose world and overall totals counted both tables' runs (a cell of 1 run beside a
    // total of 2), with `variants: ["n-minus-1", "n-minus-1"]` in the JSON.
    for list in ["paper,paper", "n-minus-1,n-minus-one"] {
        let err = fails(&[
            "sweep",
            "w1",
            "--sigma",
            "8",
            "--runs",
            "1",
            "--variant",
            list,
        ]);
        assert!(err.contains("is given twice"), "{list}: {err}");
    }
}

#[test]
fn run_of_a_folder_names_the_files_it_found() {
    // Before: "DIR: run takes one scenario, this names 2", with one scenario and a file that
    // loads as nothing, neither named.
    let dir = Scratch::outside("cornerbot-review20", "folder");
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        dir.join("room.ron"),
    )
    .unwrap();
    std::fs::write(
        dir.join("s.ron"),
        format!(
            "Scenario(world: File(\"room.ron\"), robot: {:?}, noise: Ideal, seed: 1)\n",
            paper_robot()
        ),
    )
    .unwrap();
    std::fs::write(dir.join("z.ron"), "garbage\n").unwrap();
    let (code, _, err) = run_in(&root(), &["run", s(&dir), "--no-log"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("this names 2 ("), "{err}");
    assert!(err.contains("s.ron, ") && err.contains("z.ron)"), "{err}");
}

#[test]
fn a_list_of_variants_takes_the_spellings_one_variant_takes() {
    // Before: `--variant renormalized` ran (as `--mapper variant=renormalized`), but
    // `--variant paper,renormalized` was refused, "unknown variant", and so was the idealised
    // sweep's and trace's `--variant renormalized`.
    let (code, _, err) = run_in(
        &root(),
        &[
            "sweep",
            "--physics",
            "w1",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "--variant",
            "paper,renormalized",
            "--max-laps",
            "1",
            "-q",
            "--json",
            "-",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    let (code, out, err) = run_in(
        &root(),
        &[
            "sweep",
            "w1",
            "--sigma",
            "8",
            "--runs",
            "1",
            "--variant",
            "paper,renormalized",
            "-q",
            "--json",
            "-",
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("\"renormalised\""), "{out}");
    // The two spellings of one variant are one variant given twice.
    let err = physics_sweep_fails(&["--variant", "renormalised,renormalized"]);
    assert!(err.contains("`renormalised` is given twice"), "{err}");
}

#[test]
fn check_py_scores_a_lap_past_unreached_corners_as_the_run_does() {
    // The right triangle of crates/testbed/tests/review20.rs: each lap's detection of its
    // square corner is correct (2 missed before it), in result.json and in check.py's
    // recomputation from the log alike. Before, both called it the same corner twice.
    if !python::require_python(&["mcap"]) {
        return;
    }
    let dir = Scratch::outside("cornerbot-review20", "rtri");
    std::fs::write(
        dir.join("rtri.ron"),
        format!(
            "Scenario(world: Inline(World(name: \"rtri\", boundary: [(0, 0), (5, 0), (0, 5)])), \
             robot: {:?}, noise: Ideal, seed: 1, start: Auto(setback: 0.5), \
             mapper: (beta: 0.9999999), limits: (max_time_s: 300.0, max_laps: 3))\n",
            paper_robot()
        ),
    )
    .unwrap();
    let (code, out, err) = run_in(&dir, &["run", "rtri.ron", "--out", "out", "-q"]);
    assert_eq!(code, Some(0), "{err}");
    let result = std::fs::read_to_string(dir.join("out/result.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&result).unwrap();
    let correct = v["detection"]["correct"].as_u64().unwrap();
    assert!(correct >= 2, "{out}{err}: {}", v["detection"]);
    let o = std::process::Command::new("python3")
        .arg(root().join("tools/score-check/check.py"))
        .arg(dir.join("out"))
        .output()
        .expect("python3 runs");
    let (pout, perr) = common::text(&o);
    assert!(o.status.success(), "check.py: {pout}{perr}");
    assert!(pout.contains(&format!("{correct} correct")), "{pout}{perr}");
}

#[test]
fn a_sigma_given_twice_is_refused() {
    // Before: `sweep --sigma 8,8` printed the σ% 8 row twice, on the same seeds, and every
    // world's and the overall total counted its runs twice (the physics sweep refuses a profile
    // given twice).
    let err = fails(&["sweep", "w1", "--sigma", "8,8.0", "--runs", "1"]);
    assert!(err.contains("σ% 8 is given twice"), "{err}");
}
