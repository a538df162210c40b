//! Review of sessions 19–20 (lap scoring, own robots, variants, mixed folders): each test
//! failed before its fix.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::physics_run::{run_physics, PhysicsRunParams};
use testbed::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A right triangle (a world of three corners): vertex 0 is square, 1 and 2 are 45°, which the
/// robot follows 0.47 m from their vertices, outside the match tolerance (0.45 m), so it never
/// "passes" them. The lap back to vertex 0 was then hidden: each lap's detection of vertex 0
/// was "the same corner twice" (precision 0, 0 laps, the lap limit never counted).
#[test]
fn a_lap_past_corners_the_path_never_comes_near_is_a_lap() {
    let text = "Scenario(\n    world: Inline(World(name: \"rtri\", boundary: [(0, 0), (5, 0), \
                (0, 5)])),\n    noise: Ideal,\n    seed: 1,\n    start: Auto(setback: 0.5),\n    \
                mapper: (beta: 0.9999999),\n    limits: (max_time_s: 300.0, max_laps: 3),\n)\n";
    let s = Scenario::from_ron_str(text, "rtri.ron", &root().join("scenarios/physics")).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    let summary = format!("{:?} {:?} laps {}", r.end, r.detection, r.laps);
    let at_0: Vec<_> = r
        .corners
        .iter()
        .filter(|c| c.true_corner == Some(0))
        .collect();
    assert!(at_0.len() >= 2, "{summary}: {:?}", r.corners);
    for c in &at_0 {
        // The start leaves vertex 0, so its first detection is a lap on, as is each after it:
        // the two 45° corners passed in between are missed.
        assert!(!c.duplicate, "{summary}: {c:?}");
        assert_eq!(c.missed_before, 2, "{summary}: {c:?}");
    }
    assert_eq!(r.detection.correct as usize, at_0.len(), "{summary}");
    assert!(r.laps >= at_0.len() as f64, "{summary}");
}
