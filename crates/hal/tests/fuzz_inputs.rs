//! Input-file QA of robot descriptions: values that parse but would break a run are refused with
//! the field's place (the mutation fuzz of robot files is in
//! `crates/testbed/tests/fuzz_inputs.rs`).

use cornerbot_hal::spec::{RobotSpec, PAPER_RON};

fn with(replace: &str, by: &str) -> Result<RobotSpec, String> {
    assert!(PAPER_RON.contains(replace), "{replace}");
    RobotSpec::from_ron_str(&PAPER_RON.replacen(replace, by, 1), "r.ron").map_err(|e| e.to_string())
}

/// The line of `PAPER_RON` with `needle` (1-based).
fn line_of(needle: &str) -> usize {
    1 + PAPER_RON.lines().position(|l| l.contains(needle)).unwrap()
}

#[test]
fn a_ranger_that_cannot_read_any_distance_is_refused() {
    // With a 1e300 V reference every voltage is ADC count 0, which reads as "too close": the
    // robot turned on the spot and its run was scored as a correct loop closing.
    let e = with("reference_voltage: 5.0", "reference_voltage: 1e300").unwrap_err();
    assert!(
        e.starts_with(&format!("r.ron:{}:", line_of("(name: \"left\""))),
        "{e}"
    );
    assert!(
        e.contains(
            "sensors[0].calibration: sensor `left`: 0 of the ADC's 1024 counts read as a distance"
        ),
        "{e}"
    );
    assert!(e.contains("reference 1e300 V"), "{e}");

    // A fit whose voltages are all far below one ADC step.
    let e = with(
        "heading_deg:   0.0, calibration: Datasheet",
        "heading_deg:   0.0, calibration: Fit(k: 1e-300, d0: 0.0, v0: 1e-300)",
    )
    .unwrap_err();
    assert!(
        e.contains("sensors[2].calibration: sensor `front`: 0 of the ADC's 1024 counts"),
        "{e}"
    );

    // The bundled robot's rangers read hundreds of counts.
    assert!(RobotSpec::from_ron_str(PAPER_RON, "r.ron").is_ok());
}

#[test]
fn a_ranger_heading_beyond_a_turn_is_refused() {
    // 1e300° in radians swamps the robot's heading it is added to.
    let e = with("heading_deg:  45.0", "heading_deg:  1e300").unwrap_err();
    let line = line_of("(name: \"front_left\"");
    assert!(
        e.starts_with(&format!("r.ron:{line}:")),
        "{e} (expected line {line})"
    );
    assert!(
        e.contains("sensors[1].heading_deg: sensor `front_left`: heading_deg must be within ±360 degrees, got 1e300"),
        "{e}"
    );
    assert!(with("heading_deg:  45.0", "heading_deg:  -360.0").is_ok());
}
