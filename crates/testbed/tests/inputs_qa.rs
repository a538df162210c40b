//! Input consistency: an `Auto` start that gives no `follow_distance` starts the robot at the
//! distance its behaviour follows the wall at (it used to be 0.20 m whatever the behaviour); one
//! that gives its own, different, is accepted and its run says so; every bundled scenario starts
//! where it did before. And `paper:0`, which the physics pipeline accepts, is the ideal profile's
//! physics and error model, not a σ̂ of 0.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::physics_run::{error_model, run_physics, DriftDistances, PhysicsRunParams};
use testbed::scenario::{Scenario, ScenarioFile, StartPose, StartRule};
use testbed::sim::physics::{default_start_pose, NoiseProfile};
use testbed::{behaviors, hal, MapperParams};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The w1-room world with `behavior` and `start` lines (each may be empty).
fn room(behavior: &str, start: &str) -> Scenario {
    let text = format!(
        "Scenario(\n    world: File(\"../paper/w1-room.ron\"),\n    noise: Ideal,\n    seed: 1,\n    \
         limits: (max_time_s: 400.0, max_laps: 2),\n    {behavior}\n    {start}\n)\n"
    );
    Scenario::from_ron_str(&text, "room.ron", &root().join("scenarios/physics"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn auto_pose(s: &Scenario, follow_distance: f64, setback: f64) -> hal::Pose2 {
    default_start_pose(&s.world, &s.circuit, follow_distance, setback).unwrap()
}

fn same_pose(a: hal::Pose2, b: hal::Pose2) -> bool {
    (a.x, a.y, a.theta) == (b.x, b.y, b.theta)
}

#[test]
fn an_auto_start_without_a_follow_distance_takes_the_behaviours() {
    // No `start` at all.
    let s = room(
        "behavior: (follow_distance: 0.25, interior_distance: 0.27),",
        "",
    );
    assert_eq!(
        s.start_rule,
        StartPose::Auto {
            follow_distance: 0.25,
            setback: 0.25
        }
    );
    assert!(
        same_pose(s.start, auto_pose(&s, 0.25, 0.25)),
        "{:?}",
        s.start
    );
    // `Auto` with only its setback.
    let s = room(
        "behavior: (follow_distance: 0.25, interior_distance: 0.27),",
        "start: Auto(setback: 0.4),",
    );
    assert!(
        same_pose(s.start, auto_pose(&s, 0.25, 0.4)),
        "{:?}",
        s.start
    );
    // No behaviour section: the behaviour's default, as before.
    let s = room("", "");
    let d = behaviors::BehaviorParams::default().follow_distance;
    assert!(same_pose(s.start, auto_pose(&s, d, 0.25)));
}

#[test]
fn a_start_off_the_followed_line_is_run_and_said_in_the_result() {
    let params = PhysicsRunParams {
        trajectory_hz: 0.0,
        ..PhysicsRunParams::default()
    };
    // Both given and different: accepted (a study of convergence), and the result says so.
    let s = room(
        "behavior: (follow_distance: 0.25, interior_distance: 0.27),",
        "start: Auto(follow_distance: 0.30),",
    );
    assert!(same_pose(s.start, auto_pose(&s, 0.30, 0.25)));
    let r = run_physics(&s, &params).unwrap();
    assert_eq!(r.start_follow_distance, Some(0.30));
    assert_eq!(r.behavior.follow_distance, 0.25);
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["start_follow_distance"], serde_json::json!(0.30));
    // Following the behaviour's (or giving the same): nothing to say.
    for start in ["", "start: Auto(follow_distance: 0.25),"] {
        let s = room(
            "behavior: (follow_distance: 0.25, interior_distance: 0.27),",
            start,
        );
        let r = run_physics(&s, &params).unwrap();
        assert_eq!(r.start_follow_distance, None, "{start}");
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(
            json.get("start_follow_distance"),
            Some(&serde_json::Value::Null),
            "{start}"
        );
    }
}

fn scenario_files(dir: &Path, into: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            scenario_files(&p, into);
        } else if p.extension().is_some_and(|e| e == "ron") {
            into.push(p);
        }
    }
}

#[test]
fn every_bundled_scenario_starts_where_it_did_before() {
    let mut files = Vec::new();
    scenario_files(&root().join("scenarios"), &mut files);
    let mut checked = 0;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        // World files are there too: only scenarios parse as one.
        let Ok(file) = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str::<ScenarioFile<'_>>(&text)
        else {
            continue;
        };
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        // The rule before the start followed the behaviour: the start's own, else 0.20 m.
        let before = match file.start {
            StartRule::Auto {
                follow_distance,
                setback,
            } => auto_pose(&s, follow_distance.unwrap_or(0.20), setback),
            StartRule::Pose { x, y, heading_deg } => {
                hal::Pose2::new(x, y, heading_deg.to_radians())
            }
        };
        assert!(
            same_pose(s.start, before),
            "{}: starts at {:?}, before at {before:?}",
            path.display(),
            s.start
        );
        checked += 1;
    }
    // 8 physics scenarios and two studies of 7.
    assert!(checked >= 22, "only {checked} scenarios in {files:?}");
}

#[test]
fn paper_0_is_the_ideal_profiles_physics_and_error_model() {
    let zero = NoiseProfile::Paper { sigma_percent: 0.0 };
    assert_eq!(zero.params(), NoiseProfile::Ideal.params());
    let drift = DriftDistances::of(&behaviors::BehaviorParams::default(), 2.0);
    let model = error_model(&zero.params(), 0.15, 2.0, drift);
    assert_eq!(
        model,
        error_model(&NoiseProfile::Ideal.params(), 0.15, 2.0, drift)
    );
    // Floored, not zero: the mapper takes it.
    assert!(model.sigma_length > 0.0);
    MapperParams {
        odometry: model,
        ..MapperParams::default()
    }
    .validate()
    .unwrap();
}
