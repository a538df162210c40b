//! Two small gaps: an idealised sweep's CSV names the settings it was given (a last column
//! `mapper_settings`, none at the defaults, where the CSV is as before), and `--mapper` given a
//! fraction, a negative number or `null` for a field that cannot hold it says so in words (serde
//! said `invalid type: floating point 12.0, expected usize`).

use std::path::PathBuf;

use cornerbot_testbed as testbed;
use testbed::ideal_run::RunLimits;
use testbed::mapper_overrides::apply_overrides;
use testbed::sweep::{run_sweep, RStar, SweepConfig, SweepResult};
use testbed::{report, world_files, MapperParams, Variant};

/// The header of the idealised CSV, as it was before the `mapper_settings` column existed.
const HEADER: &str = "variant,world,sigma_percent,runs,correct,incorrect,not_made,undecided,\
                      percent_correct,mean_steps,mean_steps_to_accept,mean_hypotheses,\
                      mean_entropy_bits";

/// A small sweep of the w1 room, two variants, with `params`, `r_star` and `turn_scale`.
fn sweep(params: MapperParams, r_star: RStar, turn_scale: f64) -> SweepResult {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper");
    let files = world_files::expand(&[dir.join("w1-room.ron")], &dir).expect("w1 room");
    let config = SweepConfig {
        worlds: world_files::load(&files).expect("w1 room loads"),
        sigmas: vec![4.0, 8.0],
        runs: 2,
        seed: 1,
        variants: vec![Variant::Paper, Variant::Renormalised],
        base_params: params,
        r_star,
        turn_scale,
        limits: RunLimits::default(),
    };
    run_sweep(&config, &|| {}).unwrap()
}

#[test]
fn an_idealised_sweeps_csv_at_the_defaults_has_no_settings_column() {
    // The variant is a column already: two variants are still the defaults.
    let csv = report::csv(&sweep(MapperParams::default(), RStar::default(), 1.0));
    assert_eq!(csv.lines().next().unwrap(), HEADER);
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
    assert!(csv.lines().all(|l| l.split(',').count() == 13), "{csv}");
    assert!(!csv.contains("mapper_settings"));
}

#[test]
fn an_idealised_sweeps_csv_names_its_settings_on_every_row() {
    let params = apply_overrides(
        &MapperParams::default(),
        &[
            "beta=0.999".into(),
            "max_frame=12".into(),
            "alpha=0.95".into(),
        ],
    )
    .unwrap();
    let result = sweep(params, RStar::Fixed(0.3), 0.5);
    let csv = report::csv(&result);
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), format!("{HEADER},mapper_settings"));
    let want = "alpha = 0.95; beta = 0.999; max_frame = 12; r* = 0.3 m; turn scale = 0.5";
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4);
    for row in rows {
        let fields: Vec<&str> = row.split(',').collect();
        assert_eq!(fields.len(), 14, "{row}");
        assert_eq!(fields[13], want, "{row}");
    }
    // The same settings as the table's line names them.
    assert_eq!(
        report::settings_line(&result).unwrap(),
        format!("Settings: {}.", want.replace("; ", ", "))
    );

    // r* as a fraction of the world, alone.
    let csv = report::csv(&sweep(
        MapperParams::default(),
        RStar::FromWorld { fraction: 0.25 },
        1.0,
    ));
    assert!(
        csv.lines().skip(1).all(|l| l.ends_with(",r* = auto:0.25")),
        "{csv}"
    );
}

fn refused(given: &str) -> String {
    apply_overrides(&MapperParams::default(), &[given.to_owned()])
        .unwrap_err()
        .reason
}

#[test]
fn a_whole_number_field_given_a_fraction_says_it_takes_a_whole_number() {
    for key in ["max_frame", "nth_lap.window", "nth_lap.min_count"] {
        assert_eq!(
            refused(&format!("{key}=12.0")),
            format!("`{key}` takes a whole number, not `12.0`")
        );
        assert_eq!(
            refused(&format!("{key}=2.5")),
            format!("`{key}` takes a whole number, not `2.5`")
        );
        assert_eq!(
            refused(&format!("{key}=1e3")),
            format!("`{key}` takes a whole number, not `1e3`")
        );
        assert_eq!(
            refused(&format!("{key}=-1")),
            format!("`{key}` takes a whole number, 0 or more, not `-1`")
        );
        assert_eq!(
            refused(&format!("{key}=99999999999999999999")),
            format!("`{key}` takes a whole number, not `99999999999999999999` (out of range)")
        );
        assert_eq!(
            refused(&format!("{key}=null")),
            format!("`{key}` takes a whole number, not `null`")
        );
    }
    // A float field still takes a whole number written either way, and a negative one reaches
    // the mapper's own check (not serde's wording).
    let p = apply_overrides(&MapperParams::default(), &["r_star=1".into()]).unwrap();
    assert_eq!(p.r_star, 1.0);
    let p = apply_overrides(&MapperParams::default(), &["max_frame=12".into()]).unwrap();
    assert_eq!(p.max_frame, 12);
    assert_eq!(refused("beta=null"), "`beta` takes a number, not `null`");
    assert!(!refused("r_star=-1").contains("invalid type"));
}

#[test]
fn an_optional_field_is_still_cleared_by_null() {
    let p = apply_overrides(
        &MapperParams::default(),
        &["sigma_turn_floor_exterior=0.2".into()],
    )
    .unwrap();
    assert_eq!(p.odometry.sigma_turn_floor_exterior, Some(0.2));
    let p = apply_overrides(&p, &["odometry.sigma_turn_floor_exterior=null".into()]).unwrap();
    assert_eq!(p.odometry.sigma_turn_floor_exterior, None);
}
