//! Foxglove's well-known message types, as the JSON the recorder writes.
//!
//! Field names and layout follow Foxglove's schemas of the same name (`foxglove.LaserScan`, …),
//! so Foxglove recognises the channels by schema name and shows them without configuration. Only
//! the fields cornerbot uses are modelled; the embedded JSON Schemas in `schemas/` describe
//! exactly these structs. Timestamps are `{sec, nsec}`.

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A point in time: seconds and nanoseconds (`nsec < 1e9`) of log time.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nsec: u32,
}

impl Timestamp {
    /// The timestamp of a log time given in nanoseconds.
    pub const fn from_nanos(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Back to nanoseconds (saturating).
    pub const fn as_nanos(&self) -> u64 {
        self.sec
            .saturating_mul(1_000_000_000)
            .saturating_add(self.nsec as u64)
    }
}

/// A signed span of time; Foxglove's `duration`. Zero means "forever" for entity lifetimes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i64,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nsec: u32,
}

/// A 3-D vector, metres (`foxglove.Vector3`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A 3-D point, metres (`foxglove.Point3`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Point3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A rotation (`foxglove.Quaternion`, unit length).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A rotation by `yaw` radians about +z.
    pub fn from_yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// Position and orientation (`foxglove.Pose`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    /// Position, metres.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// An RGBA colour, components in `[0, 1]` (`foxglove.Color`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (1 = opaque).
    pub a: f64,
}

impl Color {
    /// The colour `(r, g, b, a)`.
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Self { r, g, b, a }
    }
}

/// The pose of `child_frame_id` in `parent_frame_id` (`foxglove.FrameTransform`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameTransform {
    /// Time of validity.
    pub timestamp: Timestamp,
    /// Parent frame.
    pub parent_frame_id: String,
    /// Child frame.
    pub child_frame_id: String,
    /// Child origin in the parent, metres.
    pub translation: Vector3,
    /// Child orientation in the parent.
    pub rotation: Quaternion,
}

/// Several transforms at once (`foxglove.FrameTransforms`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct FrameTransforms {
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

/// A timestamped pose in a frame (`foxglove.PoseInFrame`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct PoseInFrame {
    /// Time of validity.
    pub timestamp: Timestamp,
    /// Frame the pose is given in.
    pub frame_id: String,
    /// The pose.
    pub pose: Pose,
}

/// A planar range scan (`foxglove.LaserScan`); cornerbot writes one single-beam scan per ranger,
/// its reading twice (Foxglove does not draw a scan of one beam: see `encode::single_beam_scan`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    /// Time of the reading.
    pub timestamp: Timestamp,
    /// Frame of the sensor.
    pub frame_id: String,
    /// Origin of the scan in `frame_id`.
    pub pose: Pose,
    /// Bearing of the first beam, radians.
    pub start_angle: f64,
    /// Bearing of the last beam, radians.
    pub end_angle: f64,
    /// Ranges, metres; cornerbot writes `[range, range]`, or `[]` without a valid reading.
    pub ranges: Vec<f64>,
    /// Intensities; cornerbot leaves this empty.
    pub intensities: Vec<f64>,
}

macro_rules! int_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident = $value:literal,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vmeta])* $variant = $value,)*
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_u8(*self as u8)
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                match u8::deserialize(d)? {
                    $($value => Ok($name::$variant),)*
                    other => Err(serde::de::Error::custom(format_args!(
                        concat!("{} is not a ", stringify!($name)), other
                    ))),
                }
            }
        }
    };
}

int_enum! {
    /// Severity of a [`Log`] line (`foxglove.LogLevel`), written as its number.
    LogLevel {
        /// Unknown.
        Unknown = 0,
        /// Debug.
        Debug = 1,
        /// Info.
        Info = 2,
        /// Warning.
        Warning = 3,
        /// Error.
        Error = 4,
        /// Fatal.
        Fatal = 5,
    }
}

int_enum! {
    /// How a [`LinePrimitive`]'s points are joined (`foxglove.LineType`).
    LineType {
        /// 0-1, 1-2, …
        LineStrip = 0,
        /// 0-1, 1-2, …, (n-1)-0
        LineLoop = 1,
        /// 0-1, 2-3, …
        LineList = 2,
    }
}

int_enum! {
    /// What a [`SceneEntityDeletion`] removes (`foxglove.SceneEntityDeletionType`).
    SceneEntityDeletionType {
        /// The entity with the given id.
        MatchingId = 0,
        /// Every entity on the topic.
        All = 1,
    }
}

/// A log line (`foxglove.Log`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Log {
    /// Time of the event.
    pub timestamp: Timestamp,
    /// Severity.
    pub level: LogLevel,
    /// The message.
    pub message: String,
    /// Source: the behaviour or mapper component.
    pub name: String,
    /// Source file (may be empty).
    pub file: String,
    /// Source line (0: unknown).
    pub line: u32,
}

/// A key and its value (`foxglove.KeyValuePair`).
#[derive(Clone, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// An arrow (`foxglove.ArrowPrimitive`); identity orientation points along +x.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArrowPrimitive {
    /// Tail position and direction.
    pub pose: Pose,
    /// Shaft length, metres.
    pub shaft_length: f64,
    /// Shaft diameter, metres.
    pub shaft_diameter: f64,
    /// Head length, metres.
    pub head_length: f64,
    /// Head diameter, metres.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// A sphere or ellipsoid (`foxglove.SpherePrimitive`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameter along each axis, metres.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// Points joined by lines (`foxglove.LinePrimitive`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinePrimitive {
    /// How the points are joined.
    #[serde(rename = "type")]
    pub line_type: LineType,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness (metres, or pixels if `scale_invariant`).
    pub thickness: f64,
    /// Thickness in screen pixels.
    pub scale_invariant: bool,
    /// The points.
    pub points: Vec<Point3>,
    /// Colour of the whole line (unless `colors` is non-empty).
    pub color: Color,
    /// Per-point colours.
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all in order).
    pub indices: Vec<u32>,
}

/// A text label (`foxglove.TextPrimitive`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TextPrimitive {
    /// Centre of the text.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Font size (metres, or pixels if `scale_invariant`).
    pub font_size: f64,
    /// Font size in screen pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// A visual element made of primitives sharing one frame (`foxglove.SceneEntity`).
///
/// Foxglove requires every primitive array; cornerbot draws with arrows, spheres, lines and
/// texts and leaves the other kinds empty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Timestamp,
    /// Frame of reference.
    pub frame_id: String,
    /// Id; an entity replaces an earlier one on the same topic with the same id.
    pub id: String,
    /// Time after which the entity disappears; zero keeps it until replaced.
    pub lifetime: Duration,
    /// Follow `frame_id` as it moves.
    pub frame_locked: bool,
    /// Key-value pairs shown when the entity is selected.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Cubes (unused: empty).
    pub cubes: Vec<serde_json::Value>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders (unused: empty).
    pub cylinders: Vec<serde_json::Value>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists (unused: empty).
    pub triangles: Vec<serde_json::Value>,
    /// Text labels.
    pub texts: Vec<TextPrimitive>,
    /// Models (unused: empty).
    pub models: Vec<serde_json::Value>,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id` at `timestamp`, living until replaced.
    pub fn new(timestamp: Timestamp, frame_id: &str, id: &str) -> Self {
        SceneEntity {
            timestamp,
            frame_id: frame_id.to_owned(),
            id: id.to_owned(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// Removes entities published earlier on the same topic (`foxglove.SceneEntityDeletion`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEntityDeletion {
    /// Only entities older than this are deleted.
    pub timestamp: Timestamp,
    /// What to delete.
    #[serde(rename = "type")]
    pub deletion_type: SceneEntityDeletionType,
    /// Entity id (for [`SceneEntityDeletionType::MatchingId`]).
    pub id: String,
}

/// Entities to add or replace and entities to delete (`foxglove.SceneUpdate`).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneUpdate {
    /// Deletions, applied before `entities`.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities.
    pub entities: Vec<SceneEntity>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_splits_nanoseconds() {
        let t = Timestamp::from_nanos(12_345_678_901);
        assert_eq!(
            t,
            Timestamp {
                sec: 12,
                nsec: 345_678_901
            }
        );
        assert_eq!(t.as_nanos(), 12_345_678_901);
        assert_eq!(
            serde_json::to_string(&t).unwrap(),
            r#"{"sec":12,"nsec":345678901}"#
        );
    }

    #[test]
    fn enums_are_numbers() {
        assert_eq!(serde_json::to_string(&LogLevel::Warning).unwrap(), "3");
        assert_eq!(
            serde_json::from_str::<LineType>("2").unwrap(),
            LineType::LineList
        );
        assert!(serde_json::from_str::<LogLevel>("9").is_err());
    }
}
