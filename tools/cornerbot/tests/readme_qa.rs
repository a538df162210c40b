//! README claims checked as a new user reads them: `virtual-board SCENARIO` takes a bundled
//! scenario's name as `run` does, and a replay's first difference shows the replayed command as
//! the recorded one is written (so equal wheels print equal).

mod common;

use common::{cornerbot, corridor_log, text};
use serde_json::Value;

/// `cornerbot virtual-board w2-l-room` (a bundled name, as README's `SCENARIO` is for `run`)
/// serves its pseudo-terminal instead of failing to read a file `w2-l-room`.
#[cfg(unix)]
#[test]
fn virtual_board_takes_a_bundled_scenario_name() {
    let o = cornerbot(&[
        "virtual-board",
        "w2-l-room",
        "--lock-step",
        "--time-limit",
        "0.5",
        "--host-gone",
        "0.5",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.trim().starts_with("/dev/"), "{out}");
    assert!(err.contains("scenario w2-l-room"), "{err}");

    // A name that is neither a file nor a bundled scenario is still a clear error.
    let o = cornerbot(&["virtual-board", "no-such-scenario", "--time-limit", "0.5"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("no-such-scenario"), "{err}");
}

/// The f32 shortest round-trip text of `v` (a JSON number holding an f32's value).
fn f32_text(v: &Value) -> String {
    serde_json::to_string(&(v.as_f64().unwrap() as f32)).unwrap()
}

/// A replay whose behaviour differs reports the first differing command; its `got` wheels are
/// written as the recorder writes f32s, as `expected`'s are, so a wheel that is the same prints
/// the same (it printed `0.5990206599235535` against the recorded `0.59902066`).
#[test]
fn a_divergence_prints_replayed_wheels_as_recorded_ones() {
    use testbed::replay::{replay_log, ReplayOptions, ReplaySetup};
    let log = corridor_log("readme_qa");
    let reader = testbed::runlog::LogReader::open(log).unwrap();
    let mut behavior = ReplaySetup::from_log(&reader).unwrap().behavior;
    behavior.speed *= 1.01;
    let options = ReplayOptions {
        behavior: Some(behavior),
        ..ReplayOptions::default()
    };
    let report = replay_log(log, &options).unwrap();
    let d = report.divergence.as_ref().expect("a divergence");
    assert_eq!(d.channel, "/cornerbot/commands", "{d}");
    let got = d.got.as_ref().unwrap();
    let expected = d.expected.as_ref().unwrap();
    for (g, e) in got["wheels"]
        .as_array()
        .unwrap()
        .iter()
        .zip(expected["wheels"].as_array().unwrap())
    {
        assert_eq!(g.to_string(), f32_text(g), "got {got}");
        assert_eq!(e.to_string(), f32_text(e), "expected {expected}");
    }
    // The text names both messages in that form too.
    let shown = d.to_string();
    assert!(shown.contains(&format!("got {got}")), "{shown}");
}
