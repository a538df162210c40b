//! Scale QA: a scenario whose limits would mean hours of work, a log of terabytes, or no work
//! at all (a run that ends at its first frame) is refused at its place in the file, and
//! every bundled scenario stays within the bounds; `replay --mapper` (`reevaluate`) reads only
//! the chunks that hold corner and mapper messages, not every frame of a multi-GB log.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use testbed::scenario::Scenario;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const ORIGIN: &str = "scenarios/physics/w1-room.ron";

/// The bundled w1-room scenario with its `limits` and `physics` lines replaced.
fn w1(limits: &str, physics: &str) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(root().join(ORIGIN)).unwrap();
    let limits_line = "limits: (max_time_s: 1000.0, max_laps: 10),";
    let physics_line = "physics: (physics_hz: 100, frame_period_us: 20000),";
    assert!(text.contains(limits_line) && text.contains(physics_line));
    let text = text
        .replacen(limits_line, limits, 1)
        .replacen(physics_line, physics, 1);
    Scenario::from_ron_str(&text, ORIGIN, &root().join("scenarios/physics"))
        .map_err(|e| e.to_string())
}

/// Line of `needle` in the bundled w1-room scenario.
fn line_of(needle: &str) -> usize {
    let text = std::fs::read_to_string(root().join(ORIGIN)).unwrap();
    1 + text.lines().position(|l| l.contains(needle)).unwrap()
}

const DEFAULT_PHYSICS: &str = "physics: (physics_hz: 100, frame_period_us: 20000),";

#[test]
fn a_time_limit_typo_that_would_fill_the_disk_is_refused_at_max_time_s() {
    // 6400 written 6400000: 3.2·10^8 frames, a log of about 250 GB. Accepted before, and run
    // for hours when the robot never completes its laps.
    let e = w1(
        "limits: (max_time_s: 6400000.0, max_laps: 10),",
        DEFAULT_PHYSICS,
    )
    .unwrap_err();
    let at = format!("{ORIGIN}:{}:", line_of("limits:"));
    assert!(e.starts_with(&at), "{e}\n  expected the place {at}");
    assert!(
        e.contains("limits.max_time_s")
            && e.contains("320000000 sensor frames")
            && e.contains("about 250 GB")
            && e.contains("at most 50000000"),
        "{e}"
    );
    // 10^9 s, the brief's example of an absurd limit.
    let e = w1("limits: (max_time_s: 1e9),", DEFAULT_PHYSICS).unwrap_err();
    assert!(
        e.contains("limits.max_time_s") && e.contains("sensor frames"),
        "{e}"
    );
    // 10^6 s at the default rate is the bound itself, and allowed.
    assert!(w1("limits: (max_time_s: 1000000.0),", DEFAULT_PHYSICS).is_ok());
}

#[test]
fn frames_every_microsecond_are_refused_at_frame_period_us() {
    // 1 µs frames at 1 MHz physics: 10 s simulated wrote a 7.2 GB log; the default 600 s
    // would have written ~430 GB. The board cannot send frames faster than every 1 ms.
    let e = w1(
        "limits: (max_time_s: 10.0),",
        "physics: (physics_hz: 1000000, frame_period_us: 1),",
    )
    .unwrap_err();
    let at = format!("{ORIGIN}:{}:", line_of("physics:"));
    assert!(e.starts_with(&at), "{e}\n  expected the place {at}");
    assert!(
        e.contains("physics.frame_period_us") && e.contains("1000…255000 µs"),
        "{e}"
    );
    // 1 ms frames are fine.
    assert!(w1(
        "limits: (max_time_s: 10.0),",
        "physics: (physics_hz: 1000, frame_period_us: 1000),"
    )
    .is_ok());
}

#[test]
fn a_run_that_would_never_see_a_frame_is_refused() {
    // A frame every 4295 s: the run "ended by TimeLimit" at 0.0 s with no frame at all, and
    // said nothing else.
    let e = w1(
        "limits: (max_time_s: 600.0),",
        "physics: (physics_hz: 100, frame_period_us: 4294960000),",
    )
    .unwrap_err();
    assert!(e.contains("physics.frame_period_us"), "{e}");
    // A time limit shorter than the first frame.
    let e = w1("limits: (max_time_s: 0.01),", DEFAULT_PHYSICS).unwrap_err();
    let at = format!("{ORIGIN}:{}:", line_of("limits:"));
    assert!(e.starts_with(&at), "{e}\n  expected the place {at}");
    assert!(
        e.contains("limits.max_time_s") && e.contains("end at its first frame"),
        "{e}"
    );
}

#[test]
fn a_finer_physics_step_is_bounded_by_its_steps() {
    // 1 MHz physics: 10^3 s is 10^9 steps (the bound), 10^4 s ten times too many.
    assert!(w1(
        "limits: (max_time_s: 1000.0),",
        "physics: (physics_hz: 1000000, frame_period_us: 20000),"
    )
    .is_ok());
    let e = w1(
        "limits: (max_time_s: 10000.0),",
        "physics: (physics_hz: 1000000, frame_period_us: 20000),",
    )
    .unwrap_err();
    assert!(
        e.contains("limits.max_time_s") && e.contains("10000000000 physics steps"),
        "{e}"
    );
}

#[test]
fn every_bundled_scenario_is_within_the_bounds() {
    let mut n = 0;
    for dir in ["scenarios/physics", "scenarios/studies"] {
        let mut stack = vec![root().join(dir)];
        while let Some(d) = stack.pop() {
            for entry in std::fs::read_dir(&d).unwrap() {
                let p = entry.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "ron")
                    && std::fs::read_to_string(&p).unwrap().contains("Scenario(")
                {
                    Scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                    n += 1;
                }
            }
        }
    }
    assert!(n >= 8, "only {n} scenarios found");
}

#[test]
fn reevaluation_reads_only_the_chunks_with_corner_and_mapper_messages() {
    use testbed::physics_run::{run_physics_observed, PhysicsRunParams};
    use testbed::record::{RecordSetup, RunRecorder};
    use testbed::replay::reevaluate;
    use testbed::runlog::LogReader;

    // The L-room to closure, recorded.
    let path = root().join("scenarios/physics/w2-l-room.ron");
    let s = Scenario::load(&path).unwrap();
    let p = PhysicsRunParams {
        max_laps: Some(5),
        ..PhysicsRunParams::default()
    };
    let setup = RecordSetup::for_scenario_file(&path, &s, &p, vec!["cornerbot".into()]).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let log = dir.join("scale_qa-l-room.mcap");
    let mut rec = RunRecorder::create(&log, setup).unwrap();
    run_physics_observed(&s, &p, &mut rec).unwrap();
    rec.finish().unwrap();
    let whole = reevaluate(&log, &["beta=0.999".into()]).unwrap();

    // A frame at least 3 s (three flush periods, so three chunks) from every corner and mapper
    // message: its chunk holds neither. Before, the reevaluation read every project chunk —
    // the frames and commands of the whole run, 875 MB of memory for a 1.9 GB log — and so
    // failed on damage there, in messages it never uses.
    let reader = LogReader::open(&log).unwrap();
    let busy: Vec<u64> = reader
        .messages_on(testbed::runlog::topic::CORNERS)
        .chain(reader.messages_on(testbed::runlog::topic::MAPPER))
        .map(|m| m.log_time_ns)
        .collect();
    let far = reader
        .frames()
        .map(Result::unwrap)
        .find(|f| {
            busy.iter()
                .all(|&t| t.abs_diff(f.log_time_ns) > 3_000_000_000)
        })
        .expect("a frame far from every corner");
    let mut bytes = std::fs::read(&log).unwrap();
    bytes[far.offset as usize + 40] ^= 0x5a;
    let damaged = dir.join("scale_qa-l-room-frame-damaged.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    assert!(LogReader::open(&damaged).is_err(), "the damage is real");

    let got = reevaluate(&damaged, &["beta=0.999".into()])
        .unwrap_or_else(|e| panic!("reevaluation read a frames-only chunk: {e}"));
    assert_eq!(got.corners, whole.corners);
    assert_eq!(got.recorded, whole.recorded);
    assert_eq!(got.reevaluated, whole.reevaluated);
    assert!(got.corners > 5, "{got}");
}

#[test]
fn a_long_run_keeps_its_whole_trajectory_thinned_to_the_cap() {
    use testbed::physics_run::{run_physics, PhysicsRunParams};
    use testbed::scored_run::MAX_TRAJECTORY_SAMPLES;
    // 10 050 s that never close (no hypothesis is ever made at α = 1e-7): 100 500 samples at
    // 10 Hz, past the cap. Before the cap the trajectory grew by 10 samples every simulated
    // second (640 MB of result.json for 2·10^5 s).
    let text = std::fs::read_to_string(root().join(ORIGIN)).unwrap();
    let text = text.replacen(
        "limits: (max_time_s: 1000.0, max_laps: 10),",
        "limits: (max_time_s: 10050.0),\n    mapper: (alpha: 0.0000001),",
        1,
    );
    let s = Scenario::from_ron_str(&text, ORIGIN, &root().join("scenarios/physics")).unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    let t: Vec<f64> = r.trajectory.iter().map(|p| p.t).collect();
    assert!(r.time_s > 10_049.0, "ended at {} s, {:?}", r.time_s, r.end);
    assert!(t.len() <= MAX_TRAJECTORY_SAMPLES, "{} samples", t.len());
    // Thinned once: every 0.2 s from the start to the end, none missing (a sample is the first
    // frame at or after its time, and frames come every 0.02 s).
    assert_eq!(t[0], 0.0);
    assert!(
        r.time_s - t[t.len() - 1] < 0.2 + 1e-6,
        "last at {}",
        t[t.len() - 1]
    );
    for w in t.windows(2) {
        assert!(
            (w[1] - w[0] - 0.2).abs() < 0.021,
            "gap {} .. {}",
            w[0],
            w[1]
        );
    }
    assert!(t.len() > 50_000, "{} samples", t.len());
}
