//! The JSON Schemas of the log's channels, embedded from `schemas/` (written by
//! `schemas/generate.py`). Foxglove identifies its well-known types by these schema names.

use std::borrow::Cow;

/// A JSON Schema (MCAP schema encoding `jsonschema`) and the name it is registered under.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JsonSchema {
    /// Schema name, e.g. `"foxglove.LaserScan"` or `"cornerbot.SensorFrame"`.
    pub name: Cow<'static, str>,
    /// The schema document, JSON text.
    pub json: Cow<'static, str>,
}

impl JsonSchema {
    /// A schema known at compile time.
    pub const fn embedded(name: &'static str, json: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(name),
            json: Cow::Borrowed(json),
        }
    }

    /// A schema given at run time (e.g. the mapper's own event schema).
    pub fn new(name: impl Into<String>, json: impl Into<String>) -> Self {
        Self {
            name: Cow::Owned(name.into()),
            json: Cow::Owned(json.into()),
        }
    }
}

/// MCAP schema encoding of every schema here.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP message encoding of every channel here.
pub const MESSAGE_ENCODING: &str = "json";

macro_rules! embedded {
    ($($(#[$meta:meta])* $konst:ident = $name:literal;)*) => {
        $(
            $(#[$meta])*
            pub const $konst: JsonSchema = JsonSchema::embedded(
                $name,
                include_str!(concat!("../schemas/", $name, ".json")),
            );
        )*
        /// Every embedded schema, in the order the recorder registers them.
        pub const ALL: &[JsonSchema] = &[$($konst),*];
    };
}

embedded! {
    /// Raw sensor frames, `hal::SensorFrame`.
    SENSOR_FRAME = "cornerbot.SensorFrame";
    /// Motor commands, `hal::MotorCommand`.
    MOTOR_COMMAND = "cornerbot.MotorCommand";
    /// Corner events, `hal::CornerEvent`.
    CORNER_EVENT = "cornerbot.CornerEvent";
    /// Generic mapper events: any JSON object.
    MAPPER_EVENT = "cornerbot.MapperEvent";
    /// `foxglove.FrameTransforms`.
    FRAME_TRANSFORMS = "foxglove.FrameTransforms";
    /// `foxglove.PoseInFrame`.
    POSE_IN_FRAME = "foxglove.PoseInFrame";
    /// `foxglove.LaserScan`.
    LASER_SCAN = "foxglove.LaserScan";
    /// `foxglove.SceneUpdate`.
    SCENE_UPDATE = "foxglove.SceneUpdate";
    /// `foxglove.Log`.
    LOG = "foxglove.Log";
}
