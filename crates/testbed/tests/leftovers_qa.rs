//! What a physics sweep's and a comparison's outputs say about their runs: the CSV names the
//! mapper settings they were given (a `mapper_settings` column, none at the defaults, where the
//! CSV is as before), and the JSON header a start off the behaviour's follow distance (each
//! run's `start_follow_distance` of `result.json`).

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::compare::{CompareConfig, CompareResult};
use testbed::physics_run::{run_physics, DetectionScore, EdgeErrors, EndReason, PhysicsRunParams};
use testbed::physics_sweep::{
    NoiseProfile, PhysicsRunSummary, PhysicsSweepConfig, PhysicsSweepResult, CSV_HEADER,
};
use testbed::scenario::Scenario;
use testbed::Outcome;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The w1 room as a physics scenario named `name`, with `extra` (RON fields) and `start`.
fn room(name: &str, extra: &str, start: &str) -> Scenario {
    let text = format!(
        "Scenario(\n    name: \"{name}\",\n    world: File(\"../paper/w1-room.ron\"),\n    \
         noise: Paper(sigma_percent: 8.0),\n    seed: 1,\n    \
         limits: (max_time_s: 400.0, max_laps: 2),\n    start: {start},\n{extra})\n"
    );
    Scenario::from_ron_str(&text, "room.ron", &root().join("scenarios/physics"))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn auto_start() -> &'static str {
    "Auto(setback: 0.25)"
}

fn sweep(scenarios: Vec<Scenario>) -> PhysicsSweepConfig {
    PhysicsSweepConfig {
        scenarios,
        noises: vec![NoiseProfile::Ideal.into(), NoiseProfile::Carpet.into()],
        runs: 1,
        seed: 1,
        params: PhysicsRunParams::default(),
        logs: None,
        variants: Vec::new(),
    }
}

/// A made-up run: the CSV's layout does not depend on what the runs did.
fn summary() -> PhysicsRunSummary {
    PhysicsRunSummary {
        seed: 0,
        outcome: Outcome::Correct,
        end: EndReason::Closed,
        detection: DetectionScore {
            detected: 4,
            correct: 4,
            spurious: 0,
            missed: 0,
            precision: 1.0,
            recall: 1.0,
        },
        edges: EdgeErrors {
            edges: 4,
            mean_relative: 0.01,
            rms_relative: 0.02,
            max_abs_m: 0.05,
            turns: 4,
            turn_rms_deg: 1.0,
        },
        final_drift_m: Some(0.1),
        wall_contacts: 0,
        contact_time_s: 0.0,
        time_s: 60.0,
        distance_m: 12.0,
        laps: 1.2,
        accepted_time_s: Some(50.0),
        accepted_distance_m: Some(10.0),
    }
}

/// The table of `config` assembled from made-up runs, one per job.
fn table(config: &PhysicsSweepConfig) -> PhysicsSweepResult {
    let runs = vec![summary(); config.total_runs() as usize];
    PhysicsSweepResult::assemble(config.header(), &runs)
}

/// The CSV's lines, each split at its commas (no field here is quoted).
fn lines(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

#[test]
fn a_default_sweeps_csv_has_no_settings_column_and_is_as_before() {
    let config = sweep(vec![
        room("a", "", auto_start()),
        room("b", "", auto_start()),
    ]);
    let csv = testbed::physics_sweep::csv(&table(&config));
    let rows = lines(&csv);
    assert_eq!(csv.lines().next().unwrap(), CSV_HEADER);
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r.len() == 28), "{csv}");
}

#[test]
fn a_sweeps_csv_names_each_rows_mapper_settings() {
    let plain = room("plain", "", auto_start());
    let strict = room("strict", "    mapper: (beta: 0.999),\n", auto_start());
    let config = sweep(vec![plain, strict]);
    let csv = testbed::physics_sweep::csv(&table(&config));
    let rows = lines(&csv);
    assert_eq!(rows[0].last().unwrap(), "mapper_settings", "{csv}");
    assert_eq!(rows[0].len(), 29);
    for row in &rows[1..] {
        assert_eq!(row.len(), 29, "{csv}");
        let want = if row[0] == "strict" {
            "beta = 0.999"
        } else {
            ""
        };
        assert_eq!(row.last().unwrap(), want, "{csv}");
    }

    // Command-line settings over the sections: two β of one study tell their files apart.
    let study = |beta: &str| {
        let scenarios = vec![room("plain", "", auto_start())
            .with_mapper_overrides(&[format!("beta={beta}"), "max_frame=12".into()])
            .unwrap()];
        testbed::physics_sweep::csv(&table(&sweep(scenarios)))
    };
    let (a, b) = (study("0.999"), study("0.9999"));
    assert_ne!(a, b);
    assert!(
        lines(&a)[1..]
            .iter()
            .all(|r| r.last().unwrap() == "beta = 0.999; max_frame = 12"),
        "{a}"
    );
}

#[test]
fn a_comparisons_csv_names_its_mapper_settings_and_none_at_the_defaults() {
    let compare = |scenario: Scenario| {
        let config = CompareConfig {
            scenario,
            noises: vec![NoiseProfile::Ideal.into(), NoiseProfile::HardFloor.into()],
            runs: 1,
            seed: 1,
            params: PhysicsRunParams::default(),
            logs: None,
            variants: Vec::new(),
        };
        let result = CompareResult::from_sweep(table(&config.as_sweep()));
        testbed::compare::csv(&result)
    };
    let plain = compare(room("w1", "", auto_start()));
    assert_eq!(plain.lines().next().unwrap(), CSV_HEADER);
    let strict = compare(
        room("w1", "", auto_start())
            .with_mapper_overrides(&["variant=renormalised".into()])
            .unwrap(),
    );
    let rows = lines(&strict);
    assert_eq!(rows[0].last().unwrap(), "mapper_settings");
    assert_eq!(rows.len(), 3);
    for row in &rows[1..] {
        assert_eq!(
            row.last().unwrap(),
            "bpa = mass-conserving; dof = n; eta = renormalised",
            "{strict}"
        );
    }
}

#[test]
fn the_sweep_header_gives_a_start_off_the_behaviours_follow_distance_as_the_run_does() {
    let off = room("off", "", "Auto(follow_distance: 0.25, setback: 0.25)");
    let on = room("on", "", "Auto(follow_distance: 0.2, setback: 0.25)");
    let auto = room("auto", "", auto_start());
    let moved = room(
        "moved",
        "    behavior: (follow_distance: 0.24, interior_distance: 0.26),\n",
        auto_start(),
    );
    let config = sweep(vec![off.clone(), on, auto, moved]);
    let header = config.header();
    let starts: Vec<Option<f64>> = header
        .scenarios
        .iter()
        .map(|s| s.start_follow_distance)
        .collect();
    assert_eq!(starts, [Some(0.25), None, None, None]);
    // What the run itself reports.
    let params = PhysicsRunParams {
        max_laps: Some(1),
        ..PhysicsRunParams::default()
    };
    let run = run_physics(&off, &params).unwrap();
    assert_eq!(run.start_follow_distance, Some(0.25));
    // In the JSON, only where it differs (the default header is as before).
    let json = serde_json::to_value(&header).unwrap();
    assert_eq!(json["scenarios"][0]["start_follow_distance"], 0.25);
    for s in &json["scenarios"].as_array().unwrap()[1..] {
        assert!(s.get("start_follow_distance").is_none(), "{s}");
    }
    // A part file written before the field existed still reads.
    let mut old = json.clone();
    old["scenarios"][0]
        .as_object_mut()
        .unwrap()
        .remove("start_follow_distance");
    let back: testbed::physics_sweep::PhysicsSweepHeader = serde_json::from_value(old).unwrap();
    assert_eq!(back.scenarios[0].start_follow_distance, None);
}
