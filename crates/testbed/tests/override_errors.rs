//! `--mapper` errors in words: a number or a switch given something else says what the field
//! takes (serde said `invalid type: string "abc", expected usize`, and `1e400` read as a
//! string), and a combination refused over a scenario file's section says it was applied over
//! that section (the clash may be the file's value, not the one given).

use std::path::Path;

use cornerbot_testbed::mapper_overrides::apply_overrides;
use cornerbot_testbed::scenario::Scenario;
use cornerbot_testbed::MapperParams;

fn refused(given: &str) -> String {
    apply_overrides(&MapperParams::default(), &[given.to_owned()])
        .unwrap_err()
        .reason
}

#[test]
fn a_value_of_the_wrong_kind_says_what_the_field_takes() {
    assert_eq!(
        refused("max_frame=abc"),
        "`max_frame` takes a whole number, not `abc`"
    );
    assert_eq!(
        refused("beta=1e400"),
        "`beta` takes a number, not `1e400` (out of range)"
    );
    assert_eq!(
        refused("nth_lap.enabled=1"),
        "`nth_lap.enabled` takes true or false, not `1`"
    );
    // What was accepted stays accepted: numbers, switches, enum names, and null for an
    // optional field.
    let ok = |given: &[&str]| {
        let given: Vec<String> = given.iter().map(|s| (*s).to_owned()).collect();
        apply_overrides(&MapperParams::default(), &given).unwrap()
    };
    assert_eq!(ok(&["beta=0.5"]).beta, 0.5);
    assert!(!ok(&["nth_lap=false"]).nth_lap.enabled);
    let p = ok(&["sigma_turn_floor_exterior=0.2"]);
    let p = apply_overrides(&p, &["sigma_turn_floor_exterior=null".into()]).unwrap();
    assert_eq!(p.odometry.sigma_turn_floor_exterior, None);
    assert!(refused("eta=xyz").contains("xyz"));
}

#[test]
fn a_clash_with_the_files_section_says_so() {
    let text = "Scenario(\n    name: \"room\",\n    world: Inline(World(\n        name: \
                \"room\",\n        boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, \
                3.0)],\n    )),\n    noise: Ideal,\n    mapper: (nth_lap: (window: 2, min_count: 2)),\n)";
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::from_ron_str(text, "room.ron", dir).unwrap();
    let e = s
        .clone()
        .with_mapper_overrides(&["nth_lap.window=1".into()])
        .unwrap_err();
    assert!(
        e.reason.contains("is invalid")
            && e.reason
                .ends_with("(over the scenario file's `mapper` section, which gives nth_lap)"),
        "{e}"
    );
    // A bad key is not the file's doing: no such note.
    let e = s.with_mapper_overrides(&["gamma=1".into()]).unwrap_err();
    assert!(!e.reason.contains("scenario file"), "{e}");
}

#[test]
fn a_named_choice_given_null_or_a_number_lists_its_choices() {
    // serde said `invalid type: null, expected string or map` for `eta=null`.
    for given in ["eta=null", "eta=1", "dof=true", "bpa=0"] {
        let reason = refused(given);
        assert!(
            reason.starts_with("unknown variant `") && reason.contains("expected"),
            "{given}: {reason}"
        );
        assert!(!reason.contains("invalid type"), "{given}: {reason}");
    }
    let p = apply_overrides(&MapperParams::default(), &["eta=\"renormalised\"".into()]).unwrap();
    assert_eq!(
        p,
        apply_overrides(&MapperParams::default(), &["eta=renormalised".into()]).unwrap()
    );
}
