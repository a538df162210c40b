//! A researcher's own robot through a scenario: the behaviours' defaults are absolute distances
//! tuned on the paper's 20 cm robot, so a scenario whose robot they do not suit (side rangers
//! that read the wall inside their fold-back, a chassis that strikes the wall turning in place)
//! is told so before its runs, with the follow distance that clears it
//! (`testbed::world_check::robot_warnings`); the paper robot and a 12 cm robot hear nothing.

#[path = "common/own_robots.rs"]
mod own_robots;

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::behaviors::{BehaviorParams, Side};
use testbed::hal::spec::PAPER_RON;
use testbed::hal::RobotSpec;
use testbed::scenario::Scenario;
use testbed::world_check::{robot_warnings, scenario_warnings};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A folder of robot files for one test, removed when it ends (also when it fails).
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("ownrobot-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The paper robot with each `(from, to)` replaced.
fn robot_text(pairs: &[(&str, &str)]) -> String {
    own_robots::edited(PAPER_RON, pairs)
}

/// A 30 cm robot: 30 × 27 cm chassis, rangers at its edges (side ones 13 cm out).
fn big30() -> String {
    let mut pairs = vec![("name: \"paper\"", "name: \"big30\"")];
    pairs.extend_from_slice(own_robots::BIG30);
    robot_text(&pairs)
}

/// The L-room with the robot file `robot` and the `behavior` section `behavior` (may be empty).
fn scenario(robot: &Path, behavior: &str) -> Scenario {
    let text = format!(
        "Scenario(\n    world: File(\"../paper/w2-l-room.ron\"),\n    robot: {:?},\n    \
         noise: HardFloor,\n    seed: 1,\n{behavior})\n",
        robot.to_str().unwrap()
    );
    Scenario::from_ron_str(&text, "mine.ron", &root().join("scenarios/physics")).unwrap()
}

#[test]
fn a_30_cm_robot_is_told_the_follow_distance_it_needs_before_its_runs() {
    // Before: loaded silently; its L-room run (hard floor, seed 1) had 28 wall contacts, turn
    // errors of 8° RMS and a false alarm. At follow_distance 0.23 m: no contact, closed.
    let dir = Scratch::new("big30");
    let file = dir.0.join("big30.ron");
    std::fs::write(&file, big30()).unwrap();
    let s = scenario(&file, "");
    let w = robot_warnings(&s);
    assert_eq!(w.len(), 2, "{w:#?}");
    let shown = file.display().to_string();
    assert!(w[0].starts_with(&format!("robot `big30` ({shown}): follow_distance 0.2 m: the right side ranger reads the followed wall at 0.070 m, inside the GP2D12's 10 cm fold-back")), "{}", w[0]);
    assert!(
        w[0].contains("`behavior: (follow_distance: 0.23, interior_distance: 0.25)` or more"),
        "{}",
        w[0]
    );
    assert!(
        w[1].contains(
            "the 0.3 × 0.27 m chassis turning in place sweeps a circle of radius 0.202 m"
        ),
        "{}",
        w[1]
    );
    assert!(w[1].contains("follow_distance: 0.21,"), "{}", w[1]);
    // They come with the scenario's other warnings, which the commands print before any run.
    assert_eq!(scenario_warnings(&s), w);
    // The suggestion clears both.
    let s = scenario(
        &file,
        "    behavior: (follow_distance: 0.23, interior_distance: 0.25),\n",
    );
    assert_eq!(robot_warnings(&s), Vec::<String>::new());
}

#[test]
fn the_warning_follows_the_circuits_side_and_the_robots_geometry() {
    let spec = RobotSpec::from_ron_str(&big30(), "big30.ron").unwrap();
    let left = BehaviorParams {
        side: Side::Left,
        ..BehaviorParams::default()
    };
    assert!(left.robot_warnings(&spec)[0].contains("the left side ranger reads"));
    // A side ranger turned 30° forward reads a parallel wall farther: (0.20 − 0.13) / cos 30°
    // is still inside 10 cm; from 0.2166 m it is not.
    let mut turned = spec.clone();
    turned.sensors[4].heading_deg = -60.0;
    let at = |fd: f64| BehaviorParams {
        follow_distance: fd,
        interior_distance: fd + 0.02,
        ..BehaviorParams::default()
    };
    assert!(at(0.215).robot_warnings(&turned)[0].contains("reads the followed wall at 0.098 m"));
    assert!(at(0.217).robot_warnings(&turned).is_empty());
    // The paper robot and a 12 cm robot: nothing to say at the defaults.
    assert!(BehaviorParams::default()
        .robot_warnings(&RobotSpec::paper())
        .is_empty());
    let small = robot_text(&[
        ("length: 0.20, width: 0.18", "length: 0.12, width: 0.11"),
        ("radius: 0.02, base: 0.15", "radius: 0.015, base: 0.09"),
        ("x: 0.02, y:  0.06", "x: 0.01, y:  0.05"),
        ("x: 0.07, y:  0.05", "x: 0.05, y:  0.04"),
        ("x: 0.09, y:  0.00", "x: 0.06, y:  0.00"),
        ("x: 0.07, y: -0.05", "x: 0.05, y: -0.04"),
        ("x: 0.02, y: -0.06", "x: 0.01, y: -0.05"),
    ]);
    let small = RobotSpec::from_ron_str(&small, "small12.ron").unwrap();
    assert!(BehaviorParams::default().robot_warnings(&small).is_empty());
    // A 40 × 36 cm chassis with the paper's ranger layout: only the turning circle (0.269 m).
    let mut huge = RobotSpec::paper();
    huge.chassis.length = 0.40;
    huge.chassis.width = 0.36;
    let w = BehaviorParams::default().robot_warnings(&huge);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("radius 0.269 m") && w[0].contains("follow_distance: 0.27,"),
        "{w:?}"
    );
}

#[test]
fn a_robot_wider_than_twice_the_follow_distance_is_told_to_follow_farther() {
    // Before: "no setback along this wall clears it (the wall is too short or the corner too
    // sharp for the chassis at that distance)", which blames the world's 6 m wall and 90° corner.
    let dir = Scratch::new("wide");
    let file = dir.0.join("wide.ron");
    let wide = robot_text(&[
        ("name: \"paper\"", "name: \"wide\""),
        ("length: 0.20, width: 0.18", "length: 0.46, width: 0.44"),
    ]);
    std::fs::write(&file, wide).unwrap();
    let text = |behavior: &str| {
        format!(
            "Scenario(\n    world: File(\"../paper/w2-l-room.ron\"),\n    robot: {:?},\n    \
             noise: HardFloor,\n{behavior})\n",
            file.to_str().unwrap()
        )
    };
    let base = root().join("scenarios/physics");
    let err = Scenario::from_ron_str(&text(""), "mine.ron", &base)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("mine.ron:2:5: world: default start pose: robot at"),
        "{err}"
    );
    assert!(
        err.contains("the robot `wide` is 0.44 m wide, so 0.2 m from the wall (axle to wall) its side is past the wall wherever it starts: follow farther, e.g. `behavior: (follow_distance: 0.23, interior_distance: 0.25)`"),
        "{err}"
    );
    assert!(!err.contains("corner too sharp"), "{err}");
    // The suggestion starts (the chassis still sweeps 0.318 m turning: that is a warning).
    let s = Scenario::from_ron_str(
        &text("    behavior: (follow_distance: 0.23, interior_distance: 0.25),\n"),
        "mine.ron",
        &base,
    )
    .unwrap();
    assert!(
        robot_warnings(&s)[0].contains("radius 0.318 m"),
        "{:?}",
        robot_warnings(&s)
    );
}

#[test]
fn diagonals_turned_towards_the_front_are_told_the_interior_distance_they_need() {
    // Before: no word; with the diagonals at ±35° the robot drove round the w1 room for 400 s
    // (hard floor, seed 1) and detected no corner, each followed round as one wall. With the
    // suggested interior_distance 0.29 m it detects all 7 and closes the loop.
    let mut spec = RobotSpec::paper();
    spec.sensors[1].heading_deg = 35.0;
    spec.sensors[3].heading_deg = -35.0;
    let w = BehaviorParams::default().robot_warnings(&spec);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("interior_distance 0.22 m: the front-right diagonal ranger meets the followed wall 0.284 m ahead of the axle"),
        "{w:?}"
    );
    assert!(
        w[0].contains("`behavior: (interior_distance: 0.29)` or more"),
        "{w:?}"
    );
    let suggested = BehaviorParams {
        interior_distance: 0.29,
        ..BehaviorParams::default()
    };
    assert!(suggested.robot_warnings(&spec).is_empty());
    // ±40° (0.249 m ahead, a few missed corners) is warned about; ±45° (0.22 m) and ±50° not.
    for (deg, warned) in [(40.0, true), (45.0, false), (50.0, false)] {
        spec.sensors[3].heading_deg = -deg;
        assert_eq!(
            !BehaviorParams::default().robot_warnings(&spec).is_empty(),
            warned,
            "{deg}"
        );
    }
}
