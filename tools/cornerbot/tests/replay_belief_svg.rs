//! `cornerbot replay LOG --svg FILE`: the belief curves of a replay (the recorded ones) and of a
//! re-evaluation with `--mapper` (the new ones), drawn as `run` draws belief.svg; the readable
//! part of a damaged log is drawn too, and the log itself is never overwritten.

mod common;

use common::{cornerbot, corridor_log, fresh_dir, text};

/// The curves (polylines) of a chart, without its title.
fn curves(svg: &str) -> Vec<&str> {
    svg.match_indices("<polyline")
        .map(|(i, _)| &svg[i..i + svg[i..].find("/>").unwrap()])
        .collect()
}

#[test]
fn replay_draws_the_recorded_belief_curves_as_run_drew_them() {
    let log = corridor_log("replay-belief-svg");
    let dir = fresh_dir("replay-belief-svg", "plain");
    let svg = dir.join("belief.svg");
    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(text(&o).1.contains("wrote"), "{}", text(&o).1);
    let drawn = std::fs::read_to_string(&svg).unwrap();
    let by_run = std::fs::read_to_string(log.with_file_name("belief.svg")).unwrap();
    assert!(!curves(&by_run).is_empty());
    assert_eq!(curves(&drawn), curves(&by_run));
    assert!(drawn.contains("the recorded parameters"), "{drawn}");
}

#[test]
fn a_reevaluation_draws_its_own_curves_with_its_beta() {
    let log = corridor_log("replay-belief-svg");
    let dir = fresh_dir("replay-belief-svg", "beta");
    let svg = dir.join("beta.svg");
    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--mapper",
        "beta=0.9",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert!(
        drawn.contains("beta=0.9") && drawn.contains("β = 0.9"),
        "{drawn}"
    );
    // β = 0.9 accepts a corner earlier than the recorded 0.99 (v25 against v26), so the curve
    // ends earlier and differs.
    let by_run = std::fs::read_to_string(log.with_file_name("belief.svg")).unwrap();
    assert_eq!(curves(&drawn).len(), curves(&by_run).len());
    assert_ne!(curves(&drawn), curves(&by_run));
}

#[test]
fn the_log_is_never_drawn_over() {
    let log = corridor_log("replay-belief-svg");
    let before = std::fs::metadata(log).unwrap().len();
    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--svg",
        log.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("--svg"), "{}", text(&o).1);
    assert_eq!(std::fs::metadata(log).unwrap().len(), before);
}

#[test]
fn the_readable_part_of_a_cut_log_is_drawn_and_the_damage_reported() {
    let log = corridor_log("replay-belief-svg");
    let dir = fresh_dir("replay-belief-svg", "cut");
    let bytes = std::fs::read(log).unwrap();
    let cut = dir.join("cut.mcap");
    // Past the first hypothesis (v24 is made well after half the run).
    std::fs::write(&cut, &bytes[..bytes.len() * 19 / 20]).unwrap();
    for extra in [&[][..], &["--mapper", "beta=0.9"][..]] {
        let svg = dir.join("cut.svg");
        let _ = std::fs::remove_file(&svg);
        let mut args = vec![
            "replay",
            cut.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = cornerbot(&args);
        let err = text(&o).1;
        assert!(!o.status.success(), "{err}");
        assert!(
            err.contains("byte ") && err.contains("readable part"),
            "{err}"
        );
        let drawn = std::fs::read_to_string(&svg).unwrap();
        assert!(!curves(&drawn).is_empty(), "{extra:?}: {drawn}");
    }
}
