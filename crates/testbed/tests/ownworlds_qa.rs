//! A researcher's own worlds that are not rectilinear rooms: what a blocked automatic start says
//! (which wall, why, what clears it), and which corners are named before a run as outside the
//! angles the behaviours detect (`testbed::world_check`).

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::hal::CornerKind;
use testbed::physics_run::{run_physics, PhysicsRunParams};
use testbed::scenario::Scenario;
use testbed::world::{StartSpec, World};
use testbed::world_check::{out_of_range, scenario_warnings};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scenario of an inline world `boundary` (RON list of points) with `extra` fields.
fn scenario(name: &str, boundary: &str, extra: &str) -> Result<Scenario, String> {
    let text = format!(
        "Scenario(\n    world: Inline(World(name: \"{name}\", boundary: {boundary})),\n    \
         noise: Ideal,\n    seed: 1,\n    limits: (max_time_s: 300.0, max_laps: 2),\n{extra})\n"
    );
    Scenario::from_ron_str(&text, "own.ron", &root().join("scenarios/physics"))
        .map_err(|e| e.to_string())
}

/// An equilateral triangle, 5 m a side: every corner 60°.
const TRIANGLE: &str = "[(0, 0), (5, 0), (2.5, 4.330127)]";

#[test]
fn a_start_in_an_acute_corner_says_why_and_which_setback_clears_it() {
    // Before: only "robot at (0.250, 0.200) overlaps the boundary wall from vertex 2 to
    // vertex 0", which names neither the corner's angle nor the cure.
    let err = scenario("triangle", TRIANGLE, "").unwrap_err();
    assert!(
        err.contains(
            "own.ron:2:5: world: default start pose: robot at (0.250, 0.200) overlaps the \
             boundary wall from vertex 2 to vertex 0; the automatic start is 0.25 m along the \
             wall from vertex 0 to vertex 1 (5.00 m long), 0.2 m from it, and the corner at \
             vertex 0 is 60°: `start: Auto(setback: 0.3)` clears it"
        ),
        "{err}"
    );
    // The suggestion loads, and the robot goes round the triangle detecting every corner.
    let s = scenario("triangle", TRIANGLE, "start: Auto(setback: 0.3),").unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    assert_eq!(r.detection.missed, 0, "{:?}", r.detection);
    assert_eq!(r.detection.spurious, 0, "{:?}", r.detection);
    assert!(r.detection.correct >= 4, "{:?}", r.detection);
    assert_eq!(r.wall_contacts, 0);
}

#[test]
fn a_start_on_a_short_wall_says_which_setback_fits_or_that_none_does() {
    // A step of 0.3 m in the right-hand wall; the circuit starts at its lower corner, whose
    // wall (the step's tread) is 0.3 m long: the default setback (0.25 m) puts the chassis
    // against the riser, a shorter one fits.
    let step = |tread: f64| {
        format!(
            "[(0, 0), (4, 0), (4, 1.5), ({}, 1.5), ({}, 3), (0, 3)]",
            4.0 + tread,
            4.0 + tread
        )
    };
    let err = scenario("step", &step(0.3), "circuit: (corner: 2),\n").unwrap_err();
    assert!(
        err.contains(
            "along the wall from vertex 2 to vertex 3 (0.30 m long), 0.2 m from it, and the \
             corner at vertex 2 is 270°: `start: Auto(setback: 0.15)` clears it"
        ),
        "{err}"
    );
    scenario(
        "step",
        &step(0.3),
        "circuit: (corner: 2),\n    start: Auto(setback: 0.15),\n",
    )
    .unwrap();
    // A tread of 0.15 m is shorter than the chassis (0.2 m): nothing fits. Given as a written
    // `start:`, the error is placed there.
    let err = scenario(
        "step",
        &step(0.15),
        "circuit: (corner: 2),\n    start: Auto(setback: 0.1),\n",
    )
    .unwrap_err();
    assert!(err.starts_with("own.ron:7:5: start: robot at"), "{err}");
    assert!(
        err.contains("(0.15 m long), 0.2 m from it, and the corner at vertex 2 is 270°: no setback along this wall clears it"),
        "{err}"
    );
    assert!(err.contains("another `circuit: (corner: …)`"), "{err}");
}

#[test]
fn corners_outside_the_detected_angles_are_named_with_their_angles() {
    let world = |b: &str| World::from_ron_str(&format!("World(name: \"w\", boundary: {b})"), "w");
    let circuit = |b: &str| world(b).unwrap().circuit(&StartSpec::default()).unwrap();
    // A regular hexagon: six 120° corners, none detected (the robot follows it round).
    let hexagon =
        "[(4.5, 2.5), (3.5, 4.232), (1.5, 4.232), (0.5, 2.5), (1.5, 0.768), (3.5, 0.768)]";
    let out = out_of_range(&circuit(hexagon));
    assert_eq!(out.len(), 6);
    assert!(out.iter().all(|c| c.kind == CornerKind::Interior));
    assert!(
        out.iter().all(|c| (c.angle_deg - 120.0).abs() < 0.1),
        "{out:?}"
    );
    // A 6 m x 3 m room whose bottom wall bends by 5°: only the bend (175°) is out of range;
    // its neighbours (92.5°) are detected.
    let bend = "[(0, 0), (3, -0.131), (6, 0), (6, 3), (0, 3)]";
    let out = out_of_range(&circuit(bend));
    assert_eq!(out.iter().map(|c| c.vertex).collect::<Vec<_>>(), [1]);
    assert!((out[0].angle_deg - 175.0).abs() < 0.1);
    // A room with a 30° corner (and a 60° one, which is detected).
    let acute = "[(0, 0), (6, 0), (0, 3.4641)]";
    let out = out_of_range(&circuit(acute));
    assert_eq!(out.iter().map(|c| c.vertex).collect::<Vec<_>>(), [1]);
    // Right angles and the inside of an L are in range.
    assert!(out_of_range(&circuit(
        "[(0, 0), (6, 0), (6, 2.5), (2.5, 2.5), (2.5, 5), (0, 5)]"
    ))
    .is_empty());

    let s = scenario("hexagon", hexagon, "").unwrap();
    let w = &scenario_warnings(&s)[0];
    assert!(
        w.starts_with(
            "world `hexagon`: 6 corners of the boundary lie outside the angles the robot's \
             behaviours detect (interior 55–95°, exterior 240–330° between the walls on the \
             robot's side): vertex 0 (120°), 1 (120°), 2 (120°), 3 (120°), 4 (120°), 5 (120°); "
        ),
        "{w}"
    );
    assert!(w.contains("crates/world/FORMAT.md"), "{w}");
    let s = scenario("bend", bend, "").unwrap();
    let w = scenario_warnings(&s);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("1 corner of the boundary lies outside"),
        "{w:?}"
    );
}

#[test]
fn no_bundled_scenario_is_warned_of() {
    let mut seen = 0;
    for dir in ["scenarios/physics", "scenarios/studies"] {
        let mut files = Vec::new();
        let mut stack = vec![root().join(dir)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "ron") {
                    files.push(p);
                }
            }
        }
        for f in files {
            // The studies' folders hold world files too; only scenarios are checked.
            let Ok(s) = Scenario::load(&f) else { continue };
            assert_eq!(
                scenario_warnings(&s),
                Vec::<String>::new(),
                "{}",
                f.display()
            );
            seen += 1;
        }
    }
    assert!(seen >= 8, "{seen}");
}

#[test]
fn a_very_obtuse_bend_is_scored_as_missed_and_its_neighbours_are_not() {
    // The documented limit (crates/world/FORMAT.md): a 175° bend is followed round as one wall,
    // so each lap counts it missed; the room's four other corners are all detected.
    let s = scenario("bend", "[(0, 0), (3, -0.131), (6, 0), (6, 3), (0, 3)]", "").unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    assert_eq!(r.detection.spurious, 0, "{:?}", r.detection);
    assert!(r.detection.missed >= 1, "{:?}", r.detection);
    let missed_bend = r
        .corners
        .iter()
        .filter(|c| c.missed_before > 0)
        .all(|c| c.true_corner == Some(2) && c.missed_before == 1);
    assert!(missed_bend, "{:?}", r.corners);
}

#[test]
fn corners_passed_without_any_detection_count_as_missed() {
    // Before: a hexagon run that detected none of its corners scored recall 1.000 with 0
    // missed (misses were counted only between two matched detections), in `run`, the
    // tables and their CSV alike.
    let hexagon =
        "[(4.5, 2.5), (3.5, 4.232), (1.5, 4.232), (0.5, 2.5), (1.5, 0.768), (3.5, 0.768)]";
    let text = format!(
        "Scenario(world: Inline(World(name: \"hexagon\", boundary: {hexagon})), noise: Ideal, \
         limits: (max_time_s: 130.0))"
    );
    let s = Scenario::from_ron_str(&text, "own.ron", &root().join("scenarios/physics")).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    assert_eq!(r.detection.detected, 0, "{:?}", r.detection);
    // About 20 m of travel round a 10.6 m offset path: almost two laps, some 11 corners passed.
    assert!(
        (10..=14).contains(&r.detection.missed),
        "{:?} after {} m",
        r.detection,
        r.distance_m
    );
    assert_eq!(r.detection.recall, 0.0);
}
