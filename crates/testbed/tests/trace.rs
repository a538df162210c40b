//! The trace of one run: deterministic, every documented line type present, belief chart drawn.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use testbed::ideal_run::RunLimits;
use testbed::sweep::RStar;
use testbed::trace::{trace_ideal, TraceSpec};
use testbed::{world_files, MapperParams, Outcome, Variant};

fn world(name: &str) -> testbed::sweep::SweepWorld {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper");
    let files = world_files::expand(&[PathBuf::from(name)], &dir).unwrap();
    world_files::load(&files).unwrap().pop().unwrap()
}

fn jsonl(t: &testbed::trace::Trace) -> String {
    let mut buf = Vec::new();
    t.write_jsonl(&mut buf).unwrap();
    String::from_utf8(buf).unwrap()
}

#[test]
fn trace_is_deterministic_and_documented() {
    let w = world("w5");
    let run = |seed| {
        trace_ideal(&TraceSpec {
            world: &w.name,
            circuit: &w.circuit,
            sigma_percent: 8.0,
            turn_scale: 1.0,
            variant: Variant::Paper,
            base_params: MapperParams::default(),
            r_star: RStar::default(),
            seed,
            limits: RunLimits::default(),
        })
        .unwrap()
    };
    let a = run(3);
    let text = jsonl(&a);
    assert_eq!(text, jsonl(&run(3)));
    assert_ne!(text, jsonl(&run(4)));

    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["type"], "header");
    assert_eq!(lines.last().unwrap()["type"], "result");
    let docs = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/trace-format.md"),
    )
    .unwrap();
    // Every line type and mapper event name that occurs is documented.
    for l in &lines {
        let ty = l["type"].as_str().unwrap();
        assert!(
            docs.contains(&format!("`{ty}`")),
            "line type {ty} undocumented"
        );
        if ty == "mapper" {
            let ev = l["event"]["event"].as_str().unwrap();
            assert!(
                docs.contains(&format!("`{ev}`")),
                "mapper event {ev} undocumented"
            );
        }
    }
    for needed in ["step", "mapper"] {
        assert!(
            lines.iter().any(|l| l["type"] == needed),
            "no {needed} line"
        );
    }
    // Steps are numbered 1, 2, … and carry the ground truth.
    let steps: Vec<u64> = lines
        .iter()
        .filter(|l| l["type"] == "step")
        .map(|l| l["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, (1..=steps.len() as u64).collect::<Vec<_>>());

    if a.result.outcome == Outcome::Correct {
        let svg = a.belief_chart("t", 0.99).to_svg();
        assert!(svg.contains("<polyline") || svg.contains("<circle"));
    }
}
