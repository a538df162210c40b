//! Flag and argument checks of `sweep`, `sweep --physics`, `compare`, `trace` and `run`: bad values
//! fail at once, with a message naming the flag, before any run or allocation.

mod common;

use std::path::PathBuf;

use common::{cornerbot, root};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("args", name)
}

/// Run `args`, expect failure, and return standard error.
fn fails(args: &[&str]) -> String {
    let o = cornerbot(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    err
}

/// Run `args`, expect success, and return standard error.
fn succeeds(args: &[&str]) -> String {
    let o = cornerbot(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{args:?} failed: {err}");
    err
}

#[test]
fn huge_runs_are_refused_before_any_work() {
    for args in [
        &["sweep", "w1", "--sigma", "8", "--runs", "4000000000", "-q"][..],
        &["sweep", "--runs", "1000000000", "-q"],
        &["sweep", "--physics", "--runs", "1000000000", "-q"],
        &["compare", "w1", "--runs", "4000000000", "-q"],
        &[
            "sweep",
            "w1",
            "--runs",
            "4000000000",
            "--shard",
            "0/1000",
            "--json",
            "-",
            "-q",
        ],
    ] {
        let err = fails(args);
        assert!(err.contains("--runs") && err.contains("10000000"), "{err}");
    }
}

#[test]
fn zero_runs_and_zero_lap_limits_are_refused() {
    for args in [
        &["sweep", "w1", "--runs", "0", "-q"][..],
        &["compare", "w1", "--runs", "0", "-q"],
        &["sweep", "--physics", "w1", "--runs", "0", "-q"],
    ] {
        let err = fails(args);
        assert!(err.contains("--runs must be at least 1"), "{err}");
    }
    let out = tmp("trace-max-laps-0");
    for args in [
        &["sweep", "w1", "--max-laps", "0", "-q"][..],
        &["sweep", "--physics", "w1", "--max-laps", "0", "-q"],
        &["compare", "w1", "--max-laps", "0", "-q"],
        &[
            "trace",
            "w1",
            "--max-laps",
            "0",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let err = fails(args);
        assert!(err.contains("--max-laps must be at least 1"), "{err}");
    }
}

#[test]
fn sigma_must_be_positive_and_finite() {
    let out = tmp("trace-sigma-0");
    for sigma in ["0", "-1", "nan", "inf"] {
        let sigma = &format!("--sigma={sigma}");
        for args in [
            &["sweep", "-q", "w1", "--runs", "1", sigma][..],
            &["trace", "w1", sigma, "--out", out.to_str().unwrap()],
        ] {
            let err = fails(args);
            assert!(
                err.contains("--sigma: σ% must be a finite number > 0")
                    || err.contains("--sigma 0: σ% must be > 0"),
                "{err}"
            );
            assert!(!err.contains("odometry"), "{err}");
        }
        // A physics run takes σ% 0 (no odometry noise, as `--noise paper:0`: inputs_qa.rs).
        if sigma != "--sigma=0" {
            let err = fails(&["sweep", "--physics", "-q", "w1", "--runs", "1", sigma]);
            assert!(
                err.contains("--sigma: σ% must be a number of at least 0"),
                "{err}"
            );
            assert!(!err.contains("odometry"), "{err}");
        }
    }
}

#[test]
fn mapper_overrides_apply_together() {
    succeeds(&[
        "sweep",
        "-q",
        "w1",
        "--runs",
        "1",
        "--mapper",
        "nth_lap.window=2",
        "--mapper",
        "nth_lap.min_count=2",
    ]);
    // The README's example.
    succeeds(&[
        "sweep",
        "-q",
        "w1",
        "--runs",
        "1",
        "--mapper",
        "max_frame=4",
        "--mapper",
        "nth_lap.window=2",
        "--mapper",
        "nth_lap.min_count=2",
    ]);
    let out = tmp("trace-nth-lap");
    succeeds(&[
        "trace",
        "w1",
        "--mapper",
        "nth_lap.min_count=2",
        "--mapper",
        "nth_lap.window=2",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Together they are still checked.
    let err = fails(&["sweep", "-q", "w1", "--mapper", "nth_lap.window=2"]);
    assert!(err.contains("min_count"), "{err}");
}

#[test]
fn keys_a_cell_sets_are_refused_whatever_the_value() {
    for (given, flag) in [
        ("odometry.sigma_length=0.1", "--sigma"),
        ("sigma_length=0.1", "--sigma"),
        ("odometry.sigma_turn=0.2", "--sigma"),
        ("r_star=0.5", "--r-star"),
        ("r*=0.7", "--r-star"),
        ("eta=paper", "--variant"),
        ("dof=n", "--variant"),
        ("bpa=mass-conserving", "--variant"),
        ("variant=paper", "--variant"),
    ] {
        let err = fails(&["sweep", "-q", "w1", "--runs", "1", "--mapper", given]);
        assert!(err.contains(given) && err.contains(flag), "{err}");
        let out = tmp("trace-refused");
        let err = fails(&[
            "trace",
            "w1",
            "--mapper",
            given,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(err.contains(given) && err.contains(flag), "{err}");
    }
}

#[test]
fn a_key_given_both_ways_is_refused() {
    let err = fails(&[
        "sweep",
        "-q",
        "w1",
        "--runs",
        "1",
        "--mapper",
        "alpha=0.9",
        "--alpha",
        "0.95",
    ]);
    assert!(
        err.contains("alpha=0.9") && err.contains("--alpha"),
        "{err}"
    );
    let err = fails(&[
        "sweep", "-q", "w1", "--runs", "1", "--mapper", "beta=0.9", "--beta", "0.95",
    ]);
    assert!(err.contains("beta=0.9") && err.contains("--beta"), "{err}");
    let out = tmp("trace-both");
    let err = fails(&[
        "trace",
        "w1",
        "--mapper",
        "beta=0.9",
        "--beta",
        "0.95",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("--beta"), "{err}");
    // One way is fine (trace has no --alpha flag).
    succeeds(&["sweep", "-q", "w1", "--runs", "1", "--mapper", "alpha=0.9"]);
    succeeds(&[
        "trace",
        "w1",
        "--mapper",
        "alpha=0.95",
        "--out",
        out.to_str().unwrap(),
    ]);
}

#[test]
fn duplicate_worlds_and_scenarios_are_refused() {
    let err = fails(&["sweep", "-q", "w1", "scenarios/paper/w1-room.ron"]);
    assert!(
        err.contains("w1-room.ron") && err.contains("given twice"),
        "{err}"
    );
    let err = fails(&[
        "sweep",
        "--physics",
        "-q",
        "w1",
        "scenarios/physics/w1-room.ron",
    ]);
    assert!(
        err.contains("w1-room.ron") && err.contains("given twice"),
        "{err}"
    );
    // Two files of one name.
    let copy = tmp("w1-copy.ron");
    std::fs::copy(root().join("scenarios/paper/w1-room.ron"), &copy).unwrap();
    let err = fails(&["sweep", "-q", "w1", copy.to_str().unwrap()]);
    assert!(
        err.contains("scenarios/paper/w1-room.ron")
            && err.contains("w1-copy.ron")
            && err.contains("`w1-room`"),
        "{err}"
    );
}

#[test]
fn output_paths_are_checked_before_the_runs() {
    let dir = tmp("");
    let dir = dir.to_str().unwrap();
    // A folder that cannot be made (a missing one is made: inputs_qa.rs).
    let missing = "Cargo.toml/x.json";
    for (args, flag) in [
        (
            &["sweep", "-q", "w1", "--runs", "1", "--csv", dir][..],
            "--csv",
        ),
        (
            &["sweep", "-q", "w1", "--runs", "1", "--json", missing],
            "--json",
        ),
        (
            &[
                "sweep",
                "--physics",
                "-q",
                "w1",
                "--runs",
                "1",
                "--json",
                missing,
            ],
            "--json",
        ),
        (
            &["compare", "-q", "w1", "--runs", "1", "--json", missing],
            "--json",
        ),
    ] {
        let o = cornerbot(args);
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert!(!o.status.success(), "{args:?}: {err}");
        assert!(err.contains(flag), "{err}");
        // Nothing was run: no table, no timing line.
        assert!(out.is_empty(), "{out}");
        assert!(!err.contains(" runs in "), "{err}");
    }
}

#[test]
fn physics_sigma_with_noise_is_refused() {
    let o = cornerbot(&[
        "sweep",
        "--physics",
        "--sigma",
        "8",
        "--noise",
        "carpet",
        "-q",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("--sigma") && err.contains("--noise"), "{err}");
    // --noise alone still works (the default --sigma is no conflict).
    succeeds(&[
        "sweep",
        "--physics",
        "w1",
        "--noise",
        "carpet",
        "--runs",
        "1",
        "--max-laps",
        "1",
        "-q",
    ]);
}

#[test]
fn run_takes_a_bundled_scenario_name_as_compare_does() {
    let out = tmp("run-by-name");
    let err = succeeds(&[
        "run",
        "w2-l-room",
        "--no-log",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("scenario w2-l-room"), "{err}");
    assert!(out.join("result.json").exists());
    let err = fails(&["run", "no-such-scenario", "--no-log"]);
    assert!(err.contains("no-such-scenario: no such file"), "{err}");
}
