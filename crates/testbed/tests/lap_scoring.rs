//! Scoring a run whose detections are a whole lap apart: the step between two matched
//! detections counts the laps the corners passed in between go round (scored_run.rs module
//! docs), so the same corner met once a lap is a correct detection each time, not a duplicate.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::physics_run::{run_physics, PhysicsRunParams};
use testbed::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A 5 m × 4 m room with one square corner (vertex 0); the other three are chamfered into two
/// 135° bends each, which the behaviours follow round as one wall: one detectable corner a lap.
const CHAMFERED: &str = "[(0, 0), (4, 0), (5, 1), (5, 3), (4, 4), (1, 4), (0, 3)]";

#[test]
fn the_one_detectable_corner_of_a_room_counts_once_a_lap() {
    let text = format!(
        "Scenario(\n    world: Inline(World(name: \"chamfered\", boundary: {CHAMFERED})),\n    \
         noise: Ideal,\n    seed: 1,\n    limits: (max_time_s: 400.0, max_laps: 3),\n)\n"
    );
    let s =
        Scenario::from_ron_str(&text, "chamfered.ron", &root().join("scenarios/physics")).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    let summary = format!("{:?} {:?} laps {}", r.end, r.detection, r.laps);
    // Before: every detection of vertex 0 after the start (which leaves vertex 0) was "the same
    // corner twice": 0 correct, all spurious, precision and recall 0, and no lap counted, so
    // the lap limit never stopped the run.
    assert!(r.corners.len() >= 3, "{summary}");
    for (i, c) in r.corners.iter().enumerate() {
        assert_eq!(c.true_corner, Some(0), "corner {i}: {c:?}");
        assert!(!c.duplicate, "corner {i}: {c:?}");
        // The six bends of the lap before it were passed undetected.
        assert_eq!(c.missed_before, 6, "corner {i}: {c:?}");
    }
    let n = r.corners.len() as u32;
    assert_eq!(r.detection.correct, n, "{summary}");
    assert_eq!(r.detection.spurious, 0, "{summary}");
    assert_eq!(r.detection.precision, 1.0, "{summary}");
    assert!(
        r.detection.missed >= 6 * n && r.detection.missed <= 6 * n + 6,
        "{summary}"
    );
    assert!(
        r.detection.recall > 0.12 && r.detection.recall < 0.15,
        "{summary}"
    );
    // Laps are counted from the detections, so the lap limit (3) ends the run.
    assert!(r.laps >= 3.0 && r.laps == f64::from(n), "{summary}");
}
