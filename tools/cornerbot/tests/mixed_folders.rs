//! A researcher's folder that keeps a scenario beside its world and robot files, given to the
//! commands that take a folder: each takes its own kind of file and skips the others with a
//! note. Before, `sweep --physics DIR` refused the folder at its world file ("this is a world
//! file, not a scenario"), `sweep DIR` at its scenario, and `run DIR` said the folder named
//! three scenarios.

mod common;

use common::{paper_robot, root, run_in, s, Scratch};

/// A folder with a world, a scenario of it and a robot description (the paper robot's).
fn mixed(name: &str) -> Scratch {
    let dir = Scratch::outside("cornerbot-mixed-folders", name);
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        dir.join("room.ron"),
    )
    .unwrap();
    std::fs::copy(paper_robot(), dir.join("robot.ron")).unwrap();
    std::fs::write(
        dir.join("scenario.ron"),
        "Scenario(world: File(\"room.ron\"), robot: \"robot.ron\", noise: Ideal, seed: 1, \
         limits: (max_time_s: 400.0, max_laps: 2))\n",
    )
    .unwrap();
    dir
}

/// `cornerbot sweep --physics PATH --noise ideal --runs 1` in `dir`.
fn physics_sweep(dir: &std::path::Path, path: &str) -> (Option<i32>, String, String) {
    run_in(
        dir,
        &[
            "sweep",
            "--physics",
            path,
            "--noise",
            "ideal",
            "--runs",
            "1",
        ],
    )
}

#[test]
fn physics_sweep_takes_the_scenarios_of_a_mixed_folder() {
    let dir = mixed("physics");
    let (code, out, err) = physics_sweep(&dir, s(&dir));
    assert_eq!(code, Some(0), "{err}");
    // The table has the one scenario's column (named after its world).
    assert!(out.contains("w1-room"), "{out}");
    for (file, kind) in [
        ("room.ron", "a world file"),
        ("robot.ron", "a robot description"),
    ] {
        let note = format!(
            "note: {}: skipped, {kind} (sweep --physics takes scenario files)",
            s(&dir.join(file))
        );
        assert!(err.contains(&note), "{note} not in:\n{err}");
    }
    assert!(!err.contains("scenario.ron: skipped"), "{err}");
}

#[test]
fn the_idealised_sweep_and_trace_take_the_worlds_of_a_mixed_folder() {
    let dir = mixed("ideal");
    let (code, out, err) = run_in(&dir, &["sweep", s(&dir), "--sigma", "8", "--runs", "1"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("w1-room"), "{out}");
    assert!(
        err.contains(&format!(
            "note: {}: skipped, a scenario file (sweep takes world files)",
            s(&dir.join("scenario.ron"))
        )),
        "{err}"
    );
    assert!(
        err.contains("robot.ron: skipped, a robot description"),
        "{err}"
    );
    let trace = dir.join("trace.jsonl");
    let (code, _, err) = run_in(
        &dir,
        &[
            "trace",
            s(&dir),
            "--sigma",
            "8",
            "--seed",
            "1",
            "--json",
            s(&trace),
        ],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("(trace takes world files)"), "{err}");
    assert!(std::fs::metadata(&trace).unwrap().len() > 0);
}

#[test]
fn run_takes_the_one_scenario_of_a_mixed_folder() {
    let dir = mixed("run");
    let out = dir.join("out");
    let (code, _, err) = run_in(&dir, &["run", s(&dir), "--out", s(&out), "--no-log"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("scenario w1-room"), "{err}");
    assert!(err.contains("(run takes scenario files)"), "{err}");
    assert!(out.join("result.json").is_file());
}

#[test]
fn a_folder_without_the_kind_wanted_is_refused_saying_what_it_holds() {
    let dir = mixed("refused");
    std::fs::remove_file(dir.join("scenario.ron")).unwrap();
    let (code, _, err) = physics_sweep(&dir, s(&dir));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "{}: none of the 2 .ron files in this folder is a scenario file (they are robot \
             descriptions and world files)",
            s(&dir)
        )),
        "{err}"
    );
    std::fs::remove_file(dir.join("robot.ron")).unwrap();
    let (code, _, err) = run_in(&dir, &["run", s(&dir), "--no-log"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("the one .ron file in this folder is a world file, not a scenario file"),
        "{err}"
    );
}

#[test]
fn a_file_named_alone_is_still_refused_by_what_it_is() {
    let dir = mixed("named");
    let (code, _, err) = physics_sweep(&dir, s(&dir.join("room.ron")));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("this is a world file, not a scenario"),
        "{err}"
    );
}

#[test]
fn a_broken_file_in_a_folder_is_reported_not_skipped() {
    let dir = mixed("broken");
    std::fs::write(
        dir.join("typo.ron"),
        "Scenario(world: File(\"room.ron\"), nois: Ideal)\n",
    )
    .unwrap();
    let (code, _, err) = physics_sweep(&dir, s(&dir));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("typo.ron"), "{err}");
    assert!(!err.contains("typo.ron: skipped"), "{err}");
}
