//! Scenario files: every bundled scenario loads (and runs a few frames); every malformed scenario
//! of the corpus `tests/data/bad_*.ron` fails with the error its first line expects
//! (`// expect: fragment | fragment …`, each fragment must appear in the message: file name,
//! line:column where applicable, reason).

use cornerbot_testbed::behaviors::BehaviorParams;
use cornerbot_testbed::physics_run::scenario_behavior;
use cornerbot_testbed::scenario::{Scenario, ScenarioError, StartPose};
use hal::Robot;
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn ron_files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "ron")
                && p.file_name().unwrap().to_string_lossy().starts_with(prefix)
        })
        .collect();
    files.sort();
    files
}

#[test]
fn every_bundled_scenario_loads_and_runs() {
    let files = ron_files(&workspace().join("scenarios/physics"), "");
    assert!(files.len() >= 8, "{files:?}");
    for path in &files {
        let s = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.world_path.is_some());
        assert!(
            s.robot_path.ends_with("assets/robots/paper.ron"),
            "{}",
            s.robot_path.display()
        );
        // The idealised sweep's lap limit.
        assert_eq!(s.limits.max_laps, Some(10));
        let mut robot = s
            .physics_robot()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for _ in 0..10 {
            robot.next_frame().unwrap();
        }
        // The default start follows the wall at 20 cm: the right-hand side ranger sees it.
        if let StartPose::Auto { .. } = s.start_rule {
            let f = robot.next_frame().unwrap();
            let d = s.robot.reading(4, f.ranges[4]).distance();
            assert!(
                d.is_some_and(|d| (d - 0.14).abs() < 0.02),
                "{}: right ranger reads {d:?}",
                path.display()
            );
        }
    }
    // One scenario per paper world, plus the flagship corridor.
    let paper = ron_files(&workspace().join("scenarios/paper"), "w");
    for world in &paper {
        let name = world.file_name().unwrap();
        assert!(
            files.iter().any(|f| f.file_name() == Some(name)),
            "no scenario for {name:?}"
        );
    }
    let corridor = Scenario::load(workspace().join("scenarios/physics/corridor.ron")).unwrap();
    assert_eq!(corridor.world.name, "w5-corridor-loop");
    assert_eq!(corridor.noise.name(), "hard-floor");
}

#[test]
fn malformed_scenarios_fail_with_their_expected_error() {
    let dir = workspace().join("crates/testbed/tests/data");
    let files = ron_files(&dir, "bad_");
    assert!(files.len() >= 15, "{files:?}");
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("// expect: "))
            .unwrap_or_else(|| panic!("{}: first line must be `// expect: …`", path.display()));
        let err = match Scenario::load(path) {
            Ok(_) => panic!("{} loaded, expected: {expect}", path.display()),
            Err(e) => e,
        };
        let msg = err.to_string();
        println!("{msg}");
        for fragment in expect.split('|').map(str::trim) {
            if !msg.contains(fragment) {
                failures.push(format!(
                    "{}:\n  error:    {msg}\n  expected: {fragment}",
                    path.display()
                ));
            }
        }
        // The message starts with the scenario file's name.
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        match err {
            ScenarioError::Invalid(e) => assert!(!e.reason.is_empty()),
            ScenarioError::World { .. } | ScenarioError::Robot { .. } => {}
            _ => panic!("unexpected error kind"),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_scenario_can_set_the_behaviours() {
    let dir = workspace().join("scenarios/physics");
    let text = std::fs::read_to_string(dir.join("w1-room.ron")).unwrap();
    let plain = Scenario::from_ron_str(&text, "w1-room.ron", &dir).unwrap();
    assert_eq!(plain.behavior, None);
    let text = text.replacen(
        "noise:",
        "behavior: (drift_correction: false, side: Left),\n    noise:",
        1,
    );
    let s = Scenario::from_ron_str(&text, "w1-room.ron", &dir).unwrap();
    let b = s.behavior.unwrap();
    assert!(!b.drift_correction);
    // The run uses the scenario's settings, with the circuit's side whatever the file says.
    let used = scenario_behavior(&s, &BehaviorParams::default());
    assert!(!used.drift_correction);
    assert_eq!(
        scenario_behavior(&plain, &BehaviorParams::default()).side,
        used.side
    );
}

#[test]
fn the_arc_split_study_is_the_physics_suite_with_arc_split() {
    let study = ron_files(&workspace().join("scenarios/studies/arc-split"), "w");
    let suite = ron_files(&workspace().join("scenarios/physics"), "w");
    assert_eq!(study.len(), suite.len());
    for (a, b) in study.iter().zip(&suite) {
        assert_eq!(a.file_name(), b.file_name());
        let (a, b) = (Scenario::load(a).unwrap(), Scenario::load(b).unwrap());
        assert!(a.behavior.is_some_and(|p| p.arc_split), "{}", a.name);
        assert_eq!(b.behavior, None);
        // Same world, robot, noise, seed, limits and start: only the behaviour differs.
        assert_eq!(
            (&a.name, &a.world.name, a.seed, a.noise, a.limits.max_laps),
            (&b.name, &b.world.name, b.seed, b.noise, b.limits.max_laps)
        );
        assert_eq!(a.robot_path, b.robot_path);
    }
}

#[test]
fn the_printed_n_minus_1_study_is_the_physics_suite_with_that_mapper() {
    let study = ron_files(
        &workspace().join("scenarios/studies/printed-n-minus-1"),
        "w",
    );
    let suite = ron_files(&workspace().join("scenarios/physics"), "w");
    assert_eq!(study.len(), suite.len());
    for (a, b) in study.iter().zip(&suite) {
        assert_eq!(a.file_name(), b.file_name());
        let (a, b) = (Scenario::load(a).unwrap(), Scenario::load(b).unwrap());
        // The mapper section sets exactly the variant's two readings (RON spellings).
        let set = a.mapper_sets("bpa") && a.mapper_sets("dof");
        assert!(set, "{}", a.name);
        let p = a.mapper.clone().unwrap();
        assert_eq!(
            p.bpa,
            cornerbot_testbed::mapper::BpaReading::Printed,
            "{}",
            a.name
        );
        assert_eq!(
            p.dof,
            cornerbot_testbed::mapper::ChiSquareDof::NMinusOne,
            "{}",
            a.name
        );
        assert!(b.mapper.is_none());
        // Same world, robot, noise, seed, limits and start: only the mapper differs.
        assert_eq!(
            (&a.name, &a.world.name, a.seed, a.noise, a.limits.max_laps),
            (&b.name, &b.world.name, b.seed, b.noise, b.limits.max_laps)
        );
        assert_eq!(a.robot_path, b.robot_path);
        assert_eq!(a.behavior, b.behavior);
    }
}

#[test]
fn seed_and_noise_can_be_swept() {
    let s = Scenario::load(workspace().join("scenarios/physics/w1-room.ron")).unwrap();
    let a = s.clone().with_seed(5);
    let b = s.clone().with_noise(sim::physics::NoiseProfile::Carpet);
    assert_eq!(a.physics_config().seed, 5);
    assert_eq!(
        b.physics_config().noise,
        sim::physics::NoiseProfile::Carpet.params()
    );
    assert_eq!(s.physics_config().noise.distance_sigma_percent, 8.0);
}
