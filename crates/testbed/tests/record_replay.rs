//! Recording a physics run to MCAP and running the software again on the log: reproducible files,
//! an exact replay, a reported divergence when the software changes, re-evaluation of loop closing
//! with other parameters, and clean errors on damaged logs.
//!
//! Speed (replay vs the recording run, recorder overhead) is measured by the example
//! `cargo run --release -p cornerbot-testbed --example record_replay_speed`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use cornerbot_testbed::physics_run::{
    run_physics, run_physics_observed, EndReason, PhysicsRunParams, PhysicsRunResult,
};
use cornerbot_testbed::record::{RecordSetup, RunRecorder};
use cornerbot_testbed::replay::{
    apply_overrides, reevaluate, replay_log, Partial, ReplayLogError, ReplayOptions, ReplaySetup,
};
use cornerbot_testbed::runlog::{self, LogReader};
use cornerbot_testbed::scenario::Scenario;

fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/physics")
        .join(name)
}

/// The L-room to closure (≈ 24 000 frames, 470 s simulated).
fn params() -> PhysicsRunParams {
    PhysicsRunParams {
        max_laps: Some(5),
        ..PhysicsRunParams::default()
    }
}

fn record(name: &str, out: &Path) -> PhysicsRunResult {
    let path = scenario_path(name);
    let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let p = params();
    let setup = RecordSetup::for_scenario_file(
        &path,
        &s,
        &p,
        vec!["cornerbot".into(), "run".into(), name.into()],
    )
    .unwrap();
    let mut rec = RunRecorder::create(out, setup).unwrap();
    let r = run_physics_observed(&s, &p, &mut rec).unwrap();
    rec.finish().unwrap();
    r
}

fn tmp(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("record_replay-{name}"))
}

/// The recorded L-room log, made once for the tests that only read it.
fn l_room_log() -> &'static (PathBuf, PhysicsRunResult) {
    static LOG: OnceLock<(PathBuf, PhysicsRunResult)> = OnceLock::new();
    LOG.get_or_init(|| {
        let out = tmp("l-room.mcap");
        let r = record("w2-l-room.ron", &out);
        (out, r)
    })
}

#[test]
fn recording_does_not_change_the_run_and_is_reproducible() {
    let (log, recorded) = l_room_log();
    let s = Scenario::load(scenario_path("w2-l-room.ron")).unwrap();
    let plain = run_physics(&s, &params()).unwrap();
    assert_eq!(&plain, recorded, "the recorder changed the run");
    assert_eq!(recorded.end, EndReason::Closed);

    // Same scenario and seed again: a byte-identical file.
    let again = tmp("l-room-again.mcap");
    let r2 = record("w2-l-room.ron", &again);
    assert_eq!(&r2, recorded);
    let (a, b) = (std::fs::read(log).unwrap(), std::fs::read(&again).unwrap());
    assert_eq!(a.len(), b.len());
    assert!(a == b, "two recordings of the same run differ");

    // The log holds what a replay needs and what Foxglove shows.
    let reader = LogReader::open(log).unwrap();
    let meta = reader.run_metadata().unwrap();
    assert_eq!(meta.backend, "sim");
    assert_eq!(meta.seed, s.seed);
    assert!(meta.scenario.contains("w2-l-room.ron"), "scenario text");
    assert!(meta.robot.contains("wheels"), "robot text: {}", meta.robot);
    assert_eq!(meta.command_line[1], "run");
    assert_eq!(meta.software_version, env!("CARGO_PKG_VERSION"));
    let names: Vec<String> = reader.attachments().into_iter().map(|a| a.name).collect();
    assert_eq!(names.len(), 3, "scenario, robot, world: {names:?}");
    assert!(names[0].ends_with("w2-l-room.ron") && names[1].ends_with("paper.ron"));
    let count = |topic: &str| reader.channel(topic).map_or(0, |c| c.message_count);
    assert_eq!(count(runlog::topic::FRAMES), recorded.frames);
    assert_eq!(count(runlog::topic::COMMANDS), recorded.frames);
    // The Foxglove views every DEFAULT_VIEW_PERIOD-th frame, from the first.
    let period = u64::from(cornerbot_testbed::record::DEFAULT_VIEW_PERIOD);
    let views = recorded.frames.div_ceil(period);
    for topic in [
        runlog::topic::GROUND_TRUTH,
        runlog::topic::ODOM,
        runlog::topic::TF,
        "/scan/front",
    ] {
        assert_eq!(count(topic), views, "{topic}");
    }
    assert_eq!(count(runlog::topic::CORNERS), recorded.corners.len() as u64);
    assert_eq!(count(runlog::topic::SCENE_WALLS), 1);
    // A map update per mapper observation (every corner after v_0).
    assert_eq!(
        count(runlog::topic::SCENE_MAP),
        recorded.corners.len() as u64 - 1
    );
    assert!(count(runlog::topic::MAPPER) > recorded.corners.len() as u64);
    let setup = ReplaySetup::from_log(&reader).unwrap();
    let start = setup.mapper.unwrap();
    assert_eq!(Some(start.value.params.r_star), recorded.r_star);
    assert_eq!(start.value.params.odometry, recorded.mapper_model);
}

#[test]
fn replay_reproduces_the_run() {
    let (log, recorded) = l_room_log();
    let report = replay_log(log, &ReplayOptions::default()).unwrap();
    assert!(report.matches(), "{report}");
    assert_eq!(report.frames_replayed, recorded.frames);
    assert_eq!(report.commands.recorded, recorded.frames as usize);
    assert_eq!(report.commands.replayed, report.commands.recorded);
    assert_eq!(report.corners.replayed, recorded.corners.len());
    assert_eq!(report.mapper_events.replayed, report.mapper_events.recorded);
    assert!(report.mapper_events.recorded > 0);
}

#[test]
fn a_changed_behaviour_is_reported_as_a_divergence() {
    let (log, _) = l_room_log();
    let reader = LogReader::open(log).unwrap();
    let mut behavior = ReplaySetup::from_log(&reader).unwrap().behavior;
    behavior.speed *= 1.01;
    let options = ReplayOptions {
        behavior: Some(behavior),
        ..ReplayOptions::default()
    };
    let report = replay_log(log, &options).unwrap();
    let d = report.divergence.as_ref().expect("a divergence");
    assert_eq!(d.channel, runlog::topic::COMMANDS, "{d}");
    assert!(d.expected.is_some() && d.got.is_some() && d.expected != d.got);
    // The replay stops at the first difference.
    assert_eq!(report.frames_replayed as usize, d.index + 1, "{report}");
    let text = report.to_string();
    assert!(text.contains("/cornerbot/commands message"), "{text}");

    // A changed mapper shows on the mapper channel (commands are untouched by the mapper).
    let setup = ReplaySetup::from_log(&reader).unwrap();
    let mut mapper = setup.mapper.unwrap().value.params;
    mapper.alpha = 0.95;
    let report = replay_log(
        log,
        &ReplayOptions {
            mapper: Some(mapper),
            ..ReplayOptions::default()
        },
    )
    .unwrap();
    let d = report.divergence.expect("a mapper divergence");
    assert_eq!(d.channel, runlog::topic::MAPPER, "{d}");
}

#[test]
fn reevaluation_with_other_parameters() {
    let (log, recorded) = l_room_log();
    // With the recorded parameters, the recorded outcome comes back.
    let same = reevaluate(log, &[]).unwrap();
    assert_eq!(same.reevaluated, same.recorded, "{same}");
    let accepted = recorded.accepted.unwrap();
    assert_eq!(same.recorded.accepted_vertex, Some(accepted.vertex));
    assert_eq!(same.recorded.belief, Some(accepted.belief));
    assert_eq!(
        same.recorded.hypotheses.len() as u32,
        recorded.hypotheses_made
    );

    let stricter = reevaluate(log, &["beta=0.999".into(), "eta=renormalised".into()]).unwrap();
    assert_eq!(stricter.params.beta, 0.999);
    assert_eq!(stricter.params.eta, mapper::EtaWeighting::Renormalised);
    assert_eq!(stricter.recorded, same.recorded);
    // A stricter β accepts no earlier, and never below β.
    if let (Some(at), Some(b)) = (stricter.reevaluated.at_vertex, stricter.reevaluated.belief) {
        assert!(at >= accepted.at_vertex && b > 0.999, "{stricter}");
    }
    let text = stricter.to_string();
    assert!(
        text.contains("recorded: accepted") && text.contains("beta=0.999"),
        "{text}"
    );
    let json = serde_json::to_value(&stricter).unwrap();
    assert!(json["reevaluated"].is_object());
}

#[test]
fn overrides_are_parsed_and_checked() {
    let base = mapper::MapperParams::default();
    let p = apply_overrides(
        &base,
        &[
            "alpha=0.95".into(),
            "dof=n-minus-1".into(),
            "r*=0.75".into(),
            "max_frame=12".into(),
            "sigma_length=0.05".into(),
            "nth_lap.enabled=false".into(),
        ],
    )
    .unwrap();
    assert_eq!(p.alpha, 0.95);
    assert_eq!(p.dof, mapper::ChiSquareDof::NMinusOne);
    assert_eq!(p.r_star, 0.75);
    assert_eq!(p.max_frame, 12);
    assert_eq!(p.odometry.sigma_length, 0.05);
    assert!(!p.nth_lap.enabled);
    // An optional parameter the base leaves unset can be set, and unset again.
    assert_eq!(base.odometry.sigma_turn_floor_exterior, None);
    let e = apply_overrides(&base, &["sigma_turn_floor_exterior=0.2".into()]).unwrap();
    assert_eq!(e.odometry.sigma_turn_floor_exterior, Some(0.2));
    let e = apply_overrides(&e, &["odometry.sigma_turn_floor_exterior=null".into()]).unwrap();
    assert_eq!(e.odometry.sigma_turn_floor_exterior, None);
    assert!(apply_overrides(&base, &["sigma_turn_floor_exterior=-1".into()]).is_err());
    // A named variant sets η, dof and the b.p.a. reading; later keys still apply.
    let v = apply_overrides(
        &base,
        &["variant=renormalised-n-minus-1".into(), "dof=n".into()],
    )
    .unwrap();
    assert_eq!(v.eta, mapper::EtaWeighting::Renormalised);
    assert_eq!(v.dof, mapper::ChiSquareDof::N);
    let v = apply_overrides(&base, &["variant=printed-bpa".into()]).unwrap();
    assert_eq!(v.bpa, mapper::BpaReading::Printed);
    assert_eq!(
        apply_overrides(&base, &["bpa=printed".into()]).unwrap().bpa,
        mapper::BpaReading::Printed
    );
    for (bad, says) in [
        ("variant=bogus", "unknown variant"),
        ("beta=1.5", "beta"),
        ("gamma=1", "no mapper parameter `gamma`"),
        ("beta", "key=value"),
        ("eta=sideways", "sideways"),
        ("odometry=1", "group"),
    ] {
        let e = apply_overrides(&base, &[bad.into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{bad}: {e}");
    }
}

#[test]
fn damaged_logs_give_a_clean_error_with_the_offset() {
    let (log, recorded) = l_room_log();
    let bytes = std::fs::read(log).unwrap();
    // Cut in the middle of the data: the readable chunks are replayed, the error names the byte.
    let cut = tmp("l-room-truncated.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = replay_log(&cut, &ReplayOptions::default()).unwrap_err();
    let offset = e.offset().expect("an offset");
    assert!(offset <= (bytes.len() / 2) as u64, "{e}");
    let text = e.to_string();
    assert!(text.contains(&format!("{offset}")), "{text}");
    let ReplayLogError::Damaged { partial, .. } = e else {
        panic!("not a damage error: {text}")
    };
    let Partial::Replay(report) = partial else {
        panic!("not a replay report")
    };
    assert!(
        report.matches(),
        "the readable part replays exactly: {report}"
    );
    assert!(report.frames_replayed > 1000 && report.frames_replayed < recorded.frames);

    let e = reevaluate(&cut, &["beta=0.999".into()]).unwrap_err();
    assert!(matches!(e, ReplayLogError::Damaged { .. }), "{e}");

    // A corrupted byte in a chunk a replay reads (a third of the way through the frames): also
    // an error with the offset, never a panic.
    let reader = LogReader::open(log).unwrap();
    let frame = reader
        .frames()
        .nth(recorded.frames as usize / 3)
        .unwrap()
        .unwrap();
    let mut corrupt = bytes.clone();
    corrupt[frame.offset as usize + 40] ^= 0x5a;
    let bad = tmp("l-room-corrupt.mcap");
    std::fs::write(&bad, &corrupt).unwrap();
    let e = replay_log(&bad, &ReplayOptions::default()).unwrap_err();
    assert!(e.offset().is_some(), "{e}");
    // A replay reads only the project chunks; damage in a Foxglove view is found by a full read
    // (`inspect`).
    let scan = reader.messages_on(runlog::topic::ODOM).nth(100).unwrap();
    let mut corrupt = bytes.clone();
    corrupt[scan.offset as usize + 40] ^= 0x5a;
    let e = LogReader::from_bytes("view-corrupt.mcap", corrupt).unwrap_err();
    assert!(e.offset().is_some(), "{e}");

    // Only the end magic missing: every message is there, so nothing is cut from the replay.
    let no_magic = tmp("l-room-no-magic.mcap");
    std::fs::write(&no_magic, &bytes[..bytes.len() - 8]).unwrap();
    let e = replay_log(&no_magic, &ReplayOptions::default()).unwrap_err();
    let ReplayLogError::Damaged {
        partial: Partial::Replay(report),
        ..
    } = &e
    else {
        panic!("not a damaged replay: {e}")
    };
    assert!(report.matches(), "{report}");
    assert_eq!(report.frames_replayed, recorded.frames, "{report}");

    // Far too short, and not a log at all. Cut before the run's setup, the error is the damage
    // (with its offset), and it names the file once.
    for (name, data) in [("short", &bytes[..20]), ("text", b"hello world".as_slice())] {
        let p = tmp(&format!("l-room-{name}.mcap"));
        std::fs::write(&p, data).unwrap();
        let e = replay_log(&p, &ReplayOptions::default()).unwrap_err();
        let text = e.to_string();
        assert_eq!(text.matches(&*p.display().to_string()).count(), 1, "{text}");
        if name == "short" {
            assert!(
                e.offset().is_some() && !text.contains("not in the file"),
                "{text}"
            );
        }
        let e = reevaluate(&p, &[]).unwrap_err();
        assert!(!e.to_string().is_empty());
    }
    let missing = tmp("no-such-log.mcap");
    let e = replay_log(&missing, &ReplayOptions::default()).unwrap_err();
    assert!(matches!(e, ReplayLogError::Open(_)), "{e}");
}
