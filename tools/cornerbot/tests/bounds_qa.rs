//! Resource bounds of long runs: the picture of a long run stays small while `result.json`
//! (and `--json`) keep every trajectory sample.

mod common;

use std::path::PathBuf;

use common::{cornerbot, root, text};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("bounds_qa", name)
}

/// The points of every `<polyline …>` in `svg`.
fn polylines(svg: &str) -> Vec<usize> {
    svg.match_indices("<polyline points=\"")
        .map(|(i, m)| {
            let rest = &svg[i + m.len()..];
            rest[..rest.find('"').unwrap()].split_whitespace().count()
        })
        .collect()
}

#[test]
fn a_long_run_draws_a_bounded_map_and_keeps_every_sample() {
    // 40 simulated minutes of w1 with a mapper that never makes a hypothesis (α tiny), so the run
    // goes to its time limit: 24,001 trajectory samples at 10 Hz.
    let root = root().canonicalize().unwrap();
    let scenario = tmp("long-w1.ron");
    std::fs::write(
        &scenario,
        format!(
            "Scenario(world: File({:?}), robot: {:?}, noise: Paper(sigma_percent: 8.0), seed: 1, \
             limits: (max_time_s: 2400.0), mapper: (alpha: 1e-9))",
            root.join("scenarios/paper/w1-room.ron"),
            root.join("assets/robots/paper.ron"),
        ),
    )
    .unwrap();
    let out = tmp("long-w1");
    let _ = std::fs::remove_dir_all(&out);
    let o = cornerbot(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-log",
        "--json",
        "-q",
    ]);
    let (stdout, stderr) = text(&o);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("ended by TimeLimit"), "{stderr}");

    let json = std::fs::read_to_string(out.join("result.json")).unwrap();
    assert_eq!(stdout, json, "--json prints what result.json holds");
    let result: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(result["trajectory"].as_array().unwrap().len(), 24_001);

    let svg = std::fs::read_to_string(out.join("map.svg")).unwrap();
    let lines = polylines(&svg);
    // True and odometry trajectories and the map's chain.
    assert_eq!(lines.len(), 3, "{lines:?}");
    for n in &lines[..2] {
        assert!((2..=5000).contains(n), "a trajectory drawn with {n} points");
    }
    // Unsimplified, the two trajectories alone were ~0.6 MB here (8.8 MB for 10 hours).
    assert!(svg.len() < 200_000, "map.svg is {} bytes", svg.len());
}
