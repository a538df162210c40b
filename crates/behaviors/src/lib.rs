//! `behaviors` — what the robot does between corners, and how it knows it reached one.
//!
//! A [`WallFollower`] is fed one `hal::SensorFrame` per control step and returns a
//! `hal::MotorCommand`, and at each corner a `hal::CornerEvent` for the mapper: wall following on
//! a chosen side from the side and diagonal GP2D12 rangers (module `wall_follow`), interior corners
//! (wall ahead) and exterior corners (followed wall lost) confirmed over consecutive frames, the
//! turn in place or the arc round the corner, and the encoder odometry of the edge just travelled
//! (`hal::odometry`). The paper's robot uses "wall-following and other behaviors" whose details
//! are in its reference \[5\] (Sec. I, IV); this crate is our reading.
//!
//! Pure: no clock, no I/O, no printing; the same frames always give the same commands and events.
//! Everything is computed from the classified readings (`hal::gp2d12`), never from ground truth.
//!
//! - [`params`] — [`BehaviorParams`] and [`Side`].
//! - `wall_follow` (private) — the control law, documented in its module.
//! - [`follower`] — the state machine, the corner-event definition, [`Step`] and [`Phase`].
//! - `drift` (private) — the odometry heading drift measured along a straight wall.
#![warn(missing_docs)]

mod drift;
pub mod follower;
mod hysteresis;
pub mod params;
mod wall;
mod wall_follow;

pub use follower::{Phase, Step, WallFollower, MIN_PATH_LENGTH};
pub use params::{BehaviorParams, ParamError, Side};
