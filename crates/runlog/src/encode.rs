//! Hand-written JSON text of the messages the recorder writes many times a second — raw frames,
//! commands, poses, transforms, single-beam scans — straight into a byte buffer.
//!
//! The text is exactly what `serde_json::to_writer` writes for the same values (same field order,
//! compact form; numbers through serde_json's own [`CompactFormatter`], so floats are the same
//! shortest round-trip digits and non-finite floats are `null`). The tests check it against
//! serde_json on random values, so the messages stay valid for their schemas and a log is the same
//! whichever path wrote it. Only the per-message work differs: no serializer state machine, and
//! the constant parts (keys, frame ids) are copied as pre-escaped byte strings.

use hal::{MotorCommand, SensorFrame};
use serde_json::ser::{CompactFormatter, Formatter};

use crate::foxglove::{Pose, Quaternion, Timestamp, Vector3};

/// `Vec<u8>` as `io::Write` never fails, so the formatter's `io::Result` carries nothing.
#[inline]
fn num(
    out: &mut Vec<u8>,
    f: impl FnOnce(&mut CompactFormatter, &mut Vec<u8>) -> std::io::Result<()>,
) {
    let _ = f(&mut CompactFormatter, out);
}

#[inline]
fn u64(out: &mut Vec<u8>, v: u64) {
    num(out, |f, w| f.write_u64(w, v));
}

#[inline]
fn u32(out: &mut Vec<u8>, v: u32) {
    num(out, |f, w| f.write_u32(w, v));
}

#[inline]
fn u16(out: &mut Vec<u8>, v: u16) {
    num(out, |f, w| f.write_u16(w, v));
}

#[inline]
fn i32(out: &mut Vec<u8>, v: i32) {
    num(out, |f, w| f.write_i32(w, v));
}

/// A float as serde_json writes it: shortest round-trip digits, `null` when not finite. The
/// zeros and ones of planar poses (z, and x, y of a yaw-only rotation) are written directly.
#[inline]
fn f64(out: &mut Vec<u8>, v: f64) {
    if v.to_bits() == 0 {
        out.extend_from_slice(b"0.0");
    } else if v == 1.0 {
        out.extend_from_slice(b"1.0");
    } else if v.is_finite() {
        num(out, |f, w| f.write_f64(w, v));
    } else {
        out.extend_from_slice(b"null");
    }
}

#[inline]
fn f32(out: &mut Vec<u8>, v: f32) {
    if v.is_finite() {
        num(out, |f, w| f.write_f32(w, v));
    } else {
        out.extend_from_slice(b"null");
    }
}

/// A JSON string literal of `s`, quotes included, escaped as serde_json escapes it.
pub(crate) fn string_literal(s: &str) -> Vec<u8> {
    // Serialising a `str` cannot fail.
    serde_json::to_vec(s).unwrap_or_else(|_| b"\"\"".to_vec())
}

/// `hal::SensorFrame`: `{"seq":…,"board_time_us":…,"ranges":[…],"encoders":[…]}`.
pub(crate) fn sensor_frame(out: &mut Vec<u8>, frame: &SensorFrame) {
    out.extend_from_slice(b"{\"seq\":");
    u32(out, frame.seq);
    out.extend_from_slice(b",\"board_time_us\":");
    u64(out, frame.board_time_us);
    out.extend_from_slice(b",\"ranges\":[");
    for (i, &r) in frame.ranges.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        u16(out, r);
    }
    out.extend_from_slice(b"],\"encoders\":[");
    for (i, &e) in frame.encoders.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        i32(out, e);
    }
    out.extend_from_slice(b"]}");
}

/// Append the JSON text the recorder writes for `command` to `out`:
/// `{"seq":…,"wheels":[…,…]}`, serde_json's compact text with floats in shortest round-trip
/// form. Reading it back gives the same bits, so two equal texts are the same command (how a
/// replay compares its commands with the recorded ones without decoding them).
pub fn motor_command(out: &mut Vec<u8>, command: &MotorCommand) {
    out.extend_from_slice(b"{\"seq\":");
    u32(out, command.seq);
    out.extend_from_slice(b",\"wheels\":[");
    for (i, &w) in command.wheels.iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        f32(out, w);
    }
    out.extend_from_slice(b"]}");
}

#[inline]
fn timestamp(out: &mut Vec<u8>, t: Timestamp) {
    out.extend_from_slice(b"{\"sec\":");
    u64(out, t.sec);
    out.extend_from_slice(b",\"nsec\":");
    u32(out, t.nsec);
    out.push(b'}');
}

#[inline]
fn vector3(out: &mut Vec<u8>, v: &Vector3) {
    out.extend_from_slice(b"{\"x\":");
    f64(out, v.x);
    out.extend_from_slice(b",\"y\":");
    f64(out, v.y);
    out.extend_from_slice(b",\"z\":");
    f64(out, v.z);
    out.push(b'}');
}

#[inline]
fn quaternion(out: &mut Vec<u8>, q: &Quaternion) {
    out.extend_from_slice(b"{\"x\":");
    f64(out, q.x);
    out.extend_from_slice(b",\"y\":");
    f64(out, q.y);
    out.extend_from_slice(b",\"z\":");
    f64(out, q.z);
    out.extend_from_slice(b",\"w\":");
    f64(out, q.w);
    out.push(b'}');
}

#[inline]
fn pose(out: &mut Vec<u8>, p: &Pose) {
    out.extend_from_slice(b"{\"position\":");
    vector3(out, &p.position);
    out.extend_from_slice(b",\"orientation\":");
    quaternion(out, &p.orientation);
    out.push(b'}');
}

/// `foxglove.PoseInFrame`; `frame_id` is a JSON string literal ([`string_literal`]).
pub(crate) fn pose_in_frame(out: &mut Vec<u8>, stamp: Timestamp, frame_id: &[u8], p: &Pose) {
    out.extend_from_slice(b"{\"timestamp\":");
    timestamp(out, stamp);
    out.extend_from_slice(b",\"frame_id\":");
    out.extend_from_slice(frame_id);
    out.extend_from_slice(b",\"pose\":");
    pose(out, p);
    out.push(b'}');
}

/// One `foxglove.FrameTransform` of [`frame_transforms`]; ids are JSON string literals.
pub(crate) struct Transform<'a> {
    pub parent: &'a [u8],
    pub child: &'a [u8],
    pub pose: Pose,
}

/// `foxglove.FrameTransforms` with every transform stamped `stamp`.
pub(crate) fn frame_transforms<'a>(
    out: &mut Vec<u8>,
    stamp: Timestamp,
    transforms: impl IntoIterator<Item = &'a Transform<'a>>,
) {
    out.extend_from_slice(b"{\"transforms\":[");
    for (i, t) in transforms.into_iter().enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(b"{\"timestamp\":");
        timestamp(out, stamp);
        out.extend_from_slice(b",\"parent_frame_id\":");
        out.extend_from_slice(t.parent);
        out.extend_from_slice(b",\"child_frame_id\":");
        out.extend_from_slice(t.child);
        out.extend_from_slice(b",\"translation\":");
        vector3(out, &t.pose.position);
        out.extend_from_slice(b",\"rotation\":");
        quaternion(out, &t.pose.orientation);
        out.push(b'}');
    }
    out.extend_from_slice(b"]}");
}

/// A single-beam `foxglove.LaserScan` in the sensor's own frame (identity pose, zero angles):
/// `ranges` is `[range, range]`, or `[]` without a reading; `frame_id` is a JSON string literal.
/// The reading is written twice because Foxglove spaces beams by
/// `(end_angle - start_angle) / (ranges.len() - 1)`: one beam gives 0/0 and is not drawn.
pub(crate) fn single_beam_scan(
    out: &mut Vec<u8>,
    stamp: Timestamp,
    frame_id: &[u8],
    range: Option<f64>,
) {
    out.extend_from_slice(b"{\"timestamp\":");
    timestamp(out, stamp);
    out.extend_from_slice(b",\"frame_id\":");
    out.extend_from_slice(frame_id);
    // The identity pose and zero angles (`pose(out, &Pose::default())` and two `0.0`s).
    out.extend_from_slice(
        b",\"pose\":{\"position\":{\"x\":0.0,\"y\":0.0,\"z\":0.0},\
          \"orientation\":{\"x\":0.0,\"y\":0.0,\"z\":0.0,\"w\":1.0}},\
          \"start_angle\":0.0,\"end_angle\":0.0,\"ranges\":[",
    );
    if let Some(r) = range {
        f64(out, r);
        out.push(b',');
        f64(out, r);
    }
    out.extend_from_slice(b"],\"intensities\":[]}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foxglove::{FrameTransform, FrameTransforms, LaserScan, PoseInFrame};
    use proptest::prelude::*;

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            -10.0f64..10.0,
            Just(0.0),
            Just(-0.0),
            Just(1.0),
        ]
    }

    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            any::<u32>().prop_map(f32::from_bits),
            -1.0f32..1.0,
            Just(-0.0),
        ]
    }

    fn any_pose() -> impl Strategy<Value = Pose> {
        prop::array::uniform7(any_f64()).prop_map(|v| Pose {
            position: Vector3 {
                x: v[0],
                y: v[1],
                z: v[2],
            },
            orientation: Quaternion {
                x: v[3],
                y: v[4],
                z: v[5],
                w: v[6],
            },
        })
    }

    fn text(f: impl FnOnce(&mut Vec<u8>)) -> String {
        let mut out = Vec::new();
        f(&mut out);
        String::from_utf8(out).unwrap()
    }

    proptest! {
        // Invariant: each writer gives serde_json's text for the same value, byte for byte.
        #[test]
        fn frames_and_commands_are_serde_json_text(
            seq in any::<u32>(), t in any::<u64>(), ranges in any::<[u16; 5]>(),
            encoders in any::<[i32; 2]>(), l in any_f32(), r in any_f32(),
        ) {
            let f = SensorFrame { seq, board_time_us: t, ranges, encoders };
            prop_assert_eq!(text(|o| sensor_frame(o, &f)), serde_json::to_string(&f).unwrap());
            let c = MotorCommand { seq, wheels: [l, r] };
            prop_assert_eq!(text(|o| motor_command(o, &c)), serde_json::to_string(&c).unwrap());
        }

        #[test]
        fn views_are_serde_json_text(
            ns in any::<u64>(), p in any_pose(), q in any_pose(), range in prop::option::of(any_f64()),
            name in "[A-Za-z0-9_-]{1,12}|\"\\\\ é\n",
        ) {
            let stamp = Timestamp::from_nanos(ns);
            let id = string_literal(&name);
            let want = PoseInFrame { timestamp: stamp, frame_id: name.clone(), pose: p };
            prop_assert_eq!(
                text(|o| pose_in_frame(o, stamp, &id, &p)),
                serde_json::to_string(&want).unwrap()
            );

            let (world, odom) = (string_literal("world"), string_literal("odom"));
            let ts = [
                Transform { parent: &world, child: &odom, pose: p },
                Transform { parent: &odom, child: &id, pose: q },
            ];
            let want = FrameTransforms {
                transforms: [("world", "odom", p), ("odom", name.as_str(), q)]
                    .into_iter()
                    .map(|(a, b, pose)| FrameTransform {
                        timestamp: stamp,
                        parent_frame_id: a.into(),
                        child_frame_id: b.into(),
                        translation: pose.position,
                        rotation: pose.orientation,
                    })
                    .collect(),
            };
            prop_assert_eq!(
                text(|o| frame_transforms(o, stamp, &ts)),
                serde_json::to_string(&want).unwrap()
            );

            let want = LaserScan {
                timestamp: stamp,
                frame_id: name.clone(),
                ranges: range.map(|r| vec![r, r]).unwrap_or_default(),
                ..LaserScan::default()
            };
            prop_assert_eq!(
                text(|o| single_beam_scan(o, stamp, &id, range)),
                serde_json::to_string(&want).unwrap()
            );
        }
    }
}
