//! Sensor frames and motor commands: exactly what the ATmega64 board exchanges with the host.
//!
//! No floating-point distance appears in a frame — converting ADC counts to metres is the
//! consumer's job, as it is on the real board.

use serde::{Deserialize, Serialize};

/// Number of Sharp GP2D12 rangers on the robot (Fig. 2 of the paper).
pub const NUM_RANGERS: usize = 5;

/// One sample of the board's sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SensorFrame {
    /// Sequence number, incremented by one per frame by the board; wraps at `u32::MAX`.
    /// A gap means frames were lost.
    pub seq: u32,
    /// Board time when the frame was sampled, microseconds since the board started.
    pub board_time_us: u64,
    /// Raw 10-bit ADC counts (0‥=1023) of the five rangers, in the order of the robot
    /// description's sensor list.
    pub ranges: [u16; NUM_RANGERS],
    /// Cumulative encoder counts of the left and right wheel (signed; forward is positive).
    pub encoders: [i32; 2],
}

/// Motor set-points sent to the board.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorCommand {
    /// Sequence number chosen by the host, incremented by one per command.
    pub seq: u32,
    /// Left and right wheel set-points as a fraction of the motor's maximum speed, in `[-1, 1]`
    /// (values outside are saturated by the back end). Positive drives the robot forward.
    pub wheels: [f32; 2],
}

impl MotorCommand {
    /// Both wheels stopped.
    pub const fn stop(seq: u32) -> Self {
        Self {
            seq,
            wheels: [0.0, 0.0],
        }
    }
}
