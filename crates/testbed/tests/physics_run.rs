//! End to end: a bundled physics scenario → rapier2d robot → behaviours → mapper, scored against
//! the world's ground truth.
//!
//! The normal suite runs the L-room (w2) once. The measurement over every bundled scenario and
//! several seeds is an ignored test:
//! `cargo test -p cornerbot-testbed --release --test physics_run -- --ignored --nocapture`.

use cornerbot_testbed::physics_run::{run_physics, EndReason, PhysicsRunParams, PhysicsRunResult};
use cornerbot_testbed::scenario::Scenario;
use cornerbot_testbed::{Outcome, OutcomeCounts};
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/physics")
        .join(name);
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn l_room_closes_the_loop_correctly() {
    let s = scenario("w2-l-room.ron");
    // At the scenario's seed the correct hypothesis reaches Bel 0.98 by the 3-lap limit of the
    // file (measured); allow five laps so that the test is about closing, not about the limit.
    let p = PhysicsRunParams {
        max_laps: Some(5),
        ..PhysicsRunParams::default()
    };
    let r = run_physics(&s, &p).unwrap();
    let summary = format!(
        "outcome {:?}, end {:?}, laps {:.2}, detection {:?}, edges {:?}, contacts {}, t {:.0} s",
        r.outcome, r.end, r.laps, r.detection, r.edges, r.wall_contacts, r.time_s
    );
    assert_eq!(r.outcome, Outcome::Correct, "{summary}");
    assert_eq!(r.end, EndReason::Closed, "{summary}");
    assert!(r.detection.precision >= 0.95, "{summary}");
    assert!(r.detection.recall >= 0.95, "{summary}");
    assert!(r.detection.correct >= 6, "{summary}");
    assert_eq!(
        r.start_corner,
        Some(1),
        "v_0 is the first corner reached: {summary}"
    );
    let a = r.accepted.unwrap();
    assert_eq!(a.true_corner, Some(1));
    // Odometry under the paper profile (8 % σ) is off by percents, not tens of percents.
    assert!(r.edges.rms_relative < 0.2, "{summary}");
    assert!(r.edges.turn_rms_deg < 15.0, "{summary}");
    // A trajectory at 10 Hz, starting at the start pose.
    assert!(r.trajectory.len() as f64 >= 9.0 * r.time_s);
    let first = r.trajectory[0];
    assert!(
        (first.truth.x - s.start.x).abs() < 1e-9 && (first.odometry.y - s.start.y).abs() < 1e-9
    );
    // The result is a serde value.
    let json = serde_json::to_string(&r).unwrap();
    let back: PhysicsRunResult = serde_json::from_str(&json).unwrap();
    assert_eq!(back.outcome, r.outcome);
}

#[test]
fn same_scenario_same_result() {
    let s = scenario("w1-room.ron");
    let p = PhysicsRunParams {
        max_laps: Some(1),
        ..PhysicsRunParams::default()
    };
    let a = run_physics(&s, &p).unwrap();
    let b = run_physics(&s, &p).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.end, EndReason::LapLimit);
    assert_eq!(a.detection.correct, 4, "{:?}", a.detection);
}

/// The measurement: every bundled physics scenario, several seeds, at its own noise.
#[test]
#[ignore = "measurement (minutes); run with --release -- --ignored --nocapture"]
fn measure_all_bundled_scenarios() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    let seeds: u64 = std::env::var("SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    // LAPS overrides the scenarios' lap limit (3 in every bundled scenario).
    let params = PhysicsRunParams {
        max_laps: std::env::var("LAPS").ok().and_then(|s| s.parse().ok()),
        ..PhysicsRunParams::default()
    };
    println!("lap limit: {:?} (None: the scenario's)", params.max_laps);
    println!(
        "| scenario | noise | runs | outcomes c/i/n/u | precision | recall | missed | spurious | edge rms % | turn rms ° | contacts/run | sim s/run | sim× real |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for path in &files {
        let base = Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
        let mut counts = OutcomeCounts::default();
        let (mut det, mut cor, mut miss, mut spur, mut contacts) = (0u32, 0u32, 0u32, 0u32, 0u64);
        let (mut rms, mut turn, mut sim_s, mut wall_s) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..seeds {
            let s = base.clone().with_seed(base.seed.wrapping_add(1000 * k));
            let t0 = std::time::Instant::now();
            let r = run_physics(&s, &params).unwrap();
            wall_s += t0.elapsed().as_secs_f64();
            counts.add(r.outcome);
            det += r.detection.detected;
            cor += r.detection.correct;
            miss += r.detection.missed;
            spur += r.detection.spurious;
            contacts += r.wall_contacts;
            rms += r.edges.rms_relative;
            turn += r.edges.turn_rms_deg;
            sim_s += r.time_s;
            eprintln!(
                "{} seed {}: {:?} {:?} laps {:.2} det {}/{} missed {} spurious {} contacts {} t {:.0} s",
                s.name, s.seed, r.outcome, r.end, r.laps, r.detection.correct, r.detection.detected,
                r.detection.missed, r.detection.spurious, r.wall_contacts, r.time_s
            );
        }
        let n = seeds as f64;
        println!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {} | {} | {:.1} | {:.1} | {:.1} | {:.0} | {:.0} |",
            base.name,
            base.noise.name(),
            seeds,
            counts.cell(),
            f64::from(cor) / f64::from(det.max(1)),
            f64::from(cor) / f64::from((cor + miss).max(1)),
            miss,
            spur,
            100.0 * rms / n,
            turn / n,
            contacts as f64 / n,
            sim_s / n,
            sim_s / wall_s.max(1e-9),
        );
    }
}

/// Every bundled physics scenario, at its own seed and limits, end to end: the outcome is pinned
/// (so a change in behaviours, physics or mapper that moves it is deliberate), corner detection is
/// perfect and the robot never touches a wall. w1 ends undecided at its 10-lap limit (the
/// idealised sweep's): the symmetric room the mapper is slow to decide (docs/mapper-study.md).
/// w2, undecided at the 3-lap limit the suite had before, now closes.
#[test]
fn every_bundled_scenario_end_to_end() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics");
    let expected = [
        ("corridor.ron", Outcome::Correct),
        ("w1-room.ron", Outcome::Undecided),
        ("w2-l-room.ron", Outcome::Correct),
        ("w3-t-room.ron", Outcome::Correct),
        ("w4-spiral.ron", Outcome::Correct),
        ("w5-corridor-loop.ron", Outcome::Correct),
        ("w6-repeated.ron", Outcome::Correct),
        ("w7-comb.ron", Outcome::Correct),
    ];
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".ron"))
        .collect();
    files.sort();
    let names: Vec<_> = expected.iter().map(|(f, _)| f.to_string()).collect();
    assert_eq!(files, names, "a bundled scenario without a pinned outcome");
    for (file, outcome) in expected {
        let scenario = Scenario::load(dir.join(file)).unwrap();
        let r = run_physics(&scenario, &PhysicsRunParams::default()).unwrap();
        assert_eq!(r.outcome, outcome, "{file}");
        assert_eq!(r.detection.precision, 1.0, "{file}");
        assert_eq!(r.detection.recall, 1.0, "{file}");
        assert_eq!(r.wall_contacts, 0, "{file}");
    }
}

/// A scenario's `mapper` section changes only the fields it gives: `mapper: (beta: …)` keeps
/// the error model and r* the run derives from the noise profile and the world (it used to
/// replace them with the library defaults, σ% = 10 and r* = 0.5 m, silently).
#[test]
fn a_scenarios_mapper_section_changes_only_what_it_gives() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/w2-l-room.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    let with = |mapper: &str| {
        let text = text.replacen("Scenario(", &format!("Scenario(\n    mapper: {mapper},"), 1);
        Scenario::from_ron_str(&text, "w2-l-room (test)", path.parent().unwrap()).unwrap()
    };
    let plain = scenario("w2-l-room.ron");
    let beta = with("(beta: 0.995)");
    assert_eq!(beta.mapper_fields, ["beta"]);
    let r_star = with("(beta: 0.995, r_star: 0.3)");
    assert_eq!(r_star.mapper_fields, ["beta", "r_star"]);
    let run = |s: &Scenario| run_physics(s, &PhysicsRunParams::default()).unwrap();
    let (p, b, r) = (run(&plain), run(&beta), run(&r_star));
    assert_eq!(b.mapper_model, p.mapper_model);
    assert_eq!(b.r_star, p.r_star);
    assert_ne!(p.r_star, Some(0.3));
    assert_eq!(r.r_star, Some(0.3));
    assert_eq!(r.mapper_model, p.mapper_model);
}
