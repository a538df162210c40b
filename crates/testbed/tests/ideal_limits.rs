//! `run_ideal` called from code with a lap limit of 0 is refused: before, it ended before its
//! first corner and scored the run "correct never made", a result no run obtained (the sweep
//! already refused it).

use std::path::PathBuf;

use cornerbot_testbed as testbed;

use testbed::ideal_run::{run_ideal, RunLimits};
use testbed::sim::ideal::IdealNoise;
use testbed::world::{StartSpec, World};
use testbed::{MapperParams, TestbedError};

#[test]
fn a_lap_limit_of_zero_is_refused() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/w1-room.ron");
    let circuit = World::load(&file)
        .unwrap()
        .circuit(&StartSpec::default())
        .unwrap();
    let noise = IdealNoise {
        sigma_length: 0.08,
        sigma_turn: 0.08,
    };
    let run = |max_laps| {
        run_ideal(
            &circuit,
            noise,
            &MapperParams::default(),
            1,
            RunLimits { max_laps },
            None,
        )
    };
    let err = run(0).unwrap_err();
    assert!(matches!(err, TestbedError::NoLaps), "{err}");
    assert!(err.to_string().contains("0 laps"), "{err}");
    // One lap is a run.
    assert!(run(1).is_ok());
}
