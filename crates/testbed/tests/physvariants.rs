//! A physics sweep of several mapper variants side by side: each variant's cells are exactly the
//! sweep of that variant alone (the same scenario, noise and seed per cell), sharded parts merge
//! to the unsharded result whatever the thread count, parts of other variant lists do not
//! merge, and every run's log has a name of its own.

use cornerbot_testbed as testbed;
use std::path::{Path, PathBuf};

use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::{
    csv, markdown, run_physics_sweep, PhysicsSweepConfig, PhysicsSweepError, PhysicsSweepResult,
};
use testbed::scenario::Scenario;
use testbed::shard::{merge, run_physics_sweep_shard, MergeError, Merged, Part, Shard};
use testbed::sweep_log::SweepLogs;
use testbed::Variant;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario_file(name: &str) -> PathBuf {
    root().join("scenarios/physics").join(name)
}

/// Two scenarios, the `ideal` profile, one run a cell of at most one lap, under `variants`.
fn config(variants: Vec<Variant>) -> PhysicsSweepConfig {
    let load = |name: &str| Scenario::load(scenario_file(name)).unwrap_or_else(|e| panic!("{e}"));
    PhysicsSweepConfig {
        scenarios: vec![load("w1-room.ron"), load("w2-l-room.ron")],
        noises: vec![sim_ideal()],
        runs: 1,
        seed: 5,
        params: PhysicsRunParams {
            max_laps: Some(1),
            trajectory_hz: 1.0,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants,
    }
}

fn sim_ideal() -> testbed::physics_sweep::NoiseRow {
    testbed::physics_sweep::NoiseProfile::from_name("ideal")
        .unwrap()
        .into()
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn via_json(part: Part) -> Part {
    Part::from_json(&serde_json::to_string_pretty(&part).unwrap()).unwrap()
}

fn parts(cfg: &PhysicsSweepConfig, n: u32) -> Vec<(String, Part)> {
    (0..n)
        .map(|k| {
            let p = in_pool(1, || {
                run_physics_sweep_shard(cfg, Shard::new(k, n).unwrap(), &|| {}).unwrap()
            });
            (format!("part-{k}.json"), via_json(Part::PhysicsSweep(p)))
        })
        .collect()
}

#[test]
fn each_variant_is_its_own_sweep_on_the_same_seeds_and_shards_merge_to_it() {
    let variants = vec![Variant::Renormalised, Variant::PrintedBpa];
    let cfg = config(variants.clone());
    assert_eq!(cfg.total_runs(), 4);
    let whole: PhysicsSweepResult = in_pool(2, || run_physics_sweep(&cfg, &|| {}).unwrap());
    assert_eq!(whole.header.variants, variants);
    assert_eq!(whole.cells.len(), 4);
    assert_eq!(whole.overall.runs, 4);
    assert_eq!(whole.variant_totals.len(), 2);

    // Each variant's cells are those of a sweep of that variant alone, given as the override
    // `variant=NAME` (what `--variant NAME` does): the same seeds, the same settings.
    for v in &variants {
        let mut alone = config(Vec::new());
        alone.scenarios = alone
            .scenarios
            .into_iter()
            .map(|s| s.with_mapper_overrides(&[format!("variant={v}")]).unwrap())
            .collect();
        let alone = run_physics_sweep(&alone, &|| {}).unwrap();
        let mine: Vec<_> = whole
            .cells
            .iter()
            .filter(|c| c.variant == Some(*v))
            .collect();
        assert_eq!(mine.len(), alone.cells.len());
        for (m, a) in mine.iter().zip(&alone.cells) {
            assert_eq!(a.variant, None);
            assert_eq!((&m.scenario, &m.noise), (&a.scenario, &a.noise));
            assert_eq!(m.stats, a.stats, "variant {v}, {}", m.scenario);
        }
        let total = whole.variant_totals.iter().find(|t| t.variant == Some(*v));
        assert_eq!(total.unwrap().stats, alone.overall, "variant {v}");
    }

    // Three shards on one thread each merge to the two-thread unsharded sweep, field for field.
    let Merged::PhysicsSweep(merged) = merge(parts(&cfg, 3)).unwrap() else {
        panic!("a physics sweep merges into a physics sweep");
    };
    assert_eq!(*merged, whole);
    assert_eq!(
        serde_json::to_string_pretty(&*merged).unwrap(),
        serde_json::to_string_pretty(&whole).unwrap()
    );
    assert_eq!(markdown(&merged), markdown(&whole));
    assert_eq!(csv(&merged), csv(&whole));

    // The outputs name the variant of every cell and total.
    let md = markdown(&whole);
    for heading in [
        "### Physics sweep, variant `renormalised` — 1 runs a cell, seed 5, lap limit 1",
        "### Physics sweep, variant `printed-bpa` —",
        "### Variants side by side",
        "| variant | % correct (95 % CI) | % false alarm | not made | undecided |",
        "| `renormalised` |",
        "| `printed-bpa` |",
    ] {
        assert!(md.contains(heading), "{heading}\n{md}");
    }
    let table = csv(&whole);
    let lines: Vec<&str> = table.lines().collect();
    assert!(
        lines[0].starts_with("variant,scenario,noise,runs,"),
        "{table}"
    );
    assert_eq!(lines.len(), 5, "{table}");
    assert!(
        lines[1].starts_with("renormalised,w1-room,ideal,1,"),
        "{table}"
    );
    assert!(
        lines[4].starts_with("printed-bpa,w2-l-room,ideal,1,"),
        "{table}"
    );
    let json: serde_json::Value = serde_json::to_value(&whole).unwrap();
    assert_eq!(json["header"]["variants"][1], "printed-bpa");
    assert_eq!(json["cells"][2]["variant"], "printed-bpa");
    assert_eq!(json["scenario_totals"][0]["variant"], "renormalised");
    assert_eq!(json["noise_totals"][1]["variant"], "printed-bpa");
    assert_eq!(json["variant_totals"][1]["name"], "printed-bpa");

    // Parts of another variant list are another sweep: the error says so first.
    let mut mixed = parts(&cfg, 2);
    let other = parts(&config(vec![Variant::Renormalised, Variant::Paper]), 2);
    mixed[1] = other.into_iter().nth(1).unwrap();
    let err = merge(mixed).unwrap_err();
    assert!(matches!(err, MergeError::Header { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("header.variants[1]: \"paper\" here, \"printed-bpa\" in part-0.json"),
        "{err}"
    );
    let mut mixed = parts(&cfg, 2);
    mixed[1] = parts(&config(Vec::new()), 2).into_iter().nth(1).unwrap();
    let err = merge(mixed).unwrap_err();
    assert!(
        err.to_string().contains("header.variants: absent here"),
        "{err}"
    );
}

#[test]
fn without_variants_the_header_names_none() {
    // The header alone: no run is needed to see that it names no variants.
    let cfg = config(Vec::new());
    let header = serde_json::to_value(cfg.header()).unwrap();
    assert!(header.get("variants").is_none(), "{header}");
    assert!(header.get("noises").is_some(), "{header}");
    assert_eq!(cfg.total_runs(), 2);
}

#[test]
fn a_variant_given_twice_is_refused_before_any_run() {
    let cfg = config(vec![Variant::Paper, Variant::Renormalised, Variant::Paper]);
    let err = run_physics_sweep(&cfg, &|| panic!("no run may start")).unwrap_err();
    assert!(
        matches!(err, PhysicsSweepError::DuplicateVariant(Variant::Paper)),
        "{err}"
    );
    assert_eq!(err.to_string(), "the variant `paper` is given twice");
}

#[test]
fn every_run_of_every_variant_has_a_log_of_its_own() {
    // Only the names are asked for: nothing is recorded.
    let dir = Path::new("logs");
    let logs = SweepLogs {
        dir: dir.to_owned(),
        scenario_files: vec![scenario_file("w1-room.ron"), scenario_file("w2-l-room.ron")],
        compression: testbed::runlog::Compression::None,
        command_line: vec!["test".into()],
    };
    let mut cfg = config(vec![Variant::Paper, Variant::NMinusOne]);
    cfg.logs = Some(logs.clone());
    let names: Vec<String> = (0..cfg.total_runs())
        .map(|j| {
            let path = cfg.log_path(j).unwrap();
            assert_eq!(path.parent(), Some(dir));
            path.file_name().unwrap().to_str().unwrap().to_owned()
        })
        .collect();
    assert_eq!(
        names,
        [
            "w1-room_ideal_paper_run00.mcap",
            "w2-l-room_ideal_paper_run00.mcap",
            "w1-room_ideal_n-minus-1_run00.mcap",
            "w2-l-room_ideal_n-minus-1_run00.mcap",
        ]
    );
    // Without variants, the names are as they always were.
    let mut plain = config(Vec::new());
    plain.logs = Some(logs);
    assert_eq!(
        plain.log_path(1).unwrap(),
        dir.join("w2-l-room_ideal_run00.mcap")
    );
}
