//! `hal` — the one robot interface of cornerbot.
//!
//! Every back end (the rapier2d simulation, a replayed log, the ATmega64 board over a serial line)
//! implements [`Robot`]. Everything above it — behaviours, the mapper, the recorder — is generic over
//! it and cannot tell the back ends apart. This crate depends on no other crate of ours; it is the
//! shared vocabulary of the project (frames, motor commands, corner events) and holds the models
//! every consumer of raw frames needs: the robot description ([`spec`]), the GP2D12 ranger
//! ([`gp2d12`]) and encoder dead reckoning ([`odometry`]).
//!
//! Outside this workspace the crate is `cornerbot_hal` (inside it, and in these docs, `hal`);
//! `cornerbot_testbed` re-exports it as `cornerbot_testbed::hal`.
//!
//! # Writing a back end
//! Implement [`Robot`] (and [`ErrorType`], with an error type that implements [`Error`]) and hand
//! it to `cornerbot_testbed::robot_run::run_robot` with its [`RobotSpec`]: that is the loop every
//! back end runs (behaviours, corner events, mapper, stop rules). What a frame must hold:
//! - `ranges`: raw 10-bit ADC counts, not volts or metres, in the order of
//!   [`RobotSpec::sensors`]. A simulated back end gets them from its robot pose and its own ray
//!   cast with [`RobotSpec::ranger_counts`] (mounts, beam model, calibration, ADC), adding any
//!   noise of its own between [`RobotSpec::ranger_voltage`] and [`gp2d12::Adc::count`].
//! - `encoders`: cumulative counts since power-up, forward positive, wrapping like a 32-bit
//!   counter: [`spec::Wheels::encoder_count`] of each wheel's cumulative rim travel.
//! - `seq` and `board_time_us`: see [`SensorFrame`]; frames about [`FRAME_PERIOD_US`] apart, the
//!   rate the behaviours are tuned at.
//!
//! Poses are in metres and radians, counter-clockwise from +x ([`Pose2`]); the robot frame has
//! its origin at the axle midpoint, +x forward, +y left ([`spec`]); sensor mounts give their
//! heading in degrees. `crates/testbed/examples/scripted_robot.rs` is a complete kinematic back
//! end in a rectangular room.
//!
//! A minimal back end: a robot on rails driving at the motors' set-point towards a wall 1 m
//! ahead, its frames computed by the `hal` models, driven by a loop of one's own until the front
//! ranger reads less than 30 cm (`run_robot` drives the behaviours and the mapper instead).
//!
//! ```
//! use cornerbot_hal::{
//!     Error, ErrorKind, ErrorType, MotorCommand, Odometry, Pose2, Robot, RobotSpec,
//!     SensorFrame, FRAME_PERIOD_US,
//! };
//!
//! #[derive(Debug)]
//! struct Done; // the only error: the script is over
//! impl std::fmt::Display for Done {
//!     fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
//!         f.write_str("end of the script")
//!     }
//! }
//! impl Error for Done {
//!     fn kind(&self) -> ErrorKind {
//!         ErrorKind::EndOfStream
//!     }
//! }
//!
//! struct Rails { spec: RobotSpec, x: f64, setpoint: f64, time_us: u64, seq: u32 }
//! impl ErrorType for Rails {
//!     type Error = Done;
//! }
//! impl Robot for Rails {
//!     fn next_frame(&mut self) -> Result<SensorFrame, Done> {
//!         if self.time_us >= 10_000_000 {
//!             return Err(Done); // 10 s of board time
//!         }
//!         self.time_us += FRAME_PERIOD_US;
//!         self.seq += 1;
//!         self.x += self.setpoint * self.spec.motors.max_wheel_speed * 0.02;
//!         let pose = Pose2::new(self.x, 0.0, 0.0);
//!         // The world: one wall across x = 1 m; `cast` returns the distance along a ray.
//!         let cast = |o: [f64; 2], d: [f64; 2]| (d[0] > 1e-9).then(|| (1.0 - o[0]) / d[0]);
//!         let wheels = self.spec.wheels;
//!         Ok(SensorFrame {
//!             seq: self.seq,
//!             board_time_us: self.time_us,
//!             ranges: self.spec.ranger_counts(&pose, cast),
//!             encoders: [wheels.encoder_count(self.x); 2], // no slip, no turn
//!         })
//!     }
//!     fn apply(&mut self, command: &MotorCommand) -> Result<(), Done> {
//!         // Saturate; NaN stops the wheel (the frame contract).
//!         let w = command.wheels[0];
//!         self.setpoint = if w.is_nan() { 0.0 } else { f64::from(w.clamp(-1.0, 1.0)) };
//!         Ok(())
//!     }
//! }
//!
//! let spec = RobotSpec::paper();
//! let mut robot = Rails { spec: spec.clone(), x: 0.0, setpoint: 0.0, time_us: 0, seq: 0 };
//! let mut odometry = Odometry::new(spec.wheels);
//! let front = spec.sensors.iter().position(|s| s.name == "front").unwrap();
//! let mut seq = 0;
//! let stopped_at = loop {
//!     let frame = match robot.next_frame() {
//!         Ok(frame) => frame,
//!         Err(e) if e.kind() == ErrorKind::EndOfStream => panic!("never came near the wall"),
//!         Err(e) => panic!("{e}"),
//!     };
//!     odometry.update(frame.encoders);
//!     let reading = spec.reading(front, frame.ranges[front]);
//!     let near = reading.distance().is_some_and(|d| d < 0.30);
//!     seq += 1;
//!     let command = if near {
//!         MotorCommand::stop(seq)
//!     } else {
//!         MotorCommand { seq, wheels: [0.5; 2] }
//!     };
//!     robot.apply(&command).unwrap();
//!     if near {
//!         break odometry.pose().x;
//!     }
//! };
//! // The front ranger sits 9 cm ahead of the axle: it reads < 30 cm once the axle is past ~0.61 m.
//! assert!((0.55..0.70).contains(&stopped_at), "{stopped_at}");
//! ```
//!
//! A back end that also knows where the robot truly is implements [`GroundTruth`] ([`truth`]):
//! `cornerbot_testbed::scored_run::run_scored` then scores its run against the world (corner
//! precision and recall, odometry error per edge, the loop outcome), as the physics runs are.
#![warn(missing_docs)]

mod corner;
mod frame;
pub mod gp2d12;
pub mod odometry;
mod pose;
mod robot;
pub mod source;
pub mod spec;
pub mod truth;

pub use corner::{CornerEvent, CornerKind, ParseCornerKindError};
pub use frame::{MotorCommand, SensorFrame, FRAME_PERIOD_US, NUM_RANGERS};
pub use gp2d12::Reading;
pub use odometry::Odometry;
pub use pose::{wrap_angle, Pose2};
pub use robot::{Error, ErrorKind, ErrorType, Robot};
pub use spec::RobotSpec;
pub use truth::{GroundTruth, Truth};
