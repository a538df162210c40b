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

/// A writer that takes `room` bytes, then fails.
struct Full {
    room: usize,
    taken: Vec<u8>,
}

impl std::io::Write for Full {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.room == 0 {
            return Err(std::io::Error::other("disk full"));
        }
        let n = buf.len().min(self.room);
        self.room -= n;
        self.taken.extend_from_slice(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_streamed_trace_is_the_kept_one_line_for_line_and_a_write_error_is_reported() {
    use testbed::trace::{trace_ideal_to, TraceError};
    let w = world("w7");
    let spec = TraceSpec {
        world: &w.name,
        circuit: &w.circuit,
        sigma_percent: 10.0,
        turn_scale: 1.0,
        variant: Variant::Paper,
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        seed: 5,
        limits: RunLimits::default(),
    };
    let kept = trace_ideal(&spec).unwrap();
    let mut streamed = Vec::new();
    let (result, curves) = trace_ideal_to(&spec, &mut streamed).unwrap();
    assert_eq!(String::from_utf8(streamed).unwrap(), jsonl(&kept));
    assert_eq!(
        serde_json::to_value(&result).unwrap(),
        serde_json::to_value(&kept.result).unwrap()
    );
    assert_eq!(
        curves.chart("t", 0.99).to_svg(),
        kept.belief_chart("t", 0.99).to_svg()
    );
    // A writer that fills up: what fitted is the trace's start, and the error comes back.
    let text = jsonl(&kept);
    let mut full = Full {
        room: text.len() / 2,
        taken: Vec::new(),
    };
    match trace_ideal_to(&spec, &mut full) {
        Err(TraceError::Write(e)) => assert_eq!(e.to_string(), "disk full"),
        other => panic!("expected a write error, got {other:?}"),
    }
    assert!(text.as_bytes().starts_with(&full.taken) && !full.taken.is_empty());
    // Parameters the mapper refuses stop the run before it starts.
    let bad = TraceSpec {
        base_params: MapperParams {
            beta: 2.0,
            ..MapperParams::default()
        },
        ..spec
    };
    assert!(matches!(
        trace_ideal_to(&bad, Vec::new()),
        Err(TraceError::Run(_))
    ));
}

#[test]
fn a_huge_lap_limit_reserves_no_huge_memory() {
    // u32::MAX laps of 36 corners once asked for ~1.2 TB up front; a run that closes early must
    // just run (the corridor loop closes within its second lap at σ% 4).
    let w = world("w5");
    let t = trace_ideal(&TraceSpec {
        world: &w.name,
        circuit: &w.circuit,
        sigma_percent: 4.0,
        turn_scale: 1.0,
        variant: Variant::Paper,
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        seed: 1,
        limits: RunLimits { max_laps: u32::MAX },
    })
    .unwrap();
    assert_eq!(t.result.outcome, Outcome::Correct);
}
