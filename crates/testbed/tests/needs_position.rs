//! An observer that needs no odometry position (`RunObserver::needs_position`, as a replay's
//! comparer) gets the same run, bit for bit — every command, corner event and mapper event, the
//! heading — and NaN for the position it did not want, in each frame and in the result.

use std::path::Path;

use cornerbot_testbed::behaviors::Step;
use cornerbot_testbed::hal::{MotorCommand, Pose2, SensorFrame, Truth};
use cornerbot_testbed::mapper::{Mapper, MapperEvent};
use cornerbot_testbed::physics_run::{run_physics_observed, PhysicsRunParams};
use cornerbot_testbed::robot_run::{
    run_robot, ObserverError, RobotRunParams, RobotRunResult, RunObserver, StartVertex,
};
use cornerbot_testbed::runlog::{ReplayRobot, Stamped};
use cornerbot_testbed::scenario::Scenario;

/// Everything a run shows its observer.
#[derive(Default)]
struct Seen {
    needs_position: bool,
    frames: Vec<Stamped<SensorFrame>>,
    commands: Vec<(u32, [u32; 2])>,
    headings: Vec<u64>,
    positions: Vec<[f64; 2]>,
    corners: Vec<String>,
    mapper_events: Vec<String>,
}

impl RunObserver for Seen {
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &SensorFrame,
        step: &Step,
        odometry: &Pose2,
        _truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        self.frames.push(Stamped {
            log_time_ns: t_ns,
            offset: 0,
            value: *frame,
        });
        let MotorCommand { seq, wheels } = step.command;
        self.commands.push((seq, wheels.map(f32::to_bits)));
        self.headings.push(odometry.theta.to_bits());
        self.positions.push([odometry.x, odometry.y]);
        Ok(())
    }

    fn corner(
        &mut self,
        _t: u64,
        e: &cornerbot_testbed::hal::CornerEvent,
    ) -> Result<(), ObserverError> {
        self.corners.push(format!("{e:?}"));
        Ok(())
    }

    fn mapper(
        &mut self,
        _t: u64,
        _m: &Mapper,
        events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        self.mapper_events
            .extend(events.iter().map(|e| format!("{e:?}")));
        Ok(())
    }

    fn needs_position(&self) -> bool {
        self.needs_position
    }
}

fn replay(
    frames: &[Stamped<SensorFrame>],
    spec: &cornerbot_testbed::hal::RobotSpec,
    behavior: cornerbot_testbed::behaviors::BehaviorParams,
    needs_position: bool,
) -> (Seen, RobotRunResult) {
    let mut seen = Seen {
        needs_position,
        ..Seen::default()
    };
    let params = RobotRunParams {
        behavior,
        mapper: Default::default(),
        start: StartVertex::FirstCorner,
        extra_corners: None,
        max_time_s: None,
        max_frames: None,
    };
    let mut robot = ReplayRobot::new(frames.to_vec(), Vec::new());
    let r = run_robot(&mut robot, spec, &params, &mut seen).unwrap();
    (seen, r)
}

#[test]
fn a_run_without_the_position_is_the_same_run() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics/w2-l-room.ron");
    let scenario = Scenario::load(&path).unwrap();
    let params = PhysicsRunParams {
        max_laps: Some(2),
        ..PhysicsRunParams::default()
    };
    // A physics run (which needs the position, for its scoring and pictures) gives the frames.
    let mut physics = Seen {
        needs_position: true,
        ..Seen::default()
    };
    run_physics_observed(&scenario, &params, &mut physics).unwrap();
    assert!(
        physics.frames.len() > 5_000 && physics.corners.len() >= 8,
        "{}",
        physics.corners.len()
    );
    let spec = scenario.robot.clone();
    let behavior = cornerbot_testbed::physics_run::scenario_behavior(&scenario, &params.behavior);
    let (full, a) = replay(&physics.frames, &spec, behavior, true);
    let (heading, b) = replay(&physics.frames, &spec, behavior, false);

    // The behaviours on the same frames: what the physics run's own follower did.
    assert_eq!(full.commands, physics.commands);
    assert_eq!(full.corners, physics.corners);
    assert_eq!(full.commands, heading.commands);
    assert_eq!(full.corners, heading.corners);
    assert_eq!(full.mapper_events, heading.mapper_events);
    assert_eq!(full.headings, heading.headings);
    assert!(!full.mapper_events.is_empty());
    assert!(full
        .positions
        .iter()
        .all(|p| p[0].is_finite() && p[1].is_finite()));
    assert!(heading
        .positions
        .iter()
        .all(|p| p[0].is_nan() && p[1].is_nan()));
    // The results agree but for the position.
    assert_eq!(
        (a.end, a.frames, a.hypotheses_made),
        (b.end, b.frames, b.hypotheses_made)
    );
    assert_eq!(format!("{:?}", a.accepted), format!("{:?}", b.accepted));
    assert_eq!(a.odometry.theta.to_bits(), b.odometry.theta.to_bits());
    assert_eq!(a.path_length.to_bits(), b.path_length.to_bits());
    assert!(a.odometry.x.is_finite() && b.odometry.x.is_nan() && b.odometry.y.is_nan());
}
