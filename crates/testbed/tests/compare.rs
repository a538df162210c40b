//! `compare`: one scenario under two noise profiles, two runs each — every field present and sane,
//! and the rows equal to the physics sweep's cells for that scenario.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use sim::physics::NoiseProfile;
use testbed::compare::{markdown, run_compare, CompareConfig};
use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::run_physics_sweep;
use testbed::scenario::Scenario;

#[test]
fn two_profiles_side_by_side() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/w2-l-room.ron");
    let scenario = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let cfg = CompareConfig {
        scenario,
        noises: vec![NoiseProfile::Ideal.into(), NoiseProfile::Carpet.into()],
        runs: 2,
        seed: 1,
        params: PhysicsRunParams {
            max_laps: Some(3),
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants: Vec::new(),
    };
    let r = run_compare(&cfg, &|| {}).unwrap();
    assert_eq!(r.scenario, "w2-l-room");
    let names: Vec<&str> = r.rows.iter().map(|row| row.noise.as_str()).collect();
    assert_eq!(names, ["ideal", "carpet"]);
    for row in &r.rows {
        let s = &row.stats;
        let why = format!("{}: {s:?}", row.noise);
        assert_eq!(s.runs, 2, "{why}");
        assert_eq!(s.counts.total(), 2, "{why}");
        // Two runs of at least a lap of a six-corner room.
        assert!(s.detected >= 2 * 6, "{why}");
        assert!(s.correct_detections + s.spurious == s.detected, "{why}");
        assert!((0.0..=1.0).contains(&s.precision), "{why}");
        assert!((0.0..=1.0).contains(&s.recall), "{why}");
        assert!(s.precision > 0.8 && s.recall > 0.8, "{why}");
        assert!(
            s.odometry_error_per_m.is_finite() && s.odometry_error_per_m >= 0.0,
            "{why}"
        );
        assert!(s.odometry_error_per_m < 0.5, "{why}");
        assert!(s.turn_error_rms_deg.is_finite(), "{why}");
        let drift = s.drift_per_m.expect("runs have trajectories");
        assert!((0.0..1.0).contains(&drift), "{why}");
        assert!(s.mean_time_s > 0.0 && s.mean_distance_m > 0.0, "{why}");
        assert!(s.wall_contacts_per_run >= 0.0, "{why}");
        assert!(s.accepted <= s.runs, "{why}");
        let (lo, hi) = s.percent_correct_ci95;
        assert!(lo <= s.percent_correct && s.percent_correct <= hi, "{why}");
        match (
            s.counts.correct,
            s.mean_time_to_close_s,
            s.mean_distance_to_close_m,
        ) {
            (0, None, None) => {}
            (_, Some(t), Some(d)) => {
                assert!(t > 0.0 && t <= s.mean_time_s * 2.0, "{why}");
                assert!(d > 0.0 && d <= s.mean_distance_m * 2.0, "{why}");
            }
            _ => panic!("time and distance to close go with correct closings: {why}"),
        }
    }
    // Carpet slips: its odometry is worse than the ideal profile's.
    assert!(
        r.rows[1].stats.odometry_error_per_m > r.rows[0].stats.odometry_error_per_m,
        "{:?}",
        r.rows
    );

    // The same numbers as the physics sweep's cells for this scenario.
    let sweep = run_physics_sweep(&cfg.as_sweep(), &|| {}).unwrap();
    for row in &r.rows {
        assert_eq!(
            sweep.cell("w2-l-room", &row.noise).unwrap().stats,
            row.stats
        );
    }

    let md = markdown(&r);
    assert!(
        md.contains("| ideal | 2 |") && md.contains("| carpet | 2 |"),
        "{md}"
    );
    let json = serde_json::to_value(&r).unwrap();
    assert!(json["rows"][1]["stats"]["odometry_error_per_m"].is_number());
}

#[test]
fn the_own_row_keeps_each_scenario_files_noise() {
    use testbed::physics_sweep::{NoiseRow, PhysicsSweepConfig};
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics");
    let load = |name: &str, noise: NoiseProfile| {
        let mut s = Scenario::load(dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        s.noise = noise;
        s
    };
    let cfg = PhysicsSweepConfig {
        scenarios: vec![
            load("w1-room.ron", NoiseProfile::Ideal),
            load("w2-l-room.ron", NoiseProfile::Carpet),
        ],
        noises: vec![NoiseRow::Own, NoiseRow::Profile(NoiseProfile::Ideal)],
        runs: 1,
        seed: 1,
        params: PhysicsRunParams {
            max_laps: Some(1),
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants: Vec::new(),
    };
    let r = run_physics_sweep(&cfg, &|| {}).unwrap();
    assert_eq!(r.header.noises, ["own", "ideal"]);
    assert_eq!(r.header.noise_params[0], None);
    assert_eq!(r.header.noise_params[1], Some(NoiseProfile::Ideal.params()));
    let own_noise: Vec<_> = r.header.scenarios.iter().map(|s| s.noise).collect();
    assert_eq!(own_noise, [NoiseProfile::Ideal, NoiseProfile::Carpet]);
    // Without noise the encoders measure each edge exactly; on carpet they do not.
    let odometry =
        |scenario: &str, noise: &str| r.cell(scenario, noise).unwrap().stats.odometry_error_per_m;
    assert!(odometry("w1-room", "own") < 0.005, "{r:?}");
    assert!(odometry("w2-l-room", "own") > 0.005, "{r:?}");
    assert!(odometry("w2-l-room", "ideal") < 0.005, "{r:?}");
}
