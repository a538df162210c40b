//! Topic names of the log's channels, in the order the recorder registers them.
//!
//! The `/cornerbot/*` channels carry what a replay needs, bit-exact; the others are Foxglove
//! views of the run. `FORMAT.md` documents each one.

/// Raw sensor frames (`cornerbot.SensorFrame`), one per frame.
pub const FRAMES: &str = "/cornerbot/frames";
/// Motor commands (`cornerbot.MotorCommand`), one per command sent.
pub const COMMANDS: &str = "/cornerbot/commands";
/// Corner events (`cornerbot.CornerEvent`), one per corner reached.
pub const CORNERS: &str = "/cornerbot/corners";
/// Mapper events (caller's schema, or `cornerbot.MapperEvent`).
pub const MAPPER: &str = "/cornerbot/mapper";
/// The frame tree world → odom → base_link → sensors (`foxglove.FrameTransforms`).
pub const TF: &str = "/tf";
/// Odometry estimate of the robot in `odom` (`foxglove.PoseInFrame`).
pub const ODOM: &str = "/odom";
/// True pose of the robot in `world`, simulation only (`foxglove.PoseInFrame`).
pub const GROUND_TRUTH: &str = "/ground_truth";
/// Walls of the world (`foxglove.SceneUpdate`).
pub const SCENE_WALLS: &str = "/scene/walls";
/// The topological map, hypotheses and accepted closure (`foxglove.SceneUpdate`).
pub const SCENE_MAP: &str = "/scene/map";
/// Behaviour and mapper log lines (`foxglove.Log`).
pub const LOG: &str = "/log";
/// Prefix of the per-ranger scan topics: `/scan/<sensor name>` (`foxglove.LaserScan`).
pub const SCAN_PREFIX: &str = "/scan/";

/// Frame ids of the frame tree.
pub mod frame {
    /// The world (simulation ground truth; identity to `odom` on the board).
    pub const WORLD: &str = "world";
    /// Where odometry started.
    pub const ODOM: &str = "odom";
    /// The robot body.
    pub const BASE_LINK: &str = "base_link";
}

/// The scan topic of the sensor `name`.
pub fn scan(name: &str) -> String {
    format!("{SCAN_PREFIX}{name}")
}
