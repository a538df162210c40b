//! The [`Robot`] trait, in the style of `embedded-hal`: a tiny trait with an associated error type
//! whose errors map to a shared, non-exhaustive [`ErrorKind`], so generic code can react to "timed
//! out" or "disconnected" without knowing the back end.

use crate::{MotorCommand, SensorFrame};

/// What kind of failure a back end's error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum ErrorKind {
    /// No frame arrived within the back end's deadline (the link may come back).
    Timeout,
    /// The link to the robot is gone (port removed, board reset, …).
    Disconnected,
    /// A recorded or simulated run has no more frames: the normal end of a replay or a run limit.
    EndOfStream,
    /// The robot spoke something we could not understand (bad CRC, wrong protocol version, …).
    Protocol,
    /// Anything else.
    Other,
}

/// A back end's error.
pub trait Error: core::fmt::Debug + core::fmt::Display {
    /// Map the error to the shared kind.
    fn kind(&self) -> ErrorKind;
}

impl Error for core::convert::Infallible {
    fn kind(&self) -> ErrorKind {
        match *self {}
    }
}

/// Carries the error type of a back end.
pub trait ErrorType {
    /// Error returned by the back end's operations.
    type Error: Error;
}

/// A robot: yields sensor frames, accepts motor commands.
///
/// # Contract
/// - [`next_frame`](Robot::next_frame) blocks until the next frame is available (for a simulation:
///   advances simulated time until the board would send its next frame) and returns it. Frames come
///   in increasing `board_time_us`; `seq` increases by one per frame unless frames were lost.
/// - [`apply`](Robot::apply) sets the motor set-points, which hold until the next command. On the
///   board, motors stop by themselves if no command arrives for 200 ms.
/// - A simulation advances time only in `next_frame`, so a control loop that alternates
///   `next_frame` / `apply` is deterministic.
///
/// # For implementers
/// Return [`ErrorKind::EndOfStream`] when there is nothing more to yield (end of a replay, run
/// limit); never panic on bad data from the outside world. The run loop
/// (`cornerbot_testbed::robot_run::run_robot`) ends normally on `EndOfStream` and ends with an
/// error on any other kind, `Timeout` included: a back end whose link may come back should wait
/// or reconnect inside `next_frame` before giving up.
///
/// The loop calls `next_frame` first, then `apply` once per frame with the behaviours' command
/// for it. The simulation's first `next_frame` returns the state at time 0, before any command;
/// later ones advance one frame period ([`FRAME_PERIOD_US`](crate::FRAME_PERIOD_US)). A
/// simulated back end should saturate set-points to `[-1, 1]` and, to behave like the board,
/// stop the motors after [`Motors::command_timeout`](crate::spec::Motors::command_timeout)
/// without a command.
pub trait Robot: ErrorType {
    /// Wait for and return the next sensor frame.
    fn next_frame(&mut self) -> Result<SensorFrame, Self::Error>;
    /// Set the motor set-points.
    fn apply(&mut self, command: &MotorCommand) -> Result<(), Self::Error>;
}

impl<R: Robot + ?Sized> ErrorType for &mut R {
    type Error = R::Error;
}

impl<R: Robot + ?Sized> Robot for &mut R {
    fn next_frame(&mut self) -> Result<SensorFrame, Self::Error> {
        (**self).next_frame()
    }
    fn apply(&mut self, command: &MotorCommand) -> Result<(), Self::Error> {
        (**self).apply(command)
    }
}
