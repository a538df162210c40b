//! [`PhysicsRobot`]: the rapier2d back end behind `hal::Robot`.
//!
//! The chassis is a *dynamic* rigid body (a cuboid of the chassis footprint, centre of mass at the
//! axle midpoint) in a world without gravity; the walls are fixed segment colliders. Each physics
//! step the drive train ([`Drive`](super::drive)) turns the motor set-points into wheel rotation
//! (→ encoder counts) and ground travel (→ slip), and the body's velocity is set to what the
//! ground travel implies (the non-holonomic forward speed along the mid-step heading, and the turn
//! rate). The solver then resolves wall contacts: a robot pushing against a wall stays put while
//! its wheels — and encoder counts — keep turning (the stall case).
//!
//! Free flight: a step in which no point of the chassis can come within rapier's contact
//! prediction distance of a wall cannot produce a contact, and the solver would only integrate the
//! set velocity (translation += v·dt at the centre of mass, rotation += ω·dt). Such steps are
//! integrated directly, without calling rapier; every other step — whenever a wall is within
//! reach — goes through the solver. Reach is bounded conservatively: the distance from the axle
//! midpoint to the nearest wall minus the chassis' circumradius, used up by each step's largest
//! point motion `|ds| + |dθ|·R` and recomputed when spent. `PhysicsConfig::free_flight = false`
//! turns this off (a test checks both give the same trajectory).
//!
//! Time is an integer count of microseconds: a fixed physics step (`1 / physics_hz`), and a
//! sensor frame every `frame_period_us`, sampled as the board would (held ranger counts,
//! cumulative encoder counts). The first frame is the state at time 0.

use super::drive::Drive;
use super::noise::NoiseParams;
use super::ranger::Rangers;
use super::walls::{insert_walls, start_blocked, WALL_FRICTION};
use hal::{ErrorKind, GroundTruth, MotorCommand, Pose2, Robot, RobotSpec, SensorFrame, Truth};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier2d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, QueryFilter, RigidBodyBuilder, RigidBodyHandle,
    Vector,
};
use serde::{Deserialize, Serialize};
use world::World;

/// Mass of the chassis, kg (a guess; with velocities set from the wheels it only weighs the
/// chassis against wall contacts, which are fixed anyway).
const CHASSIS_MASS: f32 = 1.0;

/// A contact point counts as touching when the solver pushed on it (non-zero normal impulse) or
/// it is closer than this, metres. (Rapier also reports predicted contacts a little ahead of
/// touching; its contact distances are those before the step's motion.)
const TOUCH_DISTANCE: f32 = 1e-3;

/// Solver substeps per physics step. Rapier's default is 4; the chassis is the only dynamic body,
/// its velocity is set from the wheels every step, and it meets only fixed walls, so 2 resolve its
/// contacts as well at half the cost (measured: ~1900× → ~2600× real time in the bench).
const SOLVER_ITERATIONS: usize = 2;

/// Rapier's length unit, metres: scales its tolerances (allowed penetration 0.005 · unit, contact
/// prediction 0.02 · unit). The default 1 m suits metre-sized objects; for a 20 cm robot moving
/// ≤ 3 mm per step, 0.2 gives 1 mm allowed penetration and a 4 mm prediction margin.
const LENGTH_UNIT: f32 = 0.2;

/// Run settings of the physics back end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics steps per second (≥ 100; must divide 1 000 000 µs evenly).
    pub physics_hz: u32,
    /// Time between two sensor frames, microseconds (a whole number of physics steps). The
    /// board sends a frame every 20 ms.
    pub frame_period_us: u32,
    /// Simulated time after which `next_frame` returns `EndOfStream`, seconds.
    pub max_time_s: f64,
    /// Noise and error parameters.
    pub noise: NoiseParams,
    /// Seed of the run's `ChaCha8Rng`, the only source of randomness.
    pub seed: u64,
    /// Skip the solver for steps in which no wall is within reach (see the module docs); `false`
    /// steps rapier every time. Same physics either way, up to float rounding.
    pub free_flight: bool,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            physics_hz: 100,
            frame_period_us: 20_000,
            max_time_s: 600.0,
            noise: NoiseParams::ideal(),
            seed: 0,
            free_flight: true,
        }
    }
}

impl PhysicsConfig {
    /// Check the timing settings (the noise is checked by [`NoiseParams::validate`]); on failure
    /// the field name and the reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if self.physics_hz < 100 || 1_000_000 % self.physics_hz != 0 {
            return Err((
                "physics_hz",
                format!(
                    "physics_hz must be ≥ 100 and divide 1000000 µs evenly, got {}",
                    self.physics_hz
                ),
            ));
        }
        let step = 1_000_000 / self.physics_hz;
        if self.frame_period_us == 0 || !self.frame_period_us.is_multiple_of(step) {
            return Err((
                "frame_period_us",
                format!(
                    "frame_period_us must be a positive multiple of the physics step ({step} µs), got {}",
                    self.frame_period_us
                ),
            ));
        }
        if !(MIN_FRAME_PERIOD_US..=MAX_FRAME_PERIOD_US).contains(&self.frame_period_us) {
            return Err((
                "frame_period_us",
                format!(
                    "frame_period_us must be within {MIN_FRAME_PERIOD_US}…{MAX_FRAME_PERIOD_US} µs \
                     (the board's protocol carries the frame period as 1–255 ms), got {}",
                    self.frame_period_us
                ),
            ));
        }
        if !(self.max_time_s.is_finite() && self.max_time_s > 0.0) {
            return Err((
                "max_time_s",
                format!(
                    "max_time_s must be a positive number, got {}",
                    self.max_time_s
                ),
            ));
        }
        // The run's whole work and output follow from these two counts; a typo (6400000 for
        // 6400) must not mean hours of work and a log that fills the disk. Frames are counted
        // as the run makes them: one every period up to the limit (and one at time 0).
        let max_time_us = (self.max_time_s * 1e6).round();
        let frame_s = f64::from(self.frame_period_us) * 1e-6;
        let frames = self.max_frames();
        if frames < 1.0 {
            return Err((
                "max_time_s",
                format!(
                    "max_time_s {} s is shorter than one sensor frame period ({frame_s} s): the \
                     run would end at its first frame, at time 0",
                    self.max_time_s
                ),
            ));
        }
        if frames > MAX_FRAMES as f64 {
            return Err((
                "max_time_s",
                format!(
                    "max_time_s {} s with a frame every {frame_s} s is {frames:.0} sensor frames \
                     (a log of about {:.0} GB); a run has at most {MAX_FRAMES} \
                     (10^6 s at the default 50 frames a second): lower max_time_s, or end the \
                     run by max_laps",
                    self.max_time_s,
                    self.max_log_bytes() / 1e9
                ),
            ));
        }
        let steps = (max_time_us / f64::from(1_000_000 / self.physics_hz)).floor();
        if steps > MAX_STEPS as f64 {
            return Err((
                "max_time_s",
                format!(
                    "max_time_s {} s at {} Hz is {steps:.0} physics steps; a run has at most \
                     {MAX_STEPS} (10^6 s at 1 kHz): lower max_time_s or physics_hz",
                    self.max_time_s, self.physics_hz
                ),
            ));
        }
        self.noise.validate()
    }

    /// Sensor frames a run makes if it goes on to `max_time_s` (after the one at time 0).
    #[must_use]
    pub fn max_frames(&self) -> f64 {
        ((self.max_time_s * 1e6).round() / f64::from(self.frame_period_us)).floor()
    }

    /// About how many bytes of uncompressed log such a run writes
    /// (about 780 bytes a frame, measured: README "Log size").
    #[must_use]
    pub fn max_log_bytes(&self) -> f64 {
        self.max_frames() * LOG_BYTES_PER_FRAME
    }
}

/// Shortest frame period, µs: the board's protocol gives it in whole ms (a `u8`, 1–255;
/// `crates/firmware-bridge/PROTOCOL.md`, Hello), and the GP2D12s update only every ~38 ms.
pub const MIN_FRAME_PERIOD_US: u32 = 1_000;
/// Longest frame period, µs (255 ms, as [`MIN_FRAME_PERIOD_US`]).
pub const MAX_FRAME_PERIOD_US: u32 = 255_000;
/// Most sensor frames in one run (after the one at time 0): 10^6 simulated seconds at the
/// default 50 Hz. A frame costs about 780 bytes of log, so this is a log of about 39 GB.
pub const MAX_FRAMES: u64 = 50_000_000;
/// Most physics steps in one run: 10^6 simulated seconds at 1 kHz, or 1000 s at the finest
/// 1 MHz (minutes of work: measured ~0.75 µs a step at 100 Hz, ~0.05 µs at 1 MHz). It bites only
/// above 100 Hz: [`MAX_FRAMES`] already holds a 100 Hz run to 10^8 steps.
pub const MAX_STEPS: u64 = 1_000_000_000;
/// Bytes of an uncompressed MCAP log per sensor frame, measured (39 KB per simulated second at
/// 50 Hz, README "Log size"); for estimates of a log's size only.
const LOG_BYTES_PER_FRAME: f64 = 780.0;

/// Why a [`PhysicsRobot`] could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// A setting of [`PhysicsConfig`] (including its noise) is out of range.
    #[error("{field}: {reason}")]
    Config {
        /// The offending field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The robot description does not validate.
    #[error("robot description: {0}")]
    Spec(String),
    /// The start pose puts the chassis into or across a wall.
    #[error("{0}")]
    StartBlocked(String),
}

/// Errors of a running [`PhysicsRobot`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PhysicsError {
    /// The configured time limit is reached.
    #[error("end of simulated run at {time_s} s (time limit)")]
    EndOfStream {
        /// Simulated time at the end, seconds.
        time_s: f64,
    },
    /// The solver produced a non-finite state (should not happen; reported, not panicked).
    #[error("physics state diverged at {time_s} s")]
    Diverged {
        /// Simulated time, seconds.
        time_s: f64,
    },
}

impl hal::Error for PhysicsError {
    fn kind(&self) -> ErrorKind {
        match self {
            PhysicsError::EndOfStream { .. } => ErrorKind::EndOfStream,
            PhysicsError::Diverged { .. } => ErrorKind::Other,
        }
    }
}

/// The rapier2d simulation of the paper's robot in a world. See the [module docs](crate::physics).
pub struct PhysicsRobot {
    physics: PhysicsWorld,
    body: RigidBodyHandle,
    chassis: ColliderHandle,
    spec: RobotSpec,
    drive: Drive,
    rangers: Rangers,
    rng: ChaCha8Rng,
    step_us: u64,
    frame_us: u64,
    max_time_us: u64,
    timeout_us: u64,
    time_us: u64,
    last_command_us: u64,
    seq: u32,
    started: bool,
    pose: Pose2,
    path_length: f64,
    in_contact: bool,
    contact_count: u64,
    contact_time_us: u64,
    /// Wall segments, for the free-flight clearance.
    walls: Vec<([f64; 2], [f64; 2])>,
    /// Chassis circumradius about the axle midpoint, metres.
    radius: f64,
    free_flight: bool,
    /// How far the chassis may still move before a wall could be within reach, metres.
    free_budget: f64,
    /// The rapier body lags behind `pose` (free-flight steps do not move it).
    body_stale: bool,
    /// Steps integrated by the solver / in free flight.
    solver_steps: u64,
    free_steps: u64,
}

/// Margin kept from the walls in free flight, metres: rapier's contact prediction distance
/// (0.02 · length unit) plus 1 mm.
const FREE_MARGIN: f64 = 0.02 * LENGTH_UNIT as f64 + 0.001;

/// Distance from point `p` to segment `ab`.
fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let (apx, apy) = (p[0] - a[0], p[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        ((apx * abx + apy * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (apx - t * abx).hypot(apy - t * aby)
}

impl core::fmt::Debug for PhysicsRobot {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PhysicsRobot")
            .field("time_us", &self.time_us)
            .field("pose", &self.pose)
            .field("seq", &self.seq)
            .finish_non_exhaustive()
    }
}

impl PhysicsRobot {
    /// Build the simulation: walls of `world`, the robot `spec` at `start`, with `config`.
    ///
    /// Random draws happen in a fixed order (drive errors, ranger gains and phases, power-up
    /// measurements), so one seed gives one run.
    pub fn new(
        world: &World,
        spec: &RobotSpec,
        start: Pose2,
        config: &PhysicsConfig,
    ) -> Result<Self, BuildError> {
        config
            .validate()
            .map_err(|(field, reason)| BuildError::Config { field, reason })?;
        spec.validate().map_err(|(path, reason)| {
            BuildError::Spec(format!("{}: {reason}", hal::source::display_path(&path)))
        })?;
        if let Some(why) = start_blocked(world, &spec.chassis, start) {
            return Err(BuildError::StartBlocked(why));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let drive = Drive::new(spec.wheels, spec.motors, config.noise, &mut rng);
        let rangers = Rangers::new(spec, &config.noise, &mut rng);

        let mut physics = PhysicsWorld {
            gravity: Vector::ZERO,
            ..PhysicsWorld::default()
        };
        let step_us = u64::from(1_000_000 / config.physics_hz);
        physics.integration_parameters.dt = step_us as f32 * 1e-6;
        physics.integration_parameters.num_solver_iterations = SOLVER_ITERATIONS;
        physics.integration_parameters.length_unit = LENGTH_UNIT;
        insert_walls(&mut physics, world);
        let (hl, hw) = (0.5 * spec.chassis.length, 0.5 * spec.chassis.width);
        let area = (spec.chassis.length * spec.chassis.width) as f32;
        let body = RigidBodyBuilder::dynamic()
            .translation(Vector::new(start.x as f32, start.y as f32))
            .rotation(start.theta as f32)
            .can_sleep(false);
        let collider = ColliderBuilder::cuboid(hl as f32, hw as f32)
            .density(CHASSIS_MASS / area)
            .friction(WALL_FRICTION)
            .restitution(0.0);
        let (body, chassis) = physics.insert(body, collider);

        let mut robot = Self {
            physics,
            body,
            chassis,
            spec: spec.clone(),
            drive,
            rangers,
            rng,
            step_us,
            frame_us: u64::from(config.frame_period_us),
            max_time_us: (config.max_time_s * 1e6).round() as u64,
            timeout_us: (spec.motors.command_timeout * 1e6).round() as u64,
            time_us: 0,
            last_command_us: 0,
            seq: 0,
            started: false,
            pose: start,
            path_length: 0.0,
            in_contact: false,
            contact_count: 0,
            contact_time_us: 0,
            walls: world.walls().collect(),
            radius: hl.hypot(hw),
            free_flight: config.free_flight,
            free_budget: 0.0,
            body_stale: false,
            solver_steps: 0,
            free_steps: 0,
        };
        // Build the broad phase so that the power-up measurement sees the walls.
        robot.physics.detect_collisions(&(), &());
        let query = robot
            .physics
            .query_pipeline_with_filter(QueryFilter::only_fixed());
        robot.rangers.initialise(start, &query, &mut robot.rng);
        Ok(robot)
    }

    /// The robot description the simulation runs.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_us as f64 * 1e-6
    }

    /// Ground truth now (also through [`GroundTruth`]).
    pub fn truth(&self) -> Truth {
        Truth {
            time_s: self.time_s(),
            pose: self.pose,
            wheel_rotation: self.drive.rotation(),
            wheel_speed: self.drive.speed(),
            path_length: self.path_length,
            in_contact: self.in_contact,
            contact_count: self.contact_count,
            contact_time_s: self.contact_time_us as f64 * 1e-6,
            ranger_updates: self.rangers.updates(),
            ranger_last_update_s: self.rangers.last_update(),
            solver_steps: self.solver_steps,
            free_flight_steps: self.free_steps,
        }
    }

    fn frame(&self) -> SensorFrame {
        SensorFrame {
            seq: self.seq,
            board_time_us: self.time_us,
            ranges: self.rangers.counts(),
            encoders: self.drive.encoder_counts(),
        }
    }

    /// Distance the chassis may move before a wall could be within the solver's reach.
    fn clearance(&self) -> f64 {
        let p = [self.pose.x, self.pose.y];
        let nearest = self
            .walls
            .iter()
            .map(|&(a, b)| point_segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min);
        nearest - self.radius - FREE_MARGIN
    }

    fn step(&mut self) -> Result<(), PhysicsError> {
        let dt = self.step_us as f64 * 1e-6;
        if self.time_us.saturating_sub(self.last_command_us) > self.timeout_us {
            self.drive.set_setpoint([0.0, 0.0]); // the board's motor watchdog
        }
        let ground = self.drive.step(dt, &mut self.rng);
        let heading = self.pose.theta + 0.5 * ground.rotation;
        let before = self.pose;

        // Largest displacement of any chassis point this step.
        let reach = ground.distance.abs() + ground.rotation.abs() * self.radius;
        if self.free_flight && self.free_budget <= reach {
            self.free_budget = self.clearance();
        }
        if self.free_flight && self.free_budget > reach {
            // Free flight: exactly what the solver would do without contacts.
            self.free_budget -= reach;
            self.pose = Pose2::new(
                before.x + ground.distance * heading.cos(),
                before.y + ground.distance * heading.sin(),
                before.theta + ground.rotation,
            );
            self.body_stale = true;
            self.free_steps += 1;
            self.in_contact = false;
        } else {
            self.solver_step(ground.distance / dt, heading, ground.rotation / dt)?;
            self.free_budget = 0.0;
        }
        // Travel along the heading, signed as the encoders count it: a step backwards (the slip
        // model's jitter while the robot turns in place) takes back the step forwards it follows.
        // Summing |Δ| instead counted that jitter as distance (3.5 cm per interior corner on
        // carpet at 100 Hz, 25 cm at 400 Hz), inflating true edge lengths and the odometry error.
        let (dx, dy) = (self.pose.x - before.x, self.pose.y - before.y);
        self.path_length += dx * heading.cos() + dy * heading.sin();

        let t0 = self.time_s();
        self.time_us += self.step_us;
        let t1 = self.time_s();
        let query = self
            .physics
            .query_pipeline_with_filter(QueryFilter::only_fixed());
        self.rangers
            .advance(t0, t1, before, self.pose, &query, &mut self.rng);
        Ok(())
    }

    /// One rapier step with the body driven at forward speed `v` along `heading` and turn rate
    /// `w`; reads back the pose and the contact state.
    fn solver_step(&mut self, v: f64, heading: f64, w: f64) -> Result<(), PhysicsError> {
        let before = self.pose;
        {
            let body = &mut self.physics.bodies[self.body];
            if self.body_stale {
                body.set_position(
                    rapier2d::math::Pose::new(
                        Vector::new(before.x as f32, before.y as f32),
                        before.theta as f32,
                    ),
                    true,
                );
                self.body_stale = false;
            }
            body.set_linvel(
                Vector::new((v * heading.cos()) as f32, (v * heading.sin()) as f32),
                true,
            );
            body.set_angvel(w as f32, true);
        }
        self.physics.step();
        self.solver_steps += 1;

        let body = &self.physics.bodies[self.body];
        let t = body.translation();
        let angle = f64::from(body.rotation().angle());
        if !(t.x.is_finite() && t.y.is_finite() && angle.is_finite()) {
            return Err(PhysicsError::Diverged {
                time_s: self.time_s(),
            });
        }
        let (x, y) = (f64::from(t.x), f64::from(t.y));
        let theta = before.theta + hal::wrap_angle(angle - before.theta);
        self.pose = Pose2::new(x, y, theta);

        let touching = self
            .physics
            .narrow_phase
            .contact_pairs_with(self.chassis)
            .flat_map(|pair| pair.manifolds())
            .any(|m| {
                m.points
                    .iter()
                    .any(|p| p.dist <= TOUCH_DISTANCE || p.data.impulse > 0.0)
            });
        if touching {
            if !self.in_contact {
                self.contact_count += 1;
            }
            self.contact_time_us += self.step_us;
        }
        self.in_contact = touching;
        Ok(())
    }
}

/// The truth at the last frame's time (the simulation advances only in `next_frame`).
impl GroundTruth for PhysicsRobot {
    fn truth(&self) -> Truth {
        PhysicsRobot::truth(self)
    }
}

impl hal::ErrorType for PhysicsRobot {
    type Error = PhysicsError;
}

impl Robot for PhysicsRobot {
    /// Advances simulated time by one frame period (the first call returns the state at time 0).
    fn next_frame(&mut self) -> Result<SensorFrame, PhysicsError> {
        if !self.started {
            self.started = true;
            return Ok(self.frame());
        }
        if self.time_us + self.frame_us > self.max_time_us {
            return Err(PhysicsError::EndOfStream {
                time_s: self.time_s(),
            });
        }
        let end = self.time_us + self.frame_us;
        while self.time_us < end {
            self.step()?;
        }
        self.seq = self.seq.wrapping_add(1);
        Ok(self.frame())
    }

    /// Takes effect from the next physics step; holds until the next command or the board's
    /// watchdog (`motors.command_timeout`) stops the motors.
    fn apply(&mut self, command: &MotorCommand) -> Result<(), PhysicsError> {
        self.drive.set_setpoint(command.wheels);
        self.last_command_us = self.time_us;
        Ok(())
    }
}
