//! Behaviour settings away from the tuned follow distance (0.20 m): settings that cannot work are
//! refused when the scenario loads, naming the setting and what to change, and the scoring
//! matches corners detected farther from their vertex (a fixed 0.45 m tolerance called every
//! interior corner spurious from follow_distance 0.31 m on).

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::physics_run::{run_physics, PhysicsRunParams};
use testbed::scenario::Scenario;
use testbed::{behaviors, hal};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled w1-room physics scenario with `behavior` (a RON struct body) and the start
/// pose's follow distance set to `start`.
fn room(behavior: &str, start: f64) -> Result<Scenario, String> {
    let text = format!(
        "Scenario(\n    world: File(\"../paper/w1-room.ron\"),\n    noise: Paper(sigma_percent: 8.0),\n    \
         seed: 1,\n    limits: (max_time_s: 400.0, max_laps: 2),\n    \
         behavior: ({behavior}),\n    start: Auto(follow_distance: {start}, setback: 0.25),\n)\n"
    );
    Scenario::from_ron_str(&text, "room.ron", &root().join("scenarios/physics"))
        .map_err(|e| e.to_string())
}

#[test]
fn an_interior_distance_within_the_follow_distance_is_refused_with_a_value_that_works() {
    // Before: accepted, and the robot drove 158 m round the room without detecting a corner.
    let err = room("follow_distance: 0.25", 0.25).unwrap_err();
    assert!(err.starts_with("room.ron:6:5: behavior:"), "{err}");
    assert!(err.contains("`interior_distance` = 0.22"), "{err}");
    assert!(
        err.contains("larger than follow_distance (0.25 m)"),
        "{err}"
    );
    assert!(err.contains("try interior_distance 0.27 m"), "{err}");
    // Equal is refused too; the suggestion loads.
    assert!(room("follow_distance: 0.22", 0.22).is_err());
    room("follow_distance: 0.25, interior_distance: 0.27", 0.25).unwrap();
}

#[test]
fn a_follow_distance_at_which_the_diagonal_loses_the_wall_is_refused() {
    // The paper robot's diagonal (0.07, ∓0.05) at 45° reads (d − 0.05)/sin 45° of a parallel
    // wall d away: 0.4525 m at 0.37 m, past lost_reading 0.45 m, so every stretch of wall
    // would count as an exterior corner.
    let err = room("follow_distance: 0.37, interior_distance: 0.39", 0.37).unwrap_err();
    assert!(err.starts_with("room.ron:6:5: behavior:"), "{err}");
    assert!(err.contains("`follow_distance` = 0.37"), "{err}");
    assert!(err.contains("reads 0.453 m"), "{err}");
    assert!(err.contains("below 0.368 m or raise lost_reading"), "{err}");
    // Raising lost_reading is the other way out.
    room(
        "follow_distance: 0.37, interior_distance: 0.39, lost_reading: 0.5",
        0.37,
    )
    .unwrap();
    room("follow_distance: 0.36, interior_distance: 0.38", 0.36).unwrap();
}

#[test]
fn the_follower_itself_takes_such_settings_so_old_logs_still_replay() {
    let spec = hal::RobotSpec::load(root().join("assets/robots/paper.ron")).unwrap();
    let params = behaviors::BehaviorParams {
        follow_distance: 0.30,
        ..Default::default()
    };
    assert!(params.check_for_robot(&spec).is_err());
    assert!(behaviors::WallFollower::new(&spec, params).is_ok());
}

#[test]
fn corners_detected_farther_out_are_still_matched() {
    // At 0.33 m the robot detects an interior corner about hypot(0.33, 0.35) = 0.48 m from its
    // vertex. Before, every one of them was scored spurious (precision 0) against 0.45 m.
    let s = room("follow_distance: 0.33, interior_distance: 0.35", 0.33).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    let d = &r.detection;
    assert!(d.detected >= 4, "{d:?}");
    assert_eq!(d.spurious, 0, "{d:?}");
    assert_eq!(d.missed, 0, "{d:?}");
    assert_eq!(d.correct, d.detected, "{d:?}");
    // The default behaviour keeps the default tolerance exactly.
    let b = behaviors::BehaviorParams::default();
    assert_eq!(testbed::scored_run::match_tolerance(0.45, &b), 0.45);
    assert!((b.detection_reach() - 0.2f64.hypot(0.22)).abs() < 1e-15);
}
