//! A planar pose (position and heading), the common currency of odometry, sensor mounts and the
//! simulators' ground truth.

use serde::{Deserialize, Serialize};

/// Position (metres) and heading (radians, counter-clockwise from +x) in a plane.
///
/// Headings are not wrapped: odometry keeps the cumulative heading so that turns over several
/// laps stay visible. Use [`wrap_angle`] when a value in `(-π, π]` is wanted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from +x.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its parts.
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The point `p` given in this pose's frame, expressed in the outer frame.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// `other` (given in this pose's frame) expressed in the outer frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let [x, y] = self.transform_point([other.x, other.y]);
        Pose2::new(x, y, self.theta + other.theta)
    }
}

/// `a` wrapped into `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a.rem_euclid(TAU);
    if w > PI {
        w - TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn compose_rotates_then_translates() {
        let a = Pose2::new(1.0, 2.0, FRAC_PI_2);
        let b = a.compose(&Pose2::new(1.0, 0.0, 0.5));
        assert!((b.x - 1.0).abs() < 1e-12 && (b.y - 3.0).abs() < 1e-12);
        assert!((b.theta - (FRAC_PI_2 + 0.5)).abs() < 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        for k in -20..20 {
            let a = k as f64 * 0.77;
            let w = wrap_angle(a);
            assert!(w > -std::f64::consts::PI - 1e-12 && w <= std::f64::consts::PI + 1e-12);
            assert!(
                ((a - w) / std::f64::consts::TAU).fract().abs() < 1e-9
                    || (1.0 - ((a - w) / std::f64::consts::TAU).fract().abs()) < 1e-9
            );
        }
    }
}
