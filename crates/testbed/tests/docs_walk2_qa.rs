//! Second docs walk (session 15), library level: a scenario file with behaviour settings that
//! cannot work is refused with the change that helps first, and the message says when the value
//! it blames is a default the file never wrote.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled w1-room physics scenario with `behavior` (a RON struct body): the load's error.
fn refused(behavior: &str) -> String {
    let text = format!(
        "Scenario(\n    world: File(\"../paper/w1-room.ron\"),\n    noise: Paper(sigma_percent: 8.0),\n    \
         seed: 1,\n    limits: (max_time_s: 400.0, max_laps: 2),\n    \
         behavior: ({behavior}),\n    start: Auto(follow_distance: 0.20, setback: 0.25),\n)\n"
    );
    match Scenario::from_ron_str(&text, "room.ron", &root().join("scenarios/physics")) {
        Ok(_) => panic!("behavior: ({behavior}) loaded"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_follow_distance_past_the_diagonals_reach_is_named_before_the_default_interior_distance() {
    // A first-day try: only the follow distance raised. Before, the error blamed the default
    // interior_distance (which the file does not give) and suggested 0.42 m, a value that is
    // then refused in turn for the follow distance itself.
    let err = refused("follow_distance: 0.4");
    assert!(err.starts_with("room.ron:6:5: behavior:"), "{err}");
    assert!(err.contains("`follow_distance` = 0.4 is invalid"), "{err}");
    assert!(err.contains("below 0.368 m or raise lost_reading"), "{err}");
    assert!(!err.contains("try interior_distance"), "{err}");
}

#[test]
fn an_interior_distance_left_at_its_default_is_called_the_default() {
    let err = refused("follow_distance: 0.3");
    assert!(
        err.contains("`interior_distance` = 0.22 is invalid"),
        "{err}"
    );
    assert!(err.contains("try interior_distance 0.32 m"), "{err}");
    assert!(
        err.contains("0.22 m is interior_distance's default: set it with follow_distance"),
        "{err}"
    );
    // A value the file gives is not called a default.
    let err = refused("follow_distance: 0.3, interior_distance: 0.25");
    assert!(
        err.contains("`interior_distance` = 0.25 is invalid"),
        "{err}"
    );
    assert!(!err.contains("default"), "{err}");
}
