//! Review of sessions 19–20: a robot description's ranger headings (each test failed before
//! its fix).

use cornerbot_hal::spec::{RobotSpec, PAPER_RON};

fn with(replace: &str, by: &str) -> Result<RobotSpec, String> {
    assert!(PAPER_RON.contains(replace), "{replace}");
    RobotSpec::from_ron_str(&PAPER_RON.replacen(replace, by, 1), "mine.ron")
        .map_err(|e| e.to_string())
}

const FRONT_LEFT: &str = "heading_deg:  45.0";
const FRONT_RIGHT: &str = "heading_deg: -45.0";

#[test]
fn a_diagonal_straight_ahead_loads_however_its_turn_is_written() {
    // Before: 0° loaded but 360° (the same direction) was refused as not looking "forward and
    // to the left (heading 0°–90°)", since sin(360°) is -2e-16; so too -360° on the right.
    for h in ["0.0", "360.0", "-360.0"] {
        with(FRONT_LEFT, &format!("heading_deg: {h}")).unwrap_or_else(|e| panic!("{h}: {e}"));
        with(FRONT_RIGHT, &format!("heading_deg: {h}")).unwrap_or_else(|e| panic!("{h}: {e}"));
    }
}

#[test]
fn a_diagonal_looking_sideways_is_refused_by_a_range_that_excludes_it() {
    // Before: 90° was refused with "(heading 0°–90°)", a range that names it.
    let e = with(FRONT_LEFT, "heading_deg: 90.0").unwrap_err();
    assert!(e.contains("sensors[1].heading_deg"), "{e}");
    assert!(e.contains("not including, 90°"), "{e}");
    let e = with(FRONT_RIGHT, "heading_deg: -90.0").unwrap_err();
    assert!(e.contains("sensors[3].heading_deg"), "{e}");
    assert!(e.contains("not including, −90°"), "{e}");
}
