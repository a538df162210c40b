//! `inspect` shows the run's outcome (issue: "duration, channels with message counts and rates,
//! metadata, outcome"): the recorded loop-closing decision, scored against the true corners when
//! the log holds them, and the mapper settings; of a damaged log, its readable part; of a log
//! whose run reached no corner, why there is none. Before, it showed no outcome at all.

mod common;

use std::path::Path;

use common::{cornerbot, fresh_dir, root, text};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn inspect(log: &Path) -> (String, serde_json::Value) {
    let (out, _) = text(&cornerbot(&["inspect", s(log)]));
    let (json, _) = text(&cornerbot(&["inspect", s(log), "--json"]));
    (out, serde_json::from_str(&json).unwrap())
}

#[test]
fn inspect_shows_the_recorded_outcome_scored_and_its_settings() {
    let log = common::corridor_log("inspect_outcome");
    let (out, v) = inspect(log);
    assert!(
        out.contains("outcome:   accepted v24 = v0 at v26 (Bel 0.9960, t = 623.6 s)")
            && out.contains("scored against the true corners: correct"),
        "{out}"
    );
    assert!(
        out.contains("\nmapper:    alpha = 0.99, beta = 0.99,"),
        "{out}"
    );
    let o = &v["outcome"];
    assert_eq!(o["decision"]["accepted_vertex"], 24);
    assert_eq!(o["decision"]["at_vertex"], 26);
    assert_eq!(o["scored"], "correct");
    assert_eq!(o["params"]["beta"], 0.99);
    assert_eq!(o["partial"], false);
    assert!(o["why"].is_null());
}

#[test]
fn inspect_of_a_cut_log_shows_the_outcome_of_its_readable_part() {
    let dir = fresh_dir("inspect_outcome", "cut");
    let bytes = std::fs::read(common::corridor_log("inspect_outcome")).unwrap();
    let cut = dir.join("cut.mcap");
    // Half the corridor: its corner matching (written at the end) is gone with the rest.
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = cornerbot(&["inspect", s(&cut)]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("damaged at byte offset"), "{err}");
    assert!(
        out.contains("outcome:   not accepted")
            && out.contains("not scored")
            && out.contains("(of the readable part)"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_of_a_run_that_reached_no_corner_says_why_there_is_no_outcome() {
    let dir = fresh_dir("inspect_outcome", "no_corner");
    let root = root().canonicalize().unwrap();
    let scenario = dir.join("short.ron");
    std::fs::write(
        &scenario,
        format!(
            "Scenario(\n    world: File(\"{}\"),\n    robot: \"{}\",\n    noise: Ideal,\n    \
             limits: (max_time_s: 3.0, max_laps: 10),\n)\n",
            root.join("scenarios/paper/w1-room.ron").display(),
            root.join("assets/robots/paper.ron").display()
        ),
    )
    .unwrap();
    let out_dir = dir.join("out");
    let o = cornerbot(&["run", s(&scenario), "--out", s(&out_dir), "-q"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let (out, v) = inspect(&out_dir.join("run.mcap"));
    assert!(
        out.contains("outcome:   none (") && out.contains("reached no corner"),
        "{out}"
    );
    assert!(v["outcome"]["decision"].is_null());
    assert!(v["outcome"]["why"]
        .as_str()
        .is_some_and(|w| w.contains("reached no corner")));
    std::fs::remove_dir_all(&dir).unwrap();
}
