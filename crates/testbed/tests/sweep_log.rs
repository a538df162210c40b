//! A physics sweep that records its runs ([`testbed::sweep_log`]) from code: the logs are named
//! after their runs, two runs can never share a file, and a config that names the wrong number
//! of scenario files is refused before any run.

use cornerbot_testbed as testbed;
use std::path::{Path, PathBuf};

use testbed::physics_run::PhysicsRunParams;
use testbed::physics_sweep::{run_physics_sweep, PhysicsSweepConfig, PhysicsSweepError};
use testbed::runlog::Compression;
use testbed::scenario::Scenario;
use testbed::sweep_log::{file_part, SweepLogs};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn room() -> (PathBuf, Scenario) {
    let file = root().join("scenarios/physics/w1-room.ron");
    let s = Scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    (file, s)
}

fn config(dir: &Path, names: &[&str], files: usize) -> PhysicsSweepConfig {
    let (file, s) = room();
    PhysicsSweepConfig {
        scenarios: names
            .iter()
            .map(|n| Scenario {
                name: (*n).to_owned(),
                ..s.clone()
            })
            .collect(),
        noises: vec![sim::physics::NoiseProfile::from_name("paper:8")
            .unwrap()
            .into()],
        runs: 1,
        seed: 1,
        params: PhysicsRunParams {
            max_laps: Some(1),
            ..PhysicsRunParams::default()
        },
        logs: Some(SweepLogs {
            dir: dir.to_owned(),
            scenario_files: vec![file; files],
            compression: Compression::None,
            command_line: vec!["test".into()],
        }),
        variants: Vec::new(),
    }
}

#[test]
fn log_names_keep_only_what_a_file_name_can_hold() {
    assert_eq!(file_part("paper:8"), "paper-8");
    assert_eq!(file_part("w5 corridor/loop"), "w5-corridor-loop");
    assert_eq!(file_part("room_2.5+x"), "room-2.5+x");
    let logs = SweepLogs {
        dir: "d".into(),
        scenario_files: Vec::new(),
        compression: Compression::None,
        command_line: Vec::new(),
    };
    // Run numbers are padded to the largest one, so that the files sort in run order.
    assert_eq!(
        logs.path("w1", "ideal", 3, 10),
        Path::new("d/w1_ideal_run03.mcap")
    );
    assert_eq!(
        logs.path("w1", "ideal", 7, 1000),
        Path::new("d/w1_ideal_run007.mcap")
    );
}

#[test]
fn two_runs_never_share_a_log() {
    let dir = std::env::temp_dir().join(format!("cornerbot-sweep-log-{}", std::process::id()));
    // Names that differ only where a file name replaces characters.
    let err = run_physics_sweep(&config(&dir, &["room:1", "room/1"], 2), &|| {}).unwrap_err();
    assert!(
        matches!(&err, PhysicsSweepError::LogClash(p) if p.ends_with("room-1_paper-8_run00.mcap")),
        "{err}"
    );
    let err = run_physics_sweep(&config(&dir, &["a", "b"], 1), &|| {}).unwrap_err();
    assert!(
        matches!(
            err,
            PhysicsSweepError::LogFiles {
                files: 1,
                scenarios: 2
            }
        ),
        "{err}"
    );
    // Refused before any run: nothing was written.
    assert!(!dir.exists());
}

#[test]
fn a_failed_log_is_the_sweeps_error_naming_the_file() {
    // The folder does not exist (the command line makes it; code must).
    let dir = std::env::temp_dir().join(format!(
        "cornerbot-sweep-log-missing-{}/logs",
        std::process::id()
    ));
    let err = run_physics_sweep(&config(&dir, &["room"], 1), &|| {}).unwrap_err();
    assert!(
        matches!(&err, PhysicsSweepError::Log { path, .. } if path.ends_with("room_paper-8_run00.mcap")),
        "{err}"
    );
    assert!(err.to_string().contains("room_paper-8_run00.mcap"), "{err}");
    assert!(!dir.exists());
}
