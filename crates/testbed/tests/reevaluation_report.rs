//! What a re-evaluation report says when it cannot score, and the names `--mapper` takes: a log
//! without the true corners says it is not scored (before, it said nothing of scoring); a bad key
//! lists `variant` among the known ones; a bad variant name is a typed error.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;

use testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::replay::{reevaluate, ReplayLogError};
use testbed::scenario::Scenario;
use testbed::variant::UnknownVariant;
use testbed::Variant;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Removes the log, whatever happens.
struct Remove(PathBuf);

impl Drop for Remove {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn a_log_without_true_corners_says_it_is_not_scored() {
    let file = root().join("scenarios/physics/w1-room.ron");
    let s = Scenario::load(&file).unwrap();
    let p = PhysicsRunParams::default();
    let log = Remove(std::env::temp_dir().join(format!(
        "cornerbot-reevaluation-report-{}.mcap",
        std::process::id()
    )));
    // Recorded from code without `record_corner_truth`, as a board run or an older log is.
    let setup = RecordSetup::for_scenario_file(&file, &s, &p, vec!["test".into()]).unwrap();
    let mut rec = RunRecorder::create(&log.0, setup).unwrap();
    run_physics_observed(&s, &p, &mut rec).unwrap();
    rec.finish().unwrap();
    let report = reevaluate(&log.0, &["beta=0.9".into()]).unwrap();
    assert_eq!(report.recorded_outcome, None);
    let text = report.to_string();
    assert!(
        text.contains(
            "not scored: the log holds no true corners (metadata record cornerbot.corner_truth"
        ),
        "{text}"
    );
    assert!(!text.contains("scored against"), "{text}");

    let err = reevaluate(&log.0, &["bogus=1".into()]).unwrap_err();
    assert!(matches!(err, ReplayLogError::Override { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("known: alpha, beta, bpa, dof, eta"), "{text}");
    assert!(text.contains(", r_star, variant"), "{text}");
}

#[test]
fn a_variant_name_parses_or_is_a_typed_error() {
    assert_eq!("printed-bpa".parse::<Variant>(), Ok(Variant::PrintedBpa));
    // As the JSON outputs spell it.
    assert_eq!(Variant::parse("n-minus-one"), Ok(Variant::NMinusOne));
    let err: UnknownVariant = "papr".parse::<Variant>().unwrap_err();
    assert_eq!(err.given, "papr");
    assert_eq!(
        err.to_string(),
        "unknown variant \"papr\"; expected one of paper, renormalised, n-minus-1, \
         renormalised-n-minus-1, printed-bpa, printed-bpa-n-minus-1"
    );
}
