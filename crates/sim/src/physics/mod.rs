//! The rapier2d physics back end: the paper's 20 cm robot — a dynamic chassis body, motors with
//! lag and saturation, 256-CPR encoders counting wheel rotation, wheel slip, five GP2D12 rangers
//! by ray casting — in a `world::World`, behind `hal::Robot`.
//!
//! What it yields is exactly what the ATmega64 board sends (`hal::SensorFrame`: raw 10-bit
//! counts, cumulative encoder counts); ground truth is beside it ([`PhysicsRobot::truth`], also
//! through `hal::GroundTruth`), never through `hal::Robot`.
//!
//! - [`noise`]: [`NoiseParams`] and the named [`NoiseProfile`]s (`ideal`, `paper`, `hard-floor`,
//!   `carpet`).
//! - drive train (motor lag, encoders, slip) and rangers (timing, rays, voltage, ADC): private,
//!   documented in their modules.
//! - [`start_blocked`] / [`default_start_pose`]: where the robot may start.
//!
//! Determinism: every random number comes from one `ChaCha8Rng` seeded from
//! [`PhysicsConfig::seed`]; rapier is deterministic for one binary and insertion order. The same
//! world, robot, start, configuration and seed give bit-identical frames.

mod drive;
pub mod noise;
mod ranger;
mod robot;
mod walls;

/// Ground truth, defined in `hal` (any back end may know it); re-exported where it began.
pub use hal::{GroundTruth, Truth};
pub use noise::{NoiseParams, NoiseProfile};
pub use ranger::{UPDATE_PERIOD_MEAN, UPDATE_PERIOD_SPREAD};
pub use robot::{
    BuildError, PhysicsConfig, PhysicsError, PhysicsRobot, MAX_FRAMES, MAX_FRAME_PERIOD_US,
    MAX_STEPS, MIN_FRAME_PERIOD_US,
};
pub use walls::{default_start_pose, start_blocked, START_CLEARANCE};
