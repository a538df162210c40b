//! `Scenario::with_mapper_overrides` (the `--mapper` options of `run`, `compare` and
//! `sweep --physics`): the scenario it gives equals the one whose file gives those settings, and
//! the run is the same; the derived error model cannot be overridden where the file gives none.

use std::path::Path;

use cornerbot_testbed::physics_run::{run_physics, PhysicsRunParams};
use cornerbot_testbed::scenario::Scenario;

/// The small room as an inline scenario, with `mapper` (a RON section, or none).
fn room(mapper: Option<&str>) -> Scenario {
    let mapper = mapper.map_or(String::new(), |m| format!("    mapper: {m},\n"));
    let text = format!(
        "Scenario(\n    name: \"room\",\n    world: Inline(World(\n        name: \"room\",\n        \
         boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)],\n    )),\n    \
         noise: Paper(sigma_percent: 8.0),\n    seed: 3,\n    \
         limits: (max_time_s: 400.0, max_laps: 3),\n{mapper})"
    );
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    Scenario::from_ron_str(&text, "room.ron", dir).unwrap()
}

fn overrides(given: &[&str]) -> Vec<String> {
    given.iter().map(|s| (*s).to_owned()).collect()
}

#[test]
fn overrides_equal_the_same_settings_in_the_file() {
    let cases: [(&[&str], &str); 3] = [
        (&["beta=0.999"], "(beta: 0.999)"),
        (&["r*=0.4", "max_frame=8"], "(r_star: 0.4, max_frame: 8)"),
        (
            &["nth_lap.window=2", "nth_lap.min_count=2", "alpha=0.95"],
            "(nth_lap: (window: 2, min_count: 2), alpha: 0.95)",
        ),
    ];
    for (given, section) in cases {
        let flags = room(None).with_mapper_overrides(&overrides(given)).unwrap();
        let file = room(Some(section));
        assert_eq!(flags.mapper, file.mapper, "{given:?}");
        assert_eq!(flags.mapper_fields, file.mapper_fields, "{given:?}");
        let params = PhysicsRunParams {
            trajectory_hz: 0.0,
            ..PhysicsRunParams::default()
        };
        let a = run_physics(&flags, &params).unwrap();
        let b = run_physics(&file, &params).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "{given:?}"
        );
    }
    // r* given is fixed, not derived from the world.
    let fixed = room(None)
        .with_mapper_overrides(&overrides(&["r_star=0.4"]))
        .unwrap();
    assert!(fixed.mapper_sets("r_star"));
    let run = run_physics(&fixed, &PhysicsRunParams::default()).unwrap();
    assert_eq!(run.r_star, Some(0.4));
}

#[test]
fn overrides_apply_over_the_files_section() {
    // The file's fields stay unless overridden; a variant names the three fields it sets.
    let s = room(Some("(beta: 0.999, max_frame: 8)"))
        .with_mapper_overrides(&overrides(&["variant=printed-bpa", "beta=0.9"]))
        .unwrap();
    let m = s.mapper.unwrap();
    assert_eq!((m.beta, m.max_frame), (0.9, 8));
    assert_eq!(
        s.mapper_fields,
        ["beta", "bpa", "dof", "eta", "max_frame"].map(String::from)
    );
    // None: the scenario as it was (no section made up).
    let plain = room(None).with_mapper_overrides(&[]).unwrap();
    assert!(plain.mapper.is_none() && plain.mapper_fields.is_empty());
}

#[test]
fn the_derived_error_model_is_not_overridden_unless_the_file_gives_one() {
    let e = room(None)
        .with_mapper_overrides(&overrides(&["odometry.sigma_length=0.1"]))
        .unwrap_err();
    assert_eq!(e.given, "odometry.sigma_length=0.1");
    assert!(e.reason.contains("noise profile"), "{e}");
    // Through its alias too.
    assert!(room(Some("(beta: 0.95)"))
        .with_mapper_overrides(&overrides(&["sigma_turn=0.1"]))
        .is_err());
    // Where the file gives the model, its fields can be changed.
    let s = room(Some("(odometry: (sigma_length: 0.05, sigma_turn: 0.05))"))
        .with_mapper_overrides(&overrides(&["sigma_length=0.1"]))
        .unwrap();
    let m = s.mapper.unwrap();
    assert_eq!(
        (m.odometry.sigma_length, m.odometry.sigma_turn),
        (0.1, 0.05)
    );
    // A bad value is the override parser's error, quoting what was given.
    let e = room(None)
        .with_mapper_overrides(&overrides(&["beta=1.5"]))
        .unwrap_err();
    assert!(e.to_string().contains("--mapper beta=1.5"), "{e}");
}
