//! `hal` — the one robot interface of cornerbot.
//!
//! Every back end (the rapier2d simulation, a replayed log, the ATmega64 board over a serial line)
//! implements [`Robot`]. Everything above it — behaviours, the mapper, the recorder — is generic over
//! it and cannot tell the back ends apart. This crate depends on no other crate of ours; it is the
//! shared vocabulary of the project (frames, motor commands, corner events) and holds the models
//! every consumer of raw frames needs: the robot description ([`spec`]), the GP2D12 ranger
//! ([`gp2d12`]) and encoder dead reckoning ([`odometry`]).
#![warn(missing_docs)]

mod corner;
mod frame;
pub mod gp2d12;
pub mod odometry;
mod pose;
mod robot;
pub mod source;
pub mod spec;

pub use corner::{CornerEvent, CornerKind};
pub use frame::{MotorCommand, SensorFrame, NUM_RANGERS};
pub use gp2d12::Reading;
pub use odometry::Odometry;
pub use pose::{wrap_angle, Pose2};
pub use robot::{Error, ErrorKind, ErrorType, Robot};
pub use spec::RobotSpec;
