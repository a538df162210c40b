//! End-to-end checks of the Fig. 3 sweep on the bundled paper worlds: the seeded regression figure,
//! independence from the thread count, and the report formats.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use testbed::ideal_run::RunLimits;
use testbed::sweep::{run_sweep, RStar, SweepConfig, SweepResult};
use testbed::{report, world_files, MapperParams, Variant};

fn paper_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper")
}

fn config(runs: u32, sigmas: Vec<f64>, variants: Vec<Variant>) -> SweepConfig {
    let files = world_files::expand(&[paper_dir()], &paper_dir()).expect("paper worlds");
    SweepConfig {
        worlds: world_files::load(&files).expect("paper worlds load"),
        sigmas,
        runs,
        seed: 1,
        variants,
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        turn_scale: 1.0,
        limits: RunLimits::default(),
    }
}

fn sweep_with_threads(cfg: &SweepConfig, threads: usize) -> SweepResult {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run_sweep(cfg, &|| {}).unwrap())
}

/// The seeded 10-runs-a-cell sweep of the README (`cornerbot sweep`, seed 1). Its overall
/// figure is pinned: a change to the mapper, the simulator or the worlds that moves it must be a
/// deliberate one, with the README's table regenerated.
#[test]
fn paper_sweep_10_runs_regression() {
    let cfg = config(
        10,
        vec![4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0],
        vec![Variant::Paper],
    );
    let result = sweep_with_threads(&cfg, 2);
    let overall = &result.variant_totals[0];
    assert_eq!(overall.counts.total(), 490);
    let c = overall.counts;
    println!(
        "overall: {} ({:.2} % correct)",
        c.cell(),
        overall.percent_correct
    );
    assert_eq!(
        (c.correct, c.incorrect, c.not_made, c.undecided),
        PINNED_OVERALL,
        "the seeded sweep's overall counts changed; if intended, update PINNED_OVERALL and the README table"
    );
}

/// correct / incorrect accepted / correct never made / undecided, seed 1, 10 runs a cell.
const PINNED_OVERALL: (u32, u32, u32, u32) = (403, 34, 0, 53);

#[test]
fn results_do_not_depend_on_thread_count() {
    let cfg = config(
        3,
        vec![8.0, 16.0],
        vec![Variant::Paper, Variant::Renormalised],
    );
    let one = sweep_with_threads(&cfg, 1);
    let two = sweep_with_threads(&cfg, 2);
    assert_eq!(one, two);
    assert_eq!(
        serde_json::to_string(&one).unwrap(),
        serde_json::to_string(&two).unwrap()
    );
    // Variants see the same noise (common random numbers) but are separate cells.
    assert_eq!(one.cells.len(), 2 * 7 * 2);
}

#[test]
fn reports_cover_every_cell() {
    let cfg = config(2, vec![4.0, 12.0], vec![Variant::Paper]);
    let result = sweep_with_threads(&cfg, 2);
    let md = report::markdown(&result);
    for w in &result.worlds {
        assert!(md.contains(w.as_str()), "{w} missing from the table");
    }
    assert!(md.contains("| 4 |") && md.contains("| 12 |"));
    let csv = report::csv(&result);
    assert_eq!(csv.lines().count(), 1 + result.cells.len());
    let header: Vec<_> = csv.lines().next().unwrap().split(',').collect();
    for row in csv.lines().skip(1) {
        assert_eq!(row.split(',').count(), header.len(), "{row}");
    }
    let back: SweepResult = serde_json::from_str(&serde_json::to_string(&result).unwrap()).unwrap();
    assert_eq!(back, result);
}

#[test]
fn bad_sweeps_are_errors_not_panics() {
    let mut cfg = config(1, vec![-1.0], vec![Variant::Paper]);
    assert!(run_sweep(&cfg, &|| {})
        .unwrap_err()
        .to_string()
        .contains("σ%"));
    cfg.sigmas = vec![];
    assert!(run_sweep(&cfg, &|| {}).is_err());
    cfg.sigmas = vec![8.0];
    cfg.base_params.beta = 2.0;
    assert!(run_sweep(&cfg, &|| {})
        .unwrap_err()
        .to_string()
        .contains("beta"));
    let missing = world_files::expand(&[PathBuf::from("no-such-world")], &paper_dir());
    assert!(missing.unwrap_err().to_string().contains("no-such-world"));
}

#[test]
fn bundled_names_resolve() {
    let found = world_files::expand(&[PathBuf::from("w7")], &paper_dir()).unwrap();
    assert!(found[0].ends_with("w7-comb.ron"), "{found:?}");
    let found = world_files::expand(&[PathBuf::from("w1-room")], &paper_dir()).unwrap();
    assert!(found[0].ends_with("w1-room.ron"), "{found:?}");
}
