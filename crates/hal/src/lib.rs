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

pub use corner::{CornerEvent, CornerKind};
pub use frame::{MotorCommand, SensorFrame, FRAME_PERIOD_US, NUM_RANGERS};
pub use gp2d12::Reading;
pub use odometry::Odometry;
pub use pose::{wrap_angle, Pose2};
pub use robot::{Error, ErrorKind, ErrorType, Robot};
pub use spec::RobotSpec;
pub use truth::{GroundTruth, Truth};
