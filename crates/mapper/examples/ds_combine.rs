//! Combines pairs of masses with Dempster's rule and reports the results and the time per
//! combination, as JSON. Used by `tools/pyds-compare/compare.py` to compare against pyds.
//!
//! Input (a file named as the first argument, or stdin):
//! `{"cases": [{"name": "...", "a": {"frame": n, "focal": [[set, mass], ...]}, "b": {...},
//!   "min_time_s": 0.5}]}`
//! Output (stdout): `{"results": [{"name", "frame", "path", "reps", "ns_per_combination",
//!   "conflict", "focal": [[set, mass], ...]}]}`.
//!
//! Each case is timed in-process: one warm-up combination, then 5 batches of repetitions
//! sized so that all batches together take about `min_time_s`; the reported time is the
//! fastest batch's mean, so process start-up, parsing and printing are not counted.

use std::hint::black_box;
use std::io::Read;
use std::time::Instant;

use cornerbot_mapper::dempster::{Mass, Path, Set};
use serde::{Deserialize, Serialize};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Input {
    cases: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    a: Mass,
    b: Mass,
    #[serde(default = "default_min_time")]
    min_time_s: f64,
}

fn default_min_time() -> f64 {
    0.5
}

#[derive(Serialize)]
struct Output {
    results: Vec<CaseResult>,
}

#[derive(Serialize)]
struct CaseResult {
    name: String,
    frame: usize,
    path: Path,
    reps: u64,
    ns_per_combination: f64,
    conflict: Option<f64>,
    error: Option<String>,
    focal: Vec<(Set, f64)>,
}

fn run(case: Case) -> CaseResult {
    let (a, b) = (&case.a, &case.b);
    let path = a.chosen_path(b);
    let first = a.combine(b);
    let start = Instant::now();
    black_box(a.combine(black_box(b)).ok());
    let one = start.elapsed().as_secs_f64().max(1e-9);
    let batch = ((case.min_time_s / 5.0 / one).ceil() as u64).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..batch {
            black_box(black_box(a).combine(black_box(b)).ok());
        }
        best = best.min(t.elapsed().as_secs_f64() / batch as f64);
    }
    let (conflict, error, focal) = match first {
        Ok(c) => (Some(c.conflict), None, c.mass.focal()),
        Err(e) => (None, Some(e.to_string()), Vec::new()),
    };
    CaseResult {
        name: case.name,
        frame: a.frame_size(),
        path,
        reps: batch * 5,
        ns_per_combination: best * 1e9,
        conflict,
        error,
        focal,
    }
}

fn main() {
    let mut text = String::new();
    let source = match std::env::args().nth(1) {
        Some(path) => {
            text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                eprintln!("ds_combine: cannot read {path}: {e}");
                std::process::exit(2)
            });
            path
        }
        None => {
            if let Err(e) = std::io::stdin().read_to_string(&mut text) {
                eprintln!("ds_combine: cannot read stdin: {e}");
                std::process::exit(2)
            }
            "<stdin>".to_owned()
        }
    };
    let input: Input = serde_json::from_str(&text).unwrap_or_else(|e| {
        eprintln!(
            "ds_combine: {source}: line {}, column {}: {e}",
            e.line(),
            e.column()
        );
        std::process::exit(2)
    });
    let results = input.cases.into_iter().map(run).collect();
    let out = serde_json::to_string(&Output { results }).expect("serialises");
    println!("{out}");
}
