//! Planar geometry the recorder needs to draw a run: robot poses, sensor mounts, wall segments,
//! and their conversion to the 3-D poses Foxglove expects (z = 0, rotation about +z).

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

/// A planar pose: position (metres) and heading `theta` (radians, counter-clockwise from +x).
///
/// As a transform, `p` maps a point `q` given in the frame `p` to `p.position + R(θ)·q` in the
/// parent frame.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise positive.
    pub theta: f64,
}

impl Pose2 {
    /// The identity pose (origin, heading 0).
    pub const IDENTITY: Pose2 = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// The pose `(x, y, θ)`.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// `self ∘ other`: the pose `other`, given in frame `self`, expressed in `self`'s parent.
    #[must_use]
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2 {
            x: self.x + c * other.x - s * other.y,
            y: self.y + s * other.x + c * other.y,
            theta: self.theta + other.theta,
        }
    }

    /// The inverse transform: `p.compose(&p.inverse())` is the identity (up to rounding).
    #[must_use]
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2 {
            x: -(c * self.x + s * self.y),
            y: -(-s * self.x + c * self.y),
            theta: -self.theta,
        }
    }

    /// Whether every component is finite (JSON cannot carry NaN or infinity).
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// The pose in 3-D: `z = 0`, rotation `theta` about +z.
    pub fn to_foxglove(&self) -> foxglove::Pose {
        foxglove::Pose {
            position: foxglove::Vector3 {
                x: self.x,
                y: self.y,
                z: 0.0,
            },
            orientation: foxglove::Quaternion::from_yaw(self.theta),
        }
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
            prop_assert!(close(&p.compose(&p.inverse()), &Pose2::IDENTITY));
            prop_assert!(close(&p.inverse().compose(&p), &Pose2::IDENTITY));
            let r = Pose2::new(y, x2, t - t2);
            prop_assert!(close(&p.compose(&q).compose(&r), &p.compose(&q.compose(&r))));
        }

        // Invariant: the quaternion is unit length and encodes the heading.
        #[test]
        fn quaternion_is_unit_yaw(t in -20.0f64..20.0) {
            let q = Pose2::new(0.0, 0.0, t).to_foxglove().orientation;
            prop_assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
            prop_assert_eq!(q.x, 0.0);
            prop_assert_eq!(q.y, 0.0);
            let back = 2.0 * q.z.atan2(q.w);
            let d = (back - t).rem_euclid(std::f64::consts::TAU);
            prop_assert!(d < 1e-9 || std::f64::consts::TAU - d < 1e-9);
        }
    }
}
