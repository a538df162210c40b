//! `hal` — the one robot interface of cornerbot.
//!
//! Every back end (the rapier2d simulation, a replayed log, the ATmega64 board over a serial line)
//! implements [`Robot`]. Everything above it — behaviours, the mapper, the recorder — is generic over
//! it and cannot tell the back ends apart. This crate depends on no other crate of ours; it is the
//! shared vocabulary of the project (frames, motor commands, corner events).
#![warn(missing_docs)]

mod corner;
mod frame;
mod robot;

pub use corner::{CornerEvent, CornerKind};
pub use frame::{MotorCommand, SensorFrame, NUM_RANGERS};
pub use robot::{Error, ErrorKind, ErrorType, Robot};
