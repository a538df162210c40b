//! A back end of one's own: a scripted, kinematic differential-drive robot in a rectangular room,
//! driven through the loop every back end shares (`testbed::robot_run::run_robot`) with the
//! default behaviours and mapper.
//!
//! The robot is the paper's (`RobotSpec::paper()`): the motor commands set the wheel speeds
//! through the motors' first-order lag (and the board's command watchdog), the wheels carry the
//! robot without slip, the encoders count the rim travel, and the five GP2D12 readings come from
//! the sensor mounts, the beam model and the calibration tables through the `hal` models
//! (`RobotSpec::ranger_counts`, `Wheels::encoder_count`). No noise, no collisions: the walls are
//! only what the rangers see.
//!
//! It knows where it truly is, so it also implements `hal::GroundTruth` and runs a second time
//! through `testbed::scored_run::run_scored`, scored against its room as the physics runs are:
//! the room as a `world::World`, its circuit of true corners, the start pose. The two runs see
//! the same frames (the truth does not change the run).
//!
//! `cargo run --release -p cornerbot-testbed --example scripted_robot` prints the corner events,
//! how the run ended, and the score: corner precision and recall, odometry error per edge, the
//! loop outcome. `crates/testbed/tests/backend_qa.rs` and `tests/scored_backend.rs` run it as
//! tests.

// Outside this workspace the crates are `cornerbot_testbed`, `cornerbot_hal`, …; the testbed
// re-exports `hal` and `world`, so one dependency is enough.
use cornerbot_testbed::hal::{self, odometry::integrate};
use cornerbot_testbed::robot_run::{
    run_robot, NoObserver, RobotRunParams, RobotRunResult, RunError,
};
use cornerbot_testbed::scored_run::{run_scored, ScoredRunParams, ScoredRunResult, ScoredWorld};
use cornerbot_testbed::world::{Polygon, StartSpec, World};
use hal::{
    ErrorKind, GroundTruth, MotorCommand, Pose2, Robot, RobotSpec, SensorFrame, Truth,
    FRAME_PERIOD_US,
};

/// Integration sub-step of the kinematics, microseconds (the frame period is 20 ms).
const SUBSTEP_US: u64 = 1_000;

/// Why the scripted robot cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum ScriptedError {
    /// The script's time is up: the normal end of the run.
    #[error("the script ended at {time_s} s")]
    EndOfStream {
        /// Board time at the end, seconds.
        time_s: f64,
    },
}

impl hal::Error for ScriptedError {
    fn kind(&self) -> ErrorKind {
        match self {
            ScriptedError::EndOfStream { .. } => ErrorKind::EndOfStream,
        }
    }
}

/// A rectangular room `[0, width] × [0, height]` (metres, world frame) and a robot in it.
pub struct ScriptedRobot {
    spec: RobotSpec,
    walls: [([f64; 2], [f64; 2]); 4],
    /// True pose of the axle midpoint.
    pose: Pose2,
    /// Wheel set-points in `[-1, 1]` and rim speeds, m/s.
    setpoint: [f64; 2],
    speed: [f64; 2],
    /// Cumulative rim travel of each wheel, metres (what the encoders count).
    travel: [f64; 2],
    /// True path length of the axle midpoint, metres.
    path_length: f64,
    time_us: u64,
    last_command_us: u64,
    end_us: u64,
    seq: u32,
    started: bool,
}

impl ScriptedRobot {
    /// The robot at `pose` in a `width × height` room, for `duration_s` seconds of board time.
    pub fn new(spec: RobotSpec, width: f64, height: f64, pose: Pose2, duration_s: f64) -> Self {
        let c = [[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]];
        Self {
            spec,
            walls: std::array::from_fn(|i| (c[i], c[(i + 1) % 4])),
            pose,
            setpoint: [0.0; 2],
            speed: [0.0; 2],
            travel: [0.0; 2],
            path_length: 0.0,
            time_us: 0,
            last_command_us: 0,
            end_us: (duration_s * 1e6) as u64,
            seq: 0,
            started: false,
        }
    }

    /// The true pose (the loop never sees it).
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// Distance from `origin` along the unit vector `dir` to the nearest wall, if any.
    fn cast(&self, origin: [f64; 2], dir: [f64; 2]) -> Option<f64> {
        let cross = |a: [f64; 2], b: [f64; 2]| a[0] * b[1] - a[1] * b[0];
        self.walls
            .iter()
            .filter_map(|&(a, b)| {
                let e = [b[0] - a[0], b[1] - a[1]];
                let denom = cross(dir, e);
                if denom.abs() < 1e-12 {
                    return None; // parallel
                }
                let w = [a[0] - origin[0], a[1] - origin[1]];
                let t = cross(w, e) / denom; // along the ray
                let u = cross(w, dir) / denom; // along the wall
                (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
            })
            .reduce(f64::min)
    }

    fn frame(&self) -> SensorFrame {
        let wheels = self.spec.wheels;
        SensorFrame {
            seq: self.seq,
            board_time_us: self.time_us,
            ranges: self.spec.ranger_counts(&self.pose, |o, d| self.cast(o, d)),
            encoders: self.travel.map(|t| wheels.encoder_count(t)),
        }
    }

    /// One kinematic sub-step: watchdog, motor lag (exact for a constant set-point), no-slip
    /// differential drive along a constant-curvature arc.
    fn step(&mut self) {
        let motors = self.spec.motors;
        let dt = SUBSTEP_US as f64 * 1e-6;
        if (self.time_us - self.last_command_us) as f64 * 1e-6 > motors.command_timeout {
            self.setpoint = [0.0; 2];
        }
        let keep = if motors.time_constant > 0.0 {
            (-dt / motors.time_constant).exp()
        } else {
            0.0
        };
        let mut moved = [0.0; 2];
        for (i, m) in moved.iter_mut().enumerate() {
            let target = self.setpoint[i] * motors.max_wheel_speed;
            let v0 = self.speed[i];
            let v1 = target + (v0 - target) * keep;
            *m = 0.5 * (v0 + v1) * dt;
            self.speed[i] = v1;
        }
        self.travel[0] += moved[0];
        self.travel[1] += moved[1];
        let ds = 0.5 * (moved[0] + moved[1]);
        self.path_length += ds.abs(); // the arc's length: no slip, no collisions
        let dtheta = (moved[1] - moved[0]) / self.spec.wheels.base;
        self.pose = integrate(self.pose, ds, dtheta);
        self.time_us += SUBSTEP_US;
    }
}

/// The truth at the last frame's time: the script advances only in `next_frame`. No
/// collisions and no ranger timing of its own, so those fields stay zero.
impl GroundTruth for ScriptedRobot {
    fn truth(&self) -> Truth {
        let radius = self.spec.wheels.radius;
        Truth {
            wheel_rotation: self.travel.map(|t| t / radius),
            wheel_speed: self.speed,
            ..Truth::at(self.time_us as f64 * 1e-6, self.pose, self.path_length)
        }
    }
}

impl hal::ErrorType for ScriptedRobot {
    type Error = ScriptedError;
}

impl Robot for ScriptedRobot {
    /// The first call returns the state at board time 0; each later one advances one frame
    /// period. `EndOfStream` when the script's time is up.
    fn next_frame(&mut self) -> Result<SensorFrame, ScriptedError> {
        if !self.started {
            self.started = true;
            return Ok(self.frame());
        }
        if self.time_us + FRAME_PERIOD_US > self.end_us {
            return Err(ScriptedError::EndOfStream {
                time_s: self.time_us as f64 * 1e-6,
            });
        }
        let end = self.time_us + FRAME_PERIOD_US;
        while self.time_us < end {
            self.step();
        }
        self.seq = self.seq.wrapping_add(1);
        Ok(self.frame())
    }

    fn apply(&mut self, command: &MotorCommand) -> Result<(), ScriptedError> {
        // Saturate as the contract says; a NaN set-point stops the wheel.
        self.setpoint = command.wheels.map(|w| {
            if w.is_nan() {
                0.0
            } else {
                f64::from(w.clamp(-1.0, 1.0))
            }
        });
        self.last_command_us = self.time_us;
        Ok(())
    }
}

/// Room size, metres: not square, so the lap is not symmetric under a half turn.
pub const ROOM: [f64; 2] = [2.4, 1.6];

/// Where the robot starts: on the bottom wall, 20 cm from it (the default follow distance),
/// heading +x with the wall on its right (the default side), so it goes counter-clockwise and
/// every corner is interior.
pub const START: Pose2 = Pose2::new(0.6, 0.20, 0.0);

/// Run the scripted robot round [`ROOM`] from [`START`] (no ground truth).
pub fn run(duration_s: f64) -> Result<(RobotRunResult, Pose2), RunError<ScriptedError>> {
    let spec = RobotSpec::paper();
    let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, duration_s);
    let params = RobotRunParams::default();
    let result = run_robot(&mut robot, &spec, &params, &mut NoObserver)?;
    Ok((result, robot.pose()))
}

/// [`ROOM`] as a world: its walls, and the circuit followed with the wall on the right from
/// vertex 0, the corner `(0, 0)` that the robot leaves from [`START`].
pub fn room_world() -> Result<World, cornerbot_testbed::world::WorldError> {
    let [w, h] = ROOM;
    let world = World {
        name: "scripted-room".to_string(),
        description: "The scripted robot's room.".to_string(),
        boundary: Polygon {
            vertices: vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]],
        },
        islands: Vec::new(),
        start: StartSpec::default(),
    };
    world.validate()?;
    Ok(world)
}

/// The same run as [`run`], scored against [`room_world`]: precision and recall of the corner
/// detections, odometry error per edge, the loop outcome.
pub fn score(duration_s: f64) -> Result<ScoredRunResult, Box<dyn std::error::Error>> {
    let spec = RobotSpec::paper();
    let world = ScoredWorld {
        circuit: room_world()?.default_circuit()?,
        start: START,
        leaves_corner_0: true,
    };
    let mut robot = ScriptedRobot::new(spec.clone(), ROOM[0], ROOM[1], START, duration_s);
    let params = ScoredRunParams::default();
    Ok(run_scored(
        &mut robot,
        &spec,
        &world,
        &params,
        &mut NoObserver,
    )?)
}

fn main() {
    let (result, truth) = match run(300.0) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("scripted_robot: {e}");
            std::process::exit(1);
        }
    };
    println!(
        "room {} × {} m, robot `paper`, default behaviours and mapper",
        ROOM[0], ROOM[1]
    );
    for (i, c) in result.corners.iter().enumerate() {
        let e = &c.event;
        println!(
            "corner {i}: t = {:7.3} s  {:?}  edge {:.3} m  turn {:+.1}°",
            c.t_ns as f64 * 1e-9,
            e.kind,
            e.path_length,
            e.heading_change.to_degrees()
        );
    }
    println!(
        "end: {:?} after {} frames, {:.1} s, {:.2} m travelled; hypotheses made: {}",
        result.end, result.frames, result.time_s, result.path_length, result.hypotheses_made
    );
    match result.accepted {
        Some(a) => println!(
            "loop closed: v{} = v0 accepted at v{} (belief {:.4})",
            a.vertex, a.at_vertex, a.belief
        ),
        None => println!("loop not closed"),
    }
    println!(
        "true pose at the end: ({:.3}, {:.3}) m, {:.1}°; odometry (from the start): ({:.3}, {:.3}) m, {:.1}°",
        truth.x,
        truth.y,
        truth.theta.to_degrees(),
        result.odometry.x,
        result.odometry.y,
        result.odometry.theta.to_degrees()
    );

    let scored = match score(300.0) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("scripted_robot (scored): {e}");
            std::process::exit(1);
        }
    };
    let d = &scored.detection;
    println!(
        "scored against the room: {} corners detected, precision {:.3}, recall {:.3} ({} missed, {} spurious)",
        d.detected, d.precision, d.recall, d.missed, d.spurious
    );
    let e = &scored.edges;
    println!(
        "odometry error per edge: length RMS {:.2} % over {} edges (max {:.3} m), turn RMS {:.2}° over {} corners",
        100.0 * e.rms_relative,
        e.edges,
        e.max_abs_m,
        e.turn_rms_deg,
        e.turns
    );
    let corner =
        |c: Option<usize>| c.map_or("no true corner".to_owned(), |c| format!("true corner {c}"));
    let accepted = scored.accepted.map_or("nothing accepted".to_owned(), |a| {
        format!("accepted v{} = v0, {}", a.vertex, corner(a.true_corner))
    });
    println!(
        "loop outcome: {:?} (v0 is {}; {accepted}); run ended {:?} after {:.2} m",
        scored.outcome,
        corner(scored.start_corner),
        scored.end,
        scored.distance_m
    );
}
