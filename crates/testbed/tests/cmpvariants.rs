//! A comparison of several mapper variants side by side: each variant's rows are exactly the
//! comparison of that variant alone (the same seeds), the CSV is that of the one-scenario
//! physics sweep of the variants, the picture has a column per variant, sharded parts merge to
//! the unsharded result, and parts of another variant list do not merge. Without variants the
//! JSON has none of the variants' keys.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use testbed::compare::{csv, markdown, run_compare, CompareConfig, CompareResult};
use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::NoiseProfile;
use testbed::scenario::Scenario;
use testbed::shard::{merge, run_physics_sweep_shard, MergeError, Merged, Part, Shard};
use testbed::Variant;

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/physics")
        .join(name);
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// w2-l-room on carpet, one run of at most two laps: short, and `paper` leaves its loop
/// undecided where `printed-bpa` closes it, so a variant that was not applied would show.
fn config(scenario: Scenario, variants: Vec<Variant>) -> CompareConfig {
    CompareConfig {
        scenario,
        noises: vec![NoiseProfile::Carpet.into()],
        runs: 1,
        seed: 1,
        params: PhysicsRunParams {
            max_laps: Some(2),
            trajectory_hz: 1.0,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants,
    }
}

fn parts(cfg: &CompareConfig, n: u32) -> Vec<(String, Part)> {
    (0..n)
        .map(|k| {
            let p = run_physics_sweep_shard(&cfg.as_sweep(), Shard::new(k, n).unwrap(), &|| {})
                .unwrap();
            let json = serde_json::to_string_pretty(&Part::Compare(p)).unwrap();
            (format!("part-{k}.json"), Part::from_json(&json).unwrap())
        })
        .collect()
}

#[test]
fn each_variant_is_its_own_comparison_on_the_same_seeds() {
    let variants = vec![Variant::Paper, Variant::PrintedBpa];
    let cfg = config(scenario("w2-l-room.ron"), variants.clone());
    let whole = run_compare(&cfg, &|| {}).unwrap();
    assert_eq!(whole.header.variants, variants);
    let labels: Vec<_> = whole.rows.iter().map(|r| (r.variant, &*r.noise)).collect();
    assert_eq!(
        labels,
        [
            (Some(Variant::Paper), "carpet"),
            (Some(Variant::PrintedBpa), "carpet")
        ]
    );
    // The variants really ran: on these seeds one closes the loop, the other does not.
    assert_ne!(
        whole.rows[0].stats.counts, whole.rows[1].stats.counts,
        "{whole:?}"
    );

    // Each variant's rows and total are the comparison of that variant alone, given as the
    // override `variant=NAME` (what one `--variant NAME` does).
    for (v, row) in variants.iter().zip(&whole.rows) {
        let alone = scenario("w2-l-room.ron")
            .with_mapper_overrides(&[format!("variant={v}")])
            .unwrap();
        let alone = run_compare(&config(alone, Vec::new()), &|| {}).unwrap();
        assert_eq!(alone.rows.len(), 1);
        assert_eq!(alone.rows[0].variant, None);
        assert_eq!(row.stats, alone.rows[0].stats, "variant {v}");
        let total = whole.variant_totals.iter().find(|t| t.variant == Some(*v));
        assert_eq!(total.unwrap().stats, alone.rows[0].stats, "variant {v}");
    }

    // The CSV is the one-scenario sweep's, first column `variant`.
    let sweep = testbed::physics_sweep::run_physics_sweep(&cfg.as_sweep(), &|| {}).unwrap();
    assert_eq!(csv(&whole), testbed::physics_sweep::csv(&sweep));
    assert!(csv(&whole).starts_with("variant,scenario,noise,runs,"));

    let table = markdown(&whole);
    for line in [
        "### w2-l-room — 1 runs a profile and variant, seed 1, lap limit 2",
        "| noise | variant | runs | c/i/n/u |",
        "| carpet | `paper` | 1 |",
        "| carpet | `printed-bpa` | 1 |",
        "### Variants side by side",
        "| `printed-bpa` | ",
    ] {
        assert!(table.contains(line), "{line}\n{table}");
    }

    // The picture: a column per variant, its totals in the row `all`.
    let grid = testbed::grid_svg::compare_grid(&whole);
    assert_eq!(grid.columns, ["paper", "printed-bpa"]);
    assert_eq!(grid.rows, ["carpet"]);
    assert_eq!(
        grid.column_totals,
        whole
            .variant_totals
            .iter()
            .map(|t| Some(t.stats.counts))
            .collect::<Vec<_>>()
    );

    // Shards merge to the unsharded comparison, field for field and in every output.
    let Merged::Compare(merged) = merge(parts(&cfg, 2)).unwrap() else {
        panic!("a comparison merges into a comparison");
    };
    assert_eq!(*merged, whole);
    assert_eq!(
        serde_json::to_string_pretty(&*merged).unwrap(),
        serde_json::to_string_pretty(&whole).unwrap()
    );
    assert_eq!(markdown(&merged), table);
    assert_eq!(csv(&merged), csv(&whole));
}

#[test]
fn parts_of_another_variant_list_are_another_comparison() {
    let quick = |variants| {
        let mut cfg = config(scenario("w1-room.ron"), variants);
        cfg.noises = vec![NoiseProfile::Ideal.into()];
        cfg.params.max_laps = Some(1);
        cfg
    };
    let a = parts(&quick(vec![Variant::Paper, Variant::Renormalised]), 2);
    let b = parts(&quick(vec![Variant::Paper, Variant::NMinusOne]), 2);
    let none = parts(&quick(Vec::new()), 2);
    let mixed = vec![a[0].clone(), b[1].clone()];
    match merge(mixed) {
        Err(MergeError::Header { differs, .. }) => assert!(
            differs.starts_with("header.variants[1]: \"n-minus-1\" here, \"renormalised\" in"),
            "{differs}"
        ),
        other => panic!("merged parts of two variant lists: {other:?}"),
    }
    match merge(vec![a[0].clone(), none[1].clone()]) {
        Err(MergeError::Header { differs, .. }) => {
            assert!(
                differs.starts_with("header.variants: absent here"),
                "{differs}"
            );
        }
        other => panic!("merged parts with and without variants: {other:?}"),
    }

    // Without variants the JSON keeps its keys as before variants existed.
    let Merged::Compare(plain) = merge(none).unwrap() else {
        panic!("a comparison merges into a comparison");
    };
    let json = serde_json::to_value(&*plain).unwrap();
    assert!(json.get("variant_totals").is_none(), "{json}");
    assert!(json["header"].get("variants").is_none(), "{json}");
    assert!(json["rows"][0].get("variant").is_none(), "{json}");
    let back: CompareResult = serde_json::from_value(json).unwrap();
    assert_eq!(back, *plain);
}
