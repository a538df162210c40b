//! Part files as a cluster leaves them: a part file that was edited by hand is refused with the
//! place (line and column) of what is wrong, for every kind of part, and reading a good part
//! gives exactly what was written.

use cornerbot_testbed as testbed;
use std::path::PathBuf;

use testbed::ideal_run::RunLimits;
use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::PhysicsSweepConfig;
use testbed::scenario::Scenario;
use testbed::shard::{run_physics_sweep_shard, run_sweep_shard, Part, Shard};
use testbed::sweep::{RStar, SweepConfig};
use testbed::{world_files, MapperParams, Variant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Shard 1/2 of a 2-world × 2-σ × 2-run idealised sweep, as its part file's text.
fn sweep_part() -> String {
    let paper = root().join("scenarios/paper");
    let files =
        world_files::expand(&[PathBuf::from("w1"), PathBuf::from("w7-comb")], &paper).unwrap();
    let cfg = SweepConfig {
        worlds: world_files::load(&files).unwrap(),
        sigmas: vec![4.0, 12.0],
        runs: 2,
        seed: 5,
        variants: vec![Variant::Paper],
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        turn_scale: 1.0,
        limits: RunLimits::default(),
    };
    let part = run_sweep_shard(&cfg, Shard::new(1, 2).unwrap(), &|| {}).unwrap();
    serde_json::to_string_pretty(&Part::Sweep(part)).unwrap()
}

/// Shard 0/2 of two one-lap physics runs of w1-room, as a `physics_sweep` and a `compare` part.
fn physics_parts() -> [String; 2] {
    let scenario = Scenario::load(root().join("scenarios/physics/w1-room.ron")).unwrap();
    let cfg = PhysicsSweepConfig {
        scenarios: vec![scenario],
        noises: vec![sim::physics::NoiseProfile::from_name("ideal")
            .unwrap()
            .into()],
        runs: 2,
        seed: 3,
        params: PhysicsRunParams {
            max_laps: Some(1),
            trajectory_hz: 1.0,
            ..PhysicsRunParams::default()
        },
        logs: None,
        variants: Vec::new(),
    };
    let part = run_physics_sweep_shard(&cfg, Shard::new(0, 2).unwrap(), &|| {}).unwrap();
    [
        serde_json::to_string_pretty(&Part::PhysicsSweep(part.clone())).unwrap(),
        serde_json::to_string_pretty(&Part::Compare(part)).unwrap(),
    ]
}

/// `text` with the first `from` after `after` replaced by `to`.
fn edit(text: &str, after: &str, from: &str, to: &str) -> String {
    let start = text
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} not in the part"));
    let at = start + text[start..].find(from).unwrap();
    format!("{}{to}{}", &text[..at], &text[at + from.len()..])
}

/// The line (1-based) of the first `from` after `after` in `text`.
fn line_of(text: &str, after: &str, from: &str) -> usize {
    let start = text.find(after).unwrap();
    let at = start + text[start..].find(from).unwrap();
    text[..at].lines().count()
}

#[test]
fn a_good_part_reads_back_as_written() {
    let [physics, compare] = physics_parts();
    for text in [sweep_part(), physics, compare] {
        let read = Part::from_json(&text).unwrap();
        assert_eq!(serde_json::to_string_pretty(&read).unwrap(), text);
        assert_eq!(read, serde_json::from_str::<Part>(&text).unwrap());
    }
}

#[test]
fn a_hand_edited_part_is_refused_with_its_line_and_column() {
    let sweep = sweep_part();
    let [physics, compare] = physics_parts();
    // (part, text after which to edit, what, into what, what the error says)
    let cases = [
        (
            &sweep,
            "\"runs\": [",
            "\"correct\"",
            "\"great\"",
            "unknown variant `great`",
        ),
        (
            &sweep,
            "\"runs\": [",
            "\"steps\": ",
            "\"steps\": -",
            "expected u32",
        ),
        (
            &sweep,
            "\"runs\": [",
            "\"entropy_bits\": ",
            "\"entropy_bits\": null, \"x\": ",
            "expected f64",
        ),
        (
            &sweep,
            "\"header\"",
            "\"seed\": ",
            "\"seed\": -",
            "expected u64",
        ),
        (
            &sweep,
            "\"shard\"",
            "\"index\"",
            "\"extra\": 1, \"index\"",
            "unknown field `extra`",
        ),
        (
            &physics,
            "\"runs\": [",
            "\"end\": \"",
            "\"end\": \"x",
            "unknown variant `x",
        ),
        (
            &physics,
            "\"runs\": [",
            "\"laps\": ",
            "\"laps\": \"many\", \"x\": ",
            "expected f64",
        ),
        (
            &compare,
            "\"detection\"",
            "\"recall\": ",
            "\"recall\": true, \"x\": ",
            "expected f64",
        ),
    ];
    for (text, after, from, to, says) in cases {
        let edited = edit(text, after, from, to);
        let err = Part::from_json(&edited).unwrap_err();
        let line = line_of(&edited, after, to);
        assert_eq!(
            err.line(),
            line,
            "{from} → {to}: the error is on line {line}, it says {err}"
        );
        assert!(err.column() > 0, "{err}");
        assert!(err.to_string().contains(says), "{err}");
        assert!(err.to_string().contains(&format!("line {line}")), "{err}");
    }
    // A truncated part (a write cut short) and one without its `kind` say where too.
    let cut = &sweep[..sweep.len() / 2];
    let err = Part::from_json(cut).unwrap_err();
    assert!(err.is_eof() && err.line() > 1, "{err}");
    let err = Part::from_json(&sweep.replacen("\"kind\"", "\"kinds\"", 1)).unwrap_err();
    assert!(err.to_string().contains("missing field `kind`"), "{err}");
    assert!(err.line() > 1, "{err}");
}
