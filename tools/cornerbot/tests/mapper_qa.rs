//! The mapper through the command line under extreme inputs: every event of a `trace` passes
//! the documented invariants (docs/trace-format.md), extreme σ% is refused or runs sanely, and a
//! world of hundreds of corners finishes quickly.

mod common;

use std::path::PathBuf;
use std::time::Instant;

use common::{cornerbot, text};
use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("mapper_qa", name)
}

/// A number where docs/trace-format.md documents one (never null, never a string).
fn num(v: &Value, field: &str, line: &str) -> f64 {
    v.get(field)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("`{field}` is not a number in {line}"))
}

/// Focal elements: masses >= 0 summing to 1 within 1e-9, sets named as their masks say.
fn masses(list: &Value, line: &str) {
    let list = list
        .as_array()
        .unwrap_or_else(|| panic!("not a list: {line}"));
    let mut sum = 0.0;
    for s in list {
        let m = num(s, "mass", line);
        assert!(m >= 0.0, "{line}");
        let mask = s["mask"].as_u64().unwrap_or_else(|| panic!("{line}"));
        assert_eq!(
            s["set"].as_array().map(Vec::len),
            Some(mask.count_ones() as usize),
            "{line}"
        );
        sum += m;
    }
    assert!((sum - 1.0).abs() <= 1e-9, "masses sum to {sum}: {line}");
}

/// Checks one `mapper` event object against the documented fields and invariants.
fn check_event(e: &Value, line: &str) {
    let name = e["event"].as_str().unwrap_or_else(|| panic!("{line}"));
    let has = |fields: &[&str]| {
        for f in fields {
            assert!(e.get(*f).is_some(), "`{name}` without `{f}`: {line}");
        }
    };
    match name {
        "vertex" => {
            has(&[
                "vertex",
                "kind",
                "path_length",
                "heading_change",
                "pose",
                "covariance",
            ]);
            for f in ["path_length", "heading_change"] {
                num(e, f, line);
            }
            let pose = e["pose"].as_array().unwrap();
            assert!(pose.len() == 3 && pose.iter().all(Value::is_f64), "{line}");
            let cov = e["covariance"].as_array().unwrap();
            assert!(
                cov.iter()
                    .flat_map(|r| r.as_array().unwrap())
                    .all(Value::is_f64),
                "{line}"
            );
        }
        "hypothesis_made" => {
            has(&[
                "hypothesis",
                "vertex",
                "start",
                "mahalanobis2",
                "initial_support",
            ]);
            assert!(num(e, "mahalanobis2", line) >= 0.0, "{line}");
            assert!(
                (0.0..=1.0).contains(&num(e, "initial_support", line)),
                "{line}"
            );
        }
        "evidence" => {
            has(&["vertex", "phi_raw", "phi0", "bpa", "tests"]);
            for p in e["phi_raw"].as_array().unwrap() {
                let phi = p[1].as_f64().unwrap_or_else(|| panic!("{line}"));
                assert!((0.0..=1.0).contains(&phi), "{line}");
            }
            assert!((0.0..=1.0).contains(&num(e, "phi0", line)), "{line}");
            masses(&e["bpa"], line);
            for t in e["tests"].as_array().unwrap() {
                for f in ["mean", "sigma", "z2", "phi"] {
                    num(t, f, line);
                }
                assert!(t["n"].is_u64(), "{line}");
            }
        }
        "belief" => {
            has(&[
                "vertex",
                "cause",
                "frame",
                "global",
                "conflict",
                "total_conflict",
                "hypotheses",
                "bel_none",
                "pl_none",
            ]);
            masses(&e["global"], line);
            let k = num(e, "conflict", line);
            if e["total_conflict"] == Value::Bool(true) {
                assert_eq!(k, 1.0, "{line}");
            } else {
                assert!((0.0..1.0).contains(&k), "K = {k}: {line}");
            }
            let hyps = e["hypotheses"].as_array().unwrap();
            assert_eq!(
                e["frame"].as_array().unwrap().len(),
                hyps.len() + 1,
                "{line}"
            );
            for h in hyps {
                let (bel, pl) = (num(h, "bel", line), num(h, "pl", line));
                assert!(
                    bel >= 0.0 && bel <= pl + 1e-12 && pl <= 1.0 + 1e-12,
                    "{line}"
                );
            }
            assert!(
                num(e, "bel_none", line) <= num(e, "pl_none", line) + 1e-12,
                "{line}"
            );
        }
        "rejected" => has(&["hypothesis", "vertex", "reason"]),
        "merged" => has(&["from", "into", "vertex"]),
        "dropped" => {
            has(&["hypothesis", "vertex", "pl"]);
            assert!((0.0..=1.0 + 1e-12).contains(&num(e, "pl", line)), "{line}");
        }
        "accepted" => {
            has(&["hypothesis", "vertex", "at_vertex", "belief"]);
            assert!(num(e, "belief", line) <= 1.0 + 1e-12, "{line}");
        }
        "input_rejected" => has(&["index", "reason"]),
        other => panic!("undocumented event `{other}`: {line}"),
    }
}

/// Checks every line of a trace; returns the number of mapper events.
fn check_trace(jsonl: &str) -> usize {
    let mut n = 0;
    let lines: Vec<&str> = jsonl.lines().collect();
    assert!(lines.len() >= 2);
    for (i, line) in lines.iter().enumerate() {
        let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
        match v["type"].as_str() {
            Some("header") => assert_eq!(i, 0),
            Some("step") => {
                let input = &v["input"];
                for f in ["path_length", "heading_change", "time"] {
                    num(input, f, line);
                }
            }
            Some("mapper") => {
                check_event(&v["event"], line);
                n += 1;
            }
            Some("result") => assert_eq!(i, lines.len() - 1),
            other => panic!("undocumented line type {other:?}: {line}"),
        }
    }
    n
}

fn trace(world: &str, extra: &[&str], name: &str) -> (std::process::Output, PathBuf, f64) {
    let json = tmp(&format!("{name}.jsonl"));
    let svg = tmp(&format!("{name}.svg"));
    let mut args = vec![
        "trace",
        world,
        "--json",
        json.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let t0 = Instant::now();
    let o = cornerbot(&args);
    (o, json, t0.elapsed().as_secs_f64())
}

/// A boundary with `teeth` identical 1 m × 1 m notches along its bottom wall: 4·teeth + 4
/// corners, most of them alike.
fn crenellated_world(teeth: usize) -> PathBuf {
    let mut pts = vec![(0.0, 0.0)];
    for i in 0..teeth {
        let x = (2 * i + 1) as f64;
        pts.extend([(x, 0.0), (x, -1.0), (x + 1.0, -1.0), (x + 1.0, 0.0)]);
    }
    let end = (2 * teeth + 1) as f64;
    pts.extend([(end, 0.0), (end, 3.0), (0.0, 3.0)]);
    let list: Vec<String> = pts
        .iter()
        .map(|(x, y)| format!("({x:.1}, {y:.1})"))
        .collect();
    let path = tmp(&format!("crenellated-{teeth}.ron"));
    std::fs::write(
        &path,
        format!(
            "World(name: \"crenellated-{teeth}\", boundary: [{}])\n",
            list.join(", ")
        ),
    )
    .unwrap();
    path
}

/// Every mapper event of traces across worlds, σ% from 0.001 to 1000 and every variant passes
/// the documented invariants.
#[test]
fn trace_events_keep_their_invariants_at_extreme_sigma_and_every_variant() {
    let mut runs: Vec<(&str, Vec<&str>)> = vec![
        ("w1", vec!["--sigma", "0.001"]),
        ("w1", vec!["--sigma", "100"]),
        ("w7-comb", vec!["--sigma", "1000"]),
        ("w1", vec!["--sigma", "16", "--mapper", "max_frame=2"]),
        (
            "w6-repeated",
            vec![
                "--sigma",
                "12",
                "--mapper",
                "nth_lap.window=1",
                "--mapper",
                "nth_lap.min_count=1",
            ],
        ),
    ];
    for v in [
        "paper",
        "renormalised",
        "n-minus-1",
        "renormalised-n-minus-1",
        "printed-bpa",
        "printed-bpa-n-minus-1",
    ] {
        runs.push(("w2", vec!["--sigma", "10", "--variant", v]));
    }
    for (k, (world, extra)) in runs.iter().enumerate() {
        let (o, json, t) = trace(world, extra, &format!("run{k}"));
        let (_, err) = text(&o);
        assert!(o.status.success(), "{world} {extra:?}: {err}");
        let n = check_trace(&std::fs::read_to_string(json).unwrap());
        eprintln!("{world} {extra:?}: {n} mapper events in {t:.2} s");
        assert!(t < 60.0);
    }
}

#[test]
fn sigma_zero_and_huge_are_refused_by_name() {
    for s in ["0", "-1", "1e6", "NaN", "inf"] {
        // `--sigma=-1`: clap would take a bare `-1` for a flag.
        let flag = format!("--sigma={s}");
        let (o, _, _) = trace("w1", &[&flag], "bad-sigma");
        let (_, err) = text(&o);
        assert!(!o.status.success(), "--sigma {s}");
        assert!(
            err.contains("--sigma") && !err.contains("panicked"),
            "{s}: {err}"
        );
        let o = cornerbot(&["sweep", "w1", &flag, "--runs", "1", "-q"]);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "sweep --sigma {s}");
        assert!(
            err.contains("--sigma") && !err.contains("panicked"),
            "{s}: {err}"
        );
    }
}

/// `--max-laps 4294967295` aborted the process on a 137 GB allocation (signal 6).
#[test]
fn a_huge_lap_limit_is_refused_not_an_abort() {
    let (o, _, _) = trace("w1", &["--sigma", "10", "--max-laps", "4294967295"], "laps");
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("--max-laps 4294967295: at most 1000"), "{err}");
    for cmd in [
        &[
            "sweep",
            "w1",
            "--sigma",
            "10",
            "--runs",
            "1",
            "-q",
            "--max-laps",
            "1001",
        ][..],
        &[
            "sweep",
            "--physics",
            "w1",
            "--runs",
            "1",
            "-q",
            "--max-laps",
            "4294967295",
        ],
        &[
            "compare",
            "w1",
            "--runs",
            "1",
            "-q",
            "--max-laps",
            "4294967295",
        ],
    ] {
        let o = cornerbot(cmd);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{cmd:?}: {err}");
        assert!(err.contains("at most 1000"), "{cmd:?}: {err}");
    }
    // The limit itself runs (w1 at σ% 4 closes within a few laps).
    let (o, json, t) = trace("w1", &["--sigma", "4", "--max-laps", "1000"], "laps-1000");
    assert!(o.status.success(), "{}", text(&o).1);
    check_trace(&std::fs::read_to_string(json).unwrap());
    eprintln!("--max-laps 1000: {t:.2} s");
}

#[test]
fn a_world_of_hundreds_of_alike_corners_traces_and_sweeps_in_seconds() {
    let world = crenellated_world(100);
    let w = world.to_str().unwrap();
    let (o, json, t) = trace(w, &["--sigma", "8", "--max-laps", "2"], "crenellated");
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("404 corners a lap"), "{err}");
    let n = check_trace(&std::fs::read_to_string(json).unwrap());
    eprintln!("404-corner world, 2 laps: {n} mapper events, {t:.2} s");
    assert!(t < 60.0, "{t} s");
    let t0 = Instant::now();
    let o = cornerbot(&["sweep", w, "--sigma", "4,16", "--runs", "2", "-q"]);
    let t = t0.elapsed().as_secs_f64();
    assert!(o.status.success(), "{}", text(&o).1);
    eprintln!("404-corner world, sweep of 4 runs (10 laps): {t:.2} s");
    assert!(t < 60.0, "{t} s");
}
