//! The testbed as a library, as a researcher's own program uses it: a Fig. 3 sweep from code
//! with typed results (and typed errors where the command line would have refused the
//! configuration), and a back end of one's own recorded to a log that replays.

#[path = "../examples/scripted_robot.rs"]
#[allow(dead_code)] // the example's `main`
mod scripted_robot;

use std::path::PathBuf;

use cornerbot_testbed::hal::RobotSpec;
use cornerbot_testbed::ideal_run::RunLimits;
use cornerbot_testbed::record::{RecordSetup, RecordSetupError, RunRecorder};
use cornerbot_testbed::replay::{reevaluate, replay_log, ReplayLogError, ReplayOptions};
use cornerbot_testbed::robot_run::{run_robot, RobotRunParams, RunEnd};
use cornerbot_testbed::sweep::{run_sweep, RStar, SweepConfig, SweepResult, MAX_TOTAL_RUNS};
use cornerbot_testbed::{world_files, MapperParams, TestbedError, Variant};
use scripted_robot::{ScriptedRobot, ROOM, START};

fn paper_worlds() -> Vec<cornerbot_testbed::sweep::SweepWorld> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper");
    world_files::load(&world_files::expand(std::slice::from_ref(&dir), &dir).unwrap()).unwrap()
}

/// A folder of the test's own, removed when the test ends (passed or not).
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!(
            "cornerbot-library-use-{name}-{}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn fig3_is_the_command_lines_sweep() {
    let worlds = paper_worlds();
    let names: Vec<String> = worlds.iter().map(|w| w.name.clone()).collect();
    let c = SweepConfig::fig3(worlds);
    assert_eq!(c.sigmas, [4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0]);
    assert_eq!((c.runs, c.seed, c.turn_scale), (10, 1, 1.0));
    assert_eq!(c.variants, [Variant::Paper]);
    assert_eq!(c.base_params, MapperParams::default());
    assert_eq!(c.r_star, RStar::FromWorld { fraction: 0.5 });
    assert_eq!(c.limits, RunLimits { max_laps: 10 });
    assert_eq!(c.total_runs(), 490);
    assert_eq!(c.worlds.len(), 7, "{names:?}");
}

/// A small sweep from code: typed cells in table order, and a result that survives JSON.
#[test]
fn a_sweep_from_code_gives_typed_cells() {
    let config = SweepConfig {
        sigmas: vec![4.0, 12.0],
        runs: 3,
        ..SweepConfig::fig3(paper_worlds())
    };
    let result = run_sweep(&config, &|| {}).unwrap();
    assert_eq!(result.cells.len(), 7 * 2);
    assert_eq!(result.worlds[0], "w1-room");
    let first = &result.cells[0];
    assert_eq!(
        (first.world.as_str(), first.sigma_percent),
        ("w1-room", 4.0)
    );
    assert!(result.cells.iter().all(|c| c.counts.total() == 3));
    let all = result.variant_totals[0].counts;
    assert_eq!(all.total(), 42);
    assert!(all.correct >= 30, "{all:?}");
    let json = serde_json::to_string(&result).unwrap();
    let back: SweepResult = serde_json::from_str(&json).unwrap();
    assert_eq!(back, result);
}

/// Before: `run_sweep` allocated the whole job list first, so a run count the command line
/// refuses aborted the researcher's program (allocation failure) instead of returning an error.
#[test]
fn too_many_runs_is_a_typed_error() {
    let config = SweepConfig {
        runs: u32::MAX,
        ..SweepConfig::fig3(paper_worlds())
    };
    match run_sweep(&config, &|| {}) {
        Err(e @ TestbedError::TooManyRuns(n)) => {
            assert_eq!(n, 49 * u64::from(u32::MAX));
            assert!(e.to_string().contains(&MAX_TOTAL_RUNS.to_string()), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

/// Before: two worlds of one name ran with the same seeds, giving two identical, indistinguishable
/// columns (the command line refuses them, and so did a physics sweep's library call).
#[test]
fn two_worlds_of_one_name_are_refused() {
    let mut worlds = paper_worlds();
    worlds.truncate(1);
    worlds.push(worlds[0].clone());
    let twice = SweepConfig {
        sigmas: vec![8.0],
        runs: 1,
        ..SweepConfig::fig3(worlds)
    };
    match run_sweep(&twice, &|| {}) {
        Err(e @ TestbedError::DuplicateWorld(_)) => {
            assert!(e.to_string().contains("`w1-room`"), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

/// Before: the library ran a sweep with a lap limit of 0 (the command line refuses it): every run
/// ended before its first corner and was scored "correct never made".
#[test]
fn a_lap_limit_of_0_is_refused() {
    let no_laps = SweepConfig {
        sigmas: vec![8.0],
        runs: 1,
        limits: RunLimits { max_laps: 0 },
        ..SweepConfig::fig3(paper_worlds())
    };
    match run_sweep(&no_laps, &|| {}) {
        Err(e @ TestbedError::EmptySweep(_)) => assert!(e.to_string().contains("0 laps"), "{e}"),
        other => panic!("{other:?}"),
    }
}

/// A back end of one's own (the scripted robot of `examples/scripted_robot.rs`) with a robot
/// description made in code, recorded with `RunRecorder`: the log replays to the same commands,
/// corners and mapper events, and re-evaluates. Before: `RecordSetup` could only be made from a
/// robot file, and a setup written by hand without the description's text gave a log whose replay
/// failed with a RON syntax error at 1:1.
#[test]
fn an_own_back_end_records_a_log_that_replays() {
    let dir = TempDir::new("own-backend");
    let log = dir.0.join("own.mcap");
    let spec = RobotSpec {
        name: "my-robot".into(),
        ..RobotSpec::paper()
    };
    let params = RobotRunParams::default();
    let setup = RecordSetup::for_robot_spec("my-sim", &spec, &params.behavior, vec![]).unwrap();
    assert_eq!(setup.metadata.backend, "my-sim");
    let mut recorder = RunRecorder::create(&log, setup).unwrap();
    let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, 300.0);
    let result = run_robot(&mut robot, &spec, &params, &mut recorder).unwrap();
    recorder.finish().unwrap();
    assert_eq!(result.end, RunEnd::Closed);
    assert_eq!(result.accepted.map(|a| a.vertex), Some(4));

    let report = replay_log(&log, &ReplayOptions::default()).unwrap();
    assert_eq!(report.divergence, None, "{report}");
    assert_eq!(report.frames_replayed, result.frames);
    assert_eq!(report.corners.recorded, result.corners.len());
    let again = reevaluate(&log, &["beta=0.9".to_string()]).unwrap();
    assert_eq!(again.recorded.accepted_vertex, Some(4), "{again}");
    assert_eq!(again.reevaluated.accepted_vertex, Some(4), "{again}");
}

#[test]
fn an_invalid_robot_description_is_refused_before_recording() {
    let mut spec = RobotSpec::paper();
    spec.sensors.pop();
    match RecordSetup::for_robot_spec("my-sim", &spec, &Default::default(), vec![]) {
        Err(e @ RecordSetupError::Robot { .. }) => {
            assert!(
                e.to_string().starts_with("robot description `paper`: "),
                "{e}"
            );
            assert!(e.to_string().contains("sensors"), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

/// A log whose metadata has no robot description (a `RecordSetup` written by hand) says so.
#[test]
fn a_log_without_a_robot_description_says_so() {
    let dir = TempDir::new("no-robot");
    let log = dir.0.join("bare.mcap");
    let spec = RobotSpec::paper();
    let params = RobotRunParams::default();
    let mut setup = RecordSetup::for_robot_spec("my-sim", &spec, &params.behavior, vec![]).unwrap();
    setup.metadata.robot.clear();
    let mut recorder = RunRecorder::create(&log, setup).unwrap();
    let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, 10.0);
    run_robot(&mut robot, &spec, &params, &mut recorder).unwrap();
    recorder.finish().unwrap();
    for e in [
        replay_log(&log, &ReplayOptions::default()).unwrap_err(),
        reevaluate(&log, &[]).unwrap_err(),
    ] {
        assert!(matches!(e, ReplayLogError::Setup { .. }), "{e:?}");
        assert!(
            e.to_string()
                .contains("the log records no robot description"),
            "{e}"
        );
    }
}
