//! `cornerbot replay LOG --mapper …` on a recording that stops a few corners after its own
//! acceptance: a stricter re-evaluation that takes no decision says that the log ends too soon
//! to tell, instead of a bare "not accepted" (which made a β table's "undecided" column wrong).

mod common;

use common::{cornerbot, corridor_log, text};

#[test]
fn a_stricter_beta_that_decides_nothing_is_flagged_as_cut_short_by_the_recording() {
    let log = corridor_log("reevaluation-cut-short");
    let o = cornerbot(&["replay", log.to_str().unwrap(), "--mapper", "beta=0.9999"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("not accepted"), "{out}");
    assert!(
        out.contains("note: the recording ends 2 corners after its own acceptance"),
        "{out}"
    );
    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--mapper",
        "beta=0.9999",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
    assert_eq!(v["recording_ends_after_acceptance"], 2);
    assert!(v["reevaluated"]["accepted_vertex"].is_null());
}

#[test]
fn a_reevaluation_that_decides_carries_no_such_note() {
    let log = corridor_log("reevaluation-cut-short");
    for beta in ["beta=0.9", "beta=0.99"] {
        let o = cornerbot(&["replay", log.to_str().unwrap(), "--mapper", beta, "--json"]);
        let v: serde_json::Value = serde_json::from_str(&text(&o).0).unwrap();
        assert!(
            v["recording_ends_after_acceptance"].is_null(),
            "{beta}: {v}"
        );
        assert!(
            !v["reevaluated"]["accepted_vertex"].is_null(),
            "{beta}: {v}"
        );
    }
}
