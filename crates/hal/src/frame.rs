//! Sensor frames and motor commands: exactly what the ATmega64 board exchanges with the host.
//!
//! No floating-point distance appears in a frame — converting ADC counts to metres is the
//! consumer's job, as it is on the real board.

use serde::{Deserialize, Serialize};

/// Number of Sharp GP2D12 rangers on the robot (Fig. 2 of the paper).
pub const NUM_RANGERS: usize = 5;

/// The board's sensor frame period, microseconds (20 ms, `crates/firmware-bridge/PROTOCOL.md`).
/// The behaviours count frames (`interior_frames`, `exterior_frames`) and are tuned at this rate,
/// so a back end of one's own should yield frames about this far apart in `board_time_us`.
pub const FRAME_PERIOD_US: u64 = 20_000;

/// One sample of the board's sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SensorFrame {
    /// Sequence number, incremented by one per frame by the board; wraps at `u32::MAX`.
    /// A gap means frames were lost. Any start value will do (the board and the simulation
    /// start at 0); the run loop does not read it.
    pub seq: u32,
    /// Board time when the frame was sampled, microseconds since the board started; it must not
    /// decrease. The run loop stamps everything with it (`board_time_us · 1000` ns) and measures
    /// its time limit from the first frame's, so it need not start at 0.
    pub board_time_us: u64,
    /// Raw 10-bit ADC counts (0‥=1023) of the five rangers, in the order of the robot
    /// description's sensor list — not volts: [`RobotSpec::reading`](crate::RobotSpec::reading)
    /// classifies a count, [`RobotSpec::ranger_counts`](crate::RobotSpec::ranger_counts)
    /// computes the counts a simulated robot reads.
    pub ranges: [u16; NUM_RANGERS],
    /// Cumulative encoder counts of the left and right wheel since power-up (signed; forward is
    /// positive; wraps like a 32-bit counter, and consumers take wrapping deltas,
    /// [`count_delta`](crate::odometry::count_delta)). A simulated back end:
    /// [`Wheels::encoder_count`](crate::spec::Wheels::encoder_count).
    pub encoders: [i32; 2],
}

/// Motor set-points sent to the board.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorCommand {
    /// Sequence number chosen by the host, incremented by one per command.
    pub seq: u32,
    /// Left and right wheel set-points as a fraction of the motor's maximum speed, in `[-1, 1]`
    /// (values outside are saturated by the back end). Positive drives the robot forward. A NaN
    /// set-point stops that wheel, the safe value: the physics back end and the board bridge
    /// both do so, and a back end of one's own should too.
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
