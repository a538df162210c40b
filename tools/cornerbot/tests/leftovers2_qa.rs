//! Gaps earlier sessions left: the idealised `sweep --csv` (and `merge --csv` of its parts)
//! names the settings the sweep was given, as the table's `Settings:` line does; `--mapper
//! max_frame=12.0` says in words that the field takes a whole number; `trace --help` says what
//! holds for `trace`, not for `sweep --physics`.

mod common;

use std::path::Path;

use common::{root, run_in, s, Scratch};

/// A scratch folder of this test file, removed when the test ends.
fn scratch(name: &str) -> Scratch {
    Scratch::new("leftovers2_qa", name)
}

/// `cornerbot ARGS` in the repository root, which must succeed: its standard output.
fn ok(args: &[&str]) -> String {
    let (code, out, err) = run_in(&root(), args);
    assert_eq!(code, Some(0), "cornerbot {args:?}: {err}");
    out
}

/// The idealised CSV's header before the `mapper_settings` column existed.
const HEADER: &str = "variant,world,sigma_percent,runs,correct,incorrect,not_made,undecided,\
                      percent_correct,mean_steps,mean_steps_to_accept,mean_hypotheses,\
                      mean_entropy_bits";

/// `sweep` of the w1 room (2 runs, σ% 4 and 8) with `extra`: its `--csv`, and the `--csv` of
/// `merge` of its two shards, which must be the same.
fn sweep_csv(dir: &Path, name: &str, extra: &[&str]) -> String {
    let base = ["sweep", "-q", "w1", "--runs", "2", "--sigma", "4,8"];
    let csv = dir.join(format!("{name}.csv"));
    let mut args: Vec<&str> = base.to_vec();
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--csv", s(&csv)]);
    ok(&args);
    let whole = std::fs::read_to_string(&csv).unwrap();
    let parts: Vec<String> = (0..2)
        .map(|k| {
            let part = dir.join(format!("{name}-{k}.json"));
            let shard = format!("{k}/2");
            let mut args: Vec<&str> = base.to_vec();
            args.extend_from_slice(extra);
            args.extend_from_slice(&["--shard", &shard, "--json", s(&part)]);
            ok(&args);
            s(&part).to_owned()
        })
        .collect();
    let merged = dir.join(format!("{name}-merged.csv"));
    ok(&["merge", &parts[0], &parts[1], "--csv", s(&merged)]);
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), whole);
    whole
}

#[test]
fn sweep_csv_names_the_settings_it_was_given_and_none_at_the_defaults() {
    let dir = scratch("settings");
    let plain = sweep_csv(&dir, "plain", &["--variant", "paper,renormalised"]);
    assert_eq!(plain.lines().next().unwrap(), HEADER);
    assert!(plain.lines().all(|l| l.split(',').count() == 13), "{plain}");

    let given = [
        "--beta",
        "0.999",
        "--alpha",
        "0.95",
        "--r-star",
        "0.3",
        "--turn-scale",
        "0.5",
        "--mapper",
        "max_frame=12",
    ];
    let set = sweep_csv(&dir, "set", &given);
    assert_eq!(
        set.lines().next().unwrap(),
        format!("{HEADER},mapper_settings")
    );
    let want = "alpha = 0.95; beta = 0.999; max_frame = 12; r* = 0.3 m; turn scale = 0.5";
    assert_eq!(set.lines().count(), 3);
    for row in set.lines().skip(1) {
        assert_eq!(row.split(',').count(), 14, "{row}");
        assert!(row.ends_with(&format!(",{want}")), "{row}");
    }
    // The table's line names the same settings.
    let mut args = vec!["sweep", "-q", "w1", "--runs", "2", "--sigma", "4,8"];
    args.extend_from_slice(&given);
    let table = ok(&args);
    assert!(
        table.contains(&format!("Settings: {}.", want.replace("; ", ", "))),
        "{table}"
    );
}

#[test]
fn a_fraction_for_a_whole_number_field_is_refused_in_words() {
    for (command, key) in [
        (
            vec!["sweep", "-q", "w1", "--runs", "1", "--sigma", "4"],
            "max_frame",
        ),
        (
            vec!["sweep", "-q", "w1", "--runs", "1", "--sigma", "4"],
            "nth_lap.window",
        ),
        (vec!["trace", "w1"], "nth_lap.min_count"),
    ] {
        let given = format!("{key}=12.0");
        let mut args = command.clone();
        args.extend_from_slice(&["--mapper", &given]);
        let (code, _, err) = run_in(&root(), &args);
        assert_eq!(code, Some(1), "{err}");
        assert!(
            err.contains(&format!(
                "--mapper {given}: `{key}` takes a whole number, not `12.0`"
            )),
            "{err}"
        );
        assert!(!err.contains("invalid type"), "{err}");
    }
}

#[test]
fn trace_help_says_what_holds_for_trace() {
    for flag in ["--help", "-h"] {
        let help = ok(&["trace", flag]);
        assert!(!help.contains("--physics"), "{help}");
        assert!(!help.contains("sweep"), "{help}");
        assert!(
            help.contains("Acceptance threshold β on Bel({H}) [default: 0.99]"),
            "{help}"
        );
        assert!(
            help.contains("as is beta when --beta is given too"),
            "{help}"
        );
    }
    // `sweep --help` as it was: its --beta and --mapper speak of --physics.
    let help = ok(&["sweep", "--help"]);
    assert!(
        help.contains("[default: 0.99; with `sweep --physics`: each scenario's]"),
        "{help}"
    );
    assert!(help.contains("(--beta; on `sweep` also --alpha)"), "{help}");
}
