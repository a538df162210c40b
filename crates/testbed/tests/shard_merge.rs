//! Sharding: the parts of a sweep, written as JSON and merged, give exactly the unsharded result —
//! the same cells, totals and JSON — for the idealised and the physics sweep alike.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use testbed::ideal_run::RunLimits;
use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::{run_physics_sweep, PhysicsSweepConfig};
use testbed::scenario::Scenario;
use testbed::shard::{
    merge, run_physics_sweep_shard, run_sweep_shard, MergeError, Merged, Part, Shard,
};
use testbed::sweep::{run_sweep, RStar, SweepConfig};
use testbed::{world_files, MapperParams, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Through the file format: serialise a part to JSON and read it back.
fn via_json(part: Part) -> Part {
    let text = serde_json::to_string_pretty(&part).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn ideal_config() -> SweepConfig {
    let paper = root().join("scenarios/paper");
    let files =
        world_files::expand(&[PathBuf::from("w1"), PathBuf::from("w7-comb")], &paper).unwrap();
    SweepConfig {
        worlds: world_files::load(&files).unwrap(),
        sigmas: vec![4.0, 12.0, 16.0],
        runs: 5,
        seed: 7,
        variants: vec![Variant::Paper, Variant::Renormalised],
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        turn_scale: 1.0,
        limits: RunLimits::default(),
    }
}

#[test]
fn idealised_shards_merge_to_the_unsharded_sweep() {
    let cfg = ideal_config();
    let whole = run_sweep(&cfg, &|| {}).unwrap();
    // 2 variants × 2 worlds × 3 σ × 5 runs = 60 jobs; 7 shards do not divide them evenly.
    let n = 7;
    let mut parts: Vec<(String, Part)> = (0..n)
        .map(|k| {
            let part = run_sweep_shard(&cfg, Shard::new(k, n).unwrap(), &|| {}).unwrap();
            (format!("part-{k}.json"), via_json(Part::Sweep(part)))
        })
        .collect();
    // Order of the files does not matter.
    parts.reverse();
    let Merged::Sweep(merged) = merge(parts).unwrap() else {
        panic!("a sweep merges into a sweep");
    };
    assert_eq!(*merged, whole);
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    assert_eq!(merged.cells.len(), 12);
    // The single shard 0/1 is the whole sweep too.
    let one = run_sweep_shard(&cfg, Shard::WHOLE, &|| {}).unwrap();
    let Merged::Sweep(single) = merge(vec![("all".into(), Part::Sweep(one))]).unwrap() else {
        panic!()
    };
    assert_eq!(*single, whole);
}

#[test]
fn incomplete_or_mixed_parts_are_refused() {
    let cfg = ideal_config();
    let part =
        |k, n| Part::Sweep(run_sweep_shard(&cfg, Shard::new(k, n).unwrap(), &|| {}).unwrap());
    let err = merge(vec![("a".into(), part(0, 3)), ("b".into(), part(2, 3))]).unwrap_err();
    assert!(
        matches!(err, MergeError::Missing { ref missing, .. } if missing == &[1]),
        "{err}"
    );
    let mut other = cfg.clone();
    other.seed = 8;
    let foreign = Part::Sweep(run_sweep_shard(&other, Shard::new(1, 2).unwrap(), &|| {}).unwrap());
    let err = merge(vec![("a".into(), part(0, 2)), ("b.json".into(), foreign)]).unwrap_err();
    assert!(matches!(err, MergeError::Header { .. }), "{err}");
    assert!(err.to_string().starts_with("b.json: "), "{err}");
}

fn physics_config() -> PhysicsSweepConfig {
    let dir = root().join("scenarios/physics");
    let load = |name: &str| Scenario::load(dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
    PhysicsSweepConfig {
        scenarios: vec![load("w1-room.ron"), load("w2-l-room.ron")],
        noises: ["paper:4", "carpet"]
            .iter()
            .map(|n| sim::physics::NoiseProfile::from_name(n).unwrap().into())
            .collect(),
        runs: 2,
        seed: 3,
        // One lap keeps the test quick; the equality does not depend on how runs end.
        params: PhysicsRunParams {
            max_laps: Some(1),
            trajectory_hz: 1.0,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants: Vec::new(),
    }
}

#[test]
fn physics_shards_merge_to_the_unsharded_sweep() {
    let cfg = physics_config();
    let whole = run_physics_sweep(&cfg, &|| {}).unwrap();
    assert_eq!(whole.cells.len(), 4);
    assert_eq!(whole.overall.runs, 8);
    // 8 jobs in 3 shards.
    let parts: Vec<(String, Part)> = (0..3)
        .map(|k| {
            let p = run_physics_sweep_shard(&cfg, Shard::new(k, 3).unwrap(), &|| {}).unwrap();
            (format!("part-{k}"), via_json(Part::PhysicsSweep(p)))
        })
        .collect();
    assert_eq!(
        parts.iter().map(|(_, p)| p.len()).collect::<Vec<_>>(),
        [3, 3, 2]
    );
    let Merged::PhysicsSweep(merged) = merge(parts).unwrap() else {
        panic!("a physics sweep merges into a physics sweep");
    };
    assert_eq!(*merged, whole);
    assert_eq!(
        serde_json::to_string(&merged).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    let md = testbed::physics_sweep::markdown(&merged);
    assert!(
        md.contains("| noise | w1-room | w2-l-room | **all** |"),
        "{md}"
    );
    assert!(md.contains("| carpet |"), "{md}");
}

#[test]
fn physics_sweep_needs_work_and_distinct_names() {
    let mut cfg = physics_config();
    cfg.noises.push(cfg.noises[0]);
    let err = run_physics_sweep(&cfg, &|| {}).unwrap_err();
    assert!(err.to_string().contains("paper:4"), "{err}");
    cfg.noises.clear();
    assert!(run_physics_sweep(&cfg, &|| {}).is_err());
}
