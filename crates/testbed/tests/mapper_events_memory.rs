//! A long run that never closes its loop records many mapper events (every hypothesis, every
//! evidence b.p.a., every belief); `replay` and `replay --mapper` of its log must hold them
//! about at their size in the log, whole or cut. Held decoded as `serde_json::Value`s they took
//! about 12 times that: 0.7 GB for a 4 h, 611 MB log of the room recorded with β = 0.9999999.

#[path = "../../runlog/tests/common/counting_alloc.rs"]
mod counting_alloc;

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;

use testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::replay::{reevaluate, replay_log, ReplayLogError, ReplayOptions};
use testbed::runlog::LogReader;
use testbed::scenario::Scenario;

#[global_allocator]
static ALLOC: counting_alloc::Counting = counting_alloc::Counting;

/// Removes the test's files, whatever happens.
struct Files(Vec<PathBuf>);

impl Drop for Files {
    fn drop(&mut self) {
        for p in &self.0 {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_mapper_events_of_a_long_log_are_held_at_about_their_size() {
    let origin = "scenarios/physics/w1-room.ron";
    let text = std::fs::read_to_string(root().join(origin)).unwrap();
    // β so high that nothing is accepted: the run goes on to its time limit, making hypotheses
    // and evidence all the way.
    let text = text.replacen(
        "limits: (max_time_s: 1000.0, max_laps: 10),",
        "limits: (max_time_s: 1500.0, max_laps: 1000),\n    mapper: (beta: 0.9999999),",
        1,
    );
    let s = Scenario::from_ron_str(&text, origin, &root().join("scenarios/physics")).unwrap();
    let p = PhysicsRunParams::default();
    let dir = std::env::temp_dir();
    let tag = std::process::id();
    let log = dir.join(format!("cornerbot-mapper-events-memory-{tag}.mcap"));
    let cut = dir.join(format!("cornerbot-mapper-events-memory-{tag}-cut.mcap"));
    let _files = Files(vec![log.clone(), cut.clone()]);
    let setup =
        RecordSetup::for_scenario_file(&root().join(origin), &s, &p, vec!["test".into()]).unwrap();
    let mut rec = RunRecorder::create(&log, setup).unwrap();
    let run = run_physics_observed(&s, &p, &mut rec).unwrap();
    rec.finish().unwrap();
    assert!(run.accepted.is_none(), "the run must not close its loop");

    let events: usize = {
        let reader =
            LogReader::open_channels(&log, |t| t == testbed::runlog::topic::MAPPER).unwrap();
        reader
            .log
            .payloads(testbed::runlog::topic::MAPPER, None)
            .unwrap()
            .iter()
            .map(|m| m.value.len())
            .sum()
    };
    assert!(events > 3_000_000, "only {events} bytes of mapper events");
    let bytes = std::fs::read(&log).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() * 9 / 10]).unwrap();
    drop(bytes);

    let (r, replay) = counting_alloc::peak_of(|| replay_log(&log, &ReplayOptions::default()));
    assert!(r.unwrap().matches());
    let (r, reevaluation) = counting_alloc::peak_of(|| reevaluate(&log, &["beta=0.99".into()]));
    r.unwrap();
    let (r, cut_replay) = counting_alloc::peak_of(|| replay_log(&cut, &ReplayOptions::default()));
    assert!(matches!(r, Err(ReplayLogError::Damaged { .. })));
    let (r, cut_reevaluation) = counting_alloc::peak_of(|| reevaluate(&cut, &["beta=0.99".into()]));
    assert!(matches!(r, Err(ReplayLogError::Damaged { .. })));

    let mb = |b: usize| b as f64 / 1e6;
    let report = format!(
        "mapper events {:.1} MB; peak heap: replay {:.1} MB, reevaluate {:.1} MB, cut replay \
         {:.1} MB, cut reevaluate {:.1} MB",
        mb(events),
        mb(replay),
        mb(reevaluation),
        mb(cut_replay),
        mb(cut_reevaluation)
    );
    eprintln!("{report}");
    for peak in [replay, reevaluation, cut_replay, cut_reevaluation] {
        assert!(peak < 3 * events, "{report}");
    }
}
