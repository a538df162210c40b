//! A researcher's own robot description: rangers listed in another order than the behaviours
//! read them, and calibration tables in another unit than the format's, are refused naming the
//! field, its line and what to write instead.

use cornerbot_hal::spec::{RobotSpec, PAPER_RON};

fn with(pairs: &[(&str, &str)]) -> Result<RobotSpec, String> {
    let mut text = PAPER_RON.to_owned();
    for (replace, by) in pairs {
        assert!(text.contains(replace), "{replace}");
        text = text.replacen(replace, by, 1);
    }
    RobotSpec::from_ron_str(&text, "mine.ron").map_err(|e| e.to_string())
}

/// The line of `PAPER_RON` with `needle` (1-based).
fn line_of(needle: &str) -> usize {
    1 + PAPER_RON.lines().position(|l| l.contains(needle)).unwrap()
}

const LEFT: &str = "x: 0.02, y:  0.06, heading_deg:  90.0";
const RIGHT: &str = "x: 0.02, y: -0.06, heading_deg: -90.0";

#[test]
fn rangers_listed_right_to_left_are_refused() {
    // Before: loaded, and an L-room run drove along the wall with the wrong side's ranger (160
    // wall contacts, turn error 80°), reported as a run like any other.
    let e = with(&[(LEFT, "SWAPPED"), (RIGHT, LEFT), ("SWAPPED", RIGHT)]).unwrap_err();
    let line = line_of("(name: \"left\"");
    assert!(e.starts_with(&format!("mine.ron:{line}:")), "{e}");
    assert!(
        e.contains("sensors[0].heading_deg: sensor `left` is sensor 0, the left side ranger, which must look to the left"),
        "{e}"
    );
    assert!(e.contains("heading_deg is -90"), "{e}");
    assert!(
        e.contains("the order of `sensors` says which ranger is which"),
        "{e}"
    );

    // A front ranger looking backwards, a diagonal on the wrong side.
    let e = with(&[("heading_deg:   0.0", "heading_deg: 180.0")]).unwrap_err();
    assert!(e.contains("sensors[2].heading_deg: sensor `front`"), "{e}");
    let e = with(&[("heading_deg: -45.0", "heading_deg:  45.0")]).unwrap_err();
    assert!(
        e.contains("sensor `front_right` is sensor 3, the front-right diagonal ranger"),
        "{e}"
    );
}

#[test]
fn rangers_turned_within_their_role_still_load() {
    // Every ranger turned 10° (the side ones now 10° forward or back, the front one 10° left),
    // and a diagonal turned straight ahead: each still looks the way its role needs.
    let turned = with(&[
        ("heading_deg:  90.0", "heading_deg: 100.0"),
        ("heading_deg:  45.0", "heading_deg:  55.0"),
        ("heading_deg:   0.0", "heading_deg:  10.0"),
        ("heading_deg: -45.0", "heading_deg: -35.0"),
        ("heading_deg: -90.0", "heading_deg: -80.0"),
    ]);
    assert!(turned.is_ok(), "{turned:?}");
    assert!(with(&[("heading_deg: -45.0", "heading_deg: 0.0")]).is_ok());
    assert!(with(&[("heading_deg:  90.0", "heading_deg: -270.0")]).is_ok());
}

#[test]
fn a_table_in_another_unit_says_which_unit_is_wanted() {
    let datasheet = "calibration: Datasheet),\n        (name: \"front_left\"";
    let table =
        |points: &str| format!("calibration: Table([{points}])),\n        (name: \"front_left\"");
    // Centimetres.
    let e = with(&[(
        datasheet,
        &table("(10.0, 2.45), (30.0, 0.975), (80.0, 0.42)"),
    )])
    .unwrap_err();
    assert!(e.contains("sensors[0].calibration: sensor `left` calibration: table must cover 0.10–0.80 m, covers 10–80 m (distances are in metres: 10 cm is 0.10)"), "{e}");
    // ADC counts (⌊V · 1024 / 5⌋) and millivolts.
    for points in [
        "(0.10, 501.0), (0.30, 199.0), (0.80, 86.0)",
        "(0.10, 2450.0), (0.30, 975.0), (0.80, 420.0)",
    ] {
        let e = with(&[(datasheet, &table(points))]).unwrap_err();
        assert!(
            e.contains("is not below the ADC reference 5 V; a table's voltages are in volts, not millivolts or ADC counts (a count c of the 10-bit ADC is (c + 0.5) · reference / 1024 V)"),
            "{e}"
        );
    }
    // In volts the same table loads; a 10 cm voltage just over the reference gets no unit hint.
    assert!(with(&[(
        datasheet,
        &table("(0.10, 2.45), (0.30, 0.975), (0.80, 0.42)")
    )])
    .is_ok());
    let e = with(&[(
        datasheet,
        &table("(0.10, 5.5), (0.30, 0.975), (0.80, 0.42)"),
    )])
    .unwrap_err();
    assert!(e.contains("not below the ADC reference 5 V"), "{e}");
    assert!(!e.contains("millivolts"), "{e}");
}
