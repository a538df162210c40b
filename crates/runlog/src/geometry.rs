//! Planar geometry the recorder needs to draw a run: sensor mounts, wall segments, and the
//! conversion of `hal::Pose2` to the 3-D poses Foxglove expects (z = 0, rotation about +z).

use hal::spec::RobotSpec;
use hal::Pose2;
use serde::{Deserialize, Serialize};

use crate::foxglove;

/// A point in the plane, metres.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Point2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

impl Point2 {
    /// The point `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
}

/// A straight wall segment from `a` to `b`, metres.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Segment {
    /// One end.
    pub a: Point2,
    /// The other end.
    pub b: Point2,
}

/// The inverse transform of `p`: `p.compose(&inverse(&p))` is the identity (up to rounding).
pub fn inverse(p: &Pose2) -> Pose2 {
    let (s, c) = p.theta.sin_cos();
    Pose2 {
        x: -(c * p.x + s * p.y),
        y: -(-s * p.x + c * p.y),
        theta: -p.theta,
    }
}

/// Whether every component of `p` is finite (JSON cannot carry NaN or infinity).
pub fn is_finite(p: &Pose2) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()
}

/// `p` in 3-D: `z = 0`, rotation `theta` about +z.
pub fn to_foxglove(p: &Pose2) -> foxglove::Pose {
    foxglove::Pose {
        position: foxglove::Vector3 {
            x: p.x,
            y: p.y,
            z: 0.0,
        },
        orientation: foxglove::Quaternion::from_yaw(p.theta),
    }
}

/// Where a ranger sits on the robot: its Foxglove frame name and pose in `base_link`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorMount {
    /// Frame id of the sensor (also names its scan topic `/scan/<name>`), e.g. `"ir_front"`.
    /// Letters, digits, `_` and `-` only.
    pub name: String,
    /// Pose of the sensor in `base_link`; the beam points along the sensor's +x.
    pub pose: Pose2,
}

impl SensorMount {
    /// The mount of a ranger of the robot description.
    pub fn from_spec(mount: &hal::spec::SensorMount) -> Self {
        Self {
            name: mount.name.clone(),
            pose: Pose2::new(mount.x, mount.y, mount.heading()),
        }
    }

    /// Every ranger of the robot description, in `SensorFrame::ranges` order.
    pub fn all_from(spec: &RobotSpec) -> Vec<Self> {
        spec.sensors.iter().map(Self::from_spec).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: &Pose2, b: &Pose2) -> bool {
        let d = (a.theta - b.theta).rem_euclid(std::f64::consts::TAU);
        (a.x - b.x).abs() < 1e-9
            && (a.y - b.y).abs() < 1e-9
            && (d < 1e-9 || std::f64::consts::TAU - d < 1e-9)
    }

    proptest! {
        // Invariant: p ∘ p⁻¹ = p⁻¹ ∘ p = identity, and composition is associative.
        #[test]
        fn inverse_and_compose(
            x in -10.0f64..10.0, y in -10.0f64..10.0, t in -7.0f64..7.0,
            x2 in -10.0f64..10.0, y2 in -10.0f64..10.0, t2 in -7.0f64..7.0,
        ) {
            let p = Pose2::new(x, y, t);
            let q = Pose2::new(x2, y2, t2);
            let id = Pose2::default();
            prop_assert!(close(&p.compose(&inverse(&p)), &id));
            prop_assert!(close(&inverse(&p).compose(&p), &id));
            let r = Pose2::new(y, x2, t - t2);
            prop_assert!(close(&p.compose(&q).compose(&r), &p.compose(&q.compose(&r))));
        }

        // Invariant: the quaternion is unit length and encodes the heading.
        #[test]
        fn quaternion_is_unit_yaw(t in -20.0f64..20.0) {
            let q = to_foxglove(&Pose2::new(0.0, 0.0, t)).orientation;
            prop_assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
            prop_assert_eq!(q.x, 0.0);
            prop_assert_eq!(q.y, 0.0);
            let back = 2.0 * q.z.atan2(q.w);
            let d = (back - t).rem_euclid(std::f64::consts::TAU);
            prop_assert!(d < 1e-9 || std::f64::consts::TAU - d < 1e-9);
        }
    }
}
