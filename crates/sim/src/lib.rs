//! `sim` — the simulation back ends of cornerbot.
//!
//! - [`ideal`]: the idealised traversal simulator of the paper's experiments (Sec. IV): walks the
//!   ground-truth corner sequence of a world lap after lap and emits corner events with the paper's
//!   error model.
//! - [`physics`]: the rapier2d back end: the 20 cm chassis, five GP2D12 rangers, 256-CPR encoders,
//!   wheel slip, implementing `hal::Robot`.
#![warn(missing_docs)]

pub mod ideal;
pub mod physics;
