//! Encoder counts → wheel travel, and differential-drive dead reckoning.
//!
//! The board sends cumulative 32-bit counts; deltas are taken with wrapping subtraction, so a
//! counter that wraps past `i32::MAX` still gives the right (small) delta. Each update integrates
//! one constant-curvature arc: the chord `ds · sinc(dθ/2)` along the mid-step heading, exact for
//! constant wheel speeds between two frames.
//!
//! A consumer that needs only the heading (the behaviours do; a replay that compares commands
//! asks for nothing else) can skip the position: [`Odometry::heading_only`] integrates the same
//! heading and path length, bit for bit, without the sine and cosine of every step.

use crate::spec::Wheels;
use crate::Pose2;
use serde::{Deserialize, Serialize};

/// Counts the wheel turned between two cumulative readings, robust to `i32` wrap-around.
pub fn count_delta(previous: i32, now: i32) -> i32 {
    now.wrapping_sub(previous)
}

/// The motion between two encoder readings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OdometryStep {
    /// Left wheel travel, metres (forward positive).
    pub left: f64,
    /// Right wheel travel, metres.
    pub right: f64,
    /// Travel of the axle midpoint, metres: `(left + right) / 2`.
    pub distance: f64,
    /// Heading change, radians (counter-clockwise positive): `(right − left) / base`.
    pub rotation: f64,
}

/// Dead reckoning from cumulative encoder counts.
///
/// The first [`update`](Odometry::update) only records the counts (the pose stays put); each
/// later one integrates the motion since the previous call.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    wheels: Wheels,
    pose: Pose2,
    last: Option<[i32; 2]>,
    path_length: f64,
    /// The position is integrated (false: [`Odometry::heading_only`]; `pose.x`, `pose.y` then
    /// stay where they were and [`Odometry::pose`] reads them NaN).
    #[serde(default = "integrated")]
    position: bool,
}

fn integrated() -> bool {
    true
}

impl Odometry {
    /// Odometry at the origin for the given wheel geometry.
    pub fn new(wheels: Wheels) -> Self {
        Self {
            wheels,
            pose: Pose2::default(),
            last: None,
            path_length: 0.0,
            position: true,
        }
    }

    /// Integrate only the heading and the path length, exactly as [`update`](Self::update)
    /// would; the position is not worked out and reads NaN from now on (so nothing mistakes it
    /// for a place).
    #[must_use]
    pub fn heading_only(mut self) -> Self {
        self.position = false;
        self
    }

    /// Whether the position is integrated (see [`heading_only`](Self::heading_only)).
    pub fn tracks_position(&self) -> bool {
        self.position
    }

    /// Start from `pose` instead of the origin.
    #[must_use]
    pub fn with_pose(mut self, pose: Pose2) -> Self {
        self.pose = pose;
        self
    }

    /// The motion implied by two count deltas, without integrating it.
    pub fn step_from_deltas(&self, delta: [i32; 2]) -> OdometryStep {
        let m = self.wheels.metres_per_count();
        let left = f64::from(delta[0]) * m;
        let right = f64::from(delta[1]) * m;
        OdometryStep {
            left,
            right,
            distance: 0.5 * (left + right),
            rotation: (right - left) / self.wheels.base,
        }
    }

    /// Integrate the counts of a new frame; returns the motion since the previous call.
    pub fn update(&mut self, encoders: [i32; 2]) -> OdometryStep {
        let Some(last) = self.last.replace(encoders) else {
            return OdometryStep::default();
        };
        let delta = [
            count_delta(last[0], encoders[0]),
            count_delta(last[1], encoders[1]),
        ];
        let step = self.step_from_deltas(delta);
        self.pose = if self.position {
            integrate(self.pose, step.distance, step.rotation)
        } else {
            // The heading as `integrate` adds it.
            Pose2 {
                theta: self.pose.theta + step.rotation,
                ..self.pose
            }
        };
        self.path_length += step.distance.abs();
        step
    }

    /// Current pose estimate (heading cumulative, not wrapped; x and y NaN if
    /// [`heading_only`](Self::heading_only)).
    pub fn pose(&self) -> Pose2 {
        if self.position {
            self.pose
        } else {
            Pose2 {
                x: f64::NAN,
                y: f64::NAN,
                theta: self.pose.theta,
            }
        }
    }

    /// Sum of |distance| over all updates, metres.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// Move the estimate to `pose` (keeps the last counts).
    pub fn set_pose(&mut self, pose: Pose2) {
        self.pose = pose;
    }
}

/// Move `pose` along a constant-curvature arc of length `ds` turning by `dtheta`.
pub fn integrate(pose: Pose2, ds: f64, dtheta: f64) -> Pose2 {
    let half = 0.5 * dtheta;
    // sinc(half) = sin(half)/half, series near 0 (error < 1e-16 for |half| < 1e-4).
    let sinc = if half.abs() < 1e-4 {
        1.0 - half * half / 6.0
    } else {
        half.sin() / half
    };
    let chord = ds * sinc;
    let mid = pose.theta + half;
    Pose2::new(
        pose.x + chord * mid.cos(),
        pose.y + chord * mid.sin(),
        pose.theta + dtheta,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn wheels() -> Wheels {
        Wheels {
            radius: 0.02,
            base: 0.15,
            counts_per_rev: 256,
        }
    }

    #[test]
    fn quantisation_is_pi_d_over_256() {
        let m = wheels().metres_per_count();
        assert!((m - PI * 0.04 / 256.0).abs() < 1e-15);
        assert!((m - 0.000_490_87).abs() < 1e-8);
    }

    #[test]
    fn straight_and_spin() {
        let mut o = Odometry::new(wheels());
        o.update([0, 0]);
        let n = 2048; // 8 revolutions
        o.update([n, n]);
        let d = f64::from(n) * wheels().metres_per_count();
        assert!((o.pose().x - d).abs() < 1e-12 && o.pose().y.abs() < 1e-12);
        let mut o = Odometry::new(wheels());
        o.update([0, 0]);
        // Half a turn in place: each wheel travels π·base/2.
        let counts = (PI * 0.15 / 2.0 / wheels().metres_per_count()).round() as i32;
        o.update([-counts, counts]);
        assert!((o.pose().theta - PI).abs() < 2.0 * wheels().metres_per_count() / 0.15);
        assert!(o.pose().x.abs() < 1e-12 && o.pose().y.abs() < 1e-12);
    }

    #[test]
    fn wrap_around_gives_small_delta() {
        let mut o = Odometry::new(wheels());
        o.update([i32::MAX - 5, i32::MIN + 10]);
        let s = o.update([i32::MIN + 4, i32::MIN + 20]);
        let m = wheels().metres_per_count();
        assert!((s.left - 10.0 * m).abs() < 1e-12, "{s:?}");
        assert!((s.right - 10.0 * m).abs() < 1e-12);
    }

    #[test]
    fn arc_matches_circle() {
        // Quarter circle of radius 1 m in 1000 steps ends at (1, 1).
        let mut p = Pose2::default();
        let ds = PI / 2.0 / 1000.0;
        for _ in 0..1000 {
            p = integrate(p, ds, ds);
        }
        assert!(
            (p.x - 1.0).abs() < 1e-9 && (p.y - 1.0).abs() < 1e-9,
            "{p:?}"
        );
        // One step does the same: the arc integration is exact.
        let q = integrate(Pose2::default(), PI / 2.0, PI / 2.0);
        assert!((q.x - 1.0).abs() < 1e-12 && (q.y - 1.0).abs() < 1e-12);
    }

    proptest! {
        // Invariant: splitting a constant-curvature step in two gives the same pose.
        #[test]
        fn integration_is_split_invariant(ds in -1.0f64..1.0, k in -5.0f64..5.0, th in -4.0f64..4.0) {
            let p0 = Pose2::new(0.3, -0.2, th);
            let one = integrate(p0, ds, k * ds);
            let half = integrate(integrate(p0, ds / 2.0, k * ds / 2.0), ds / 2.0, k * ds / 2.0);
            prop_assert!((one.x - half.x).abs() < 1e-9);
            prop_assert!((one.y - half.y).abs() < 1e-9);
            prop_assert!((one.theta - half.theta).abs() < 1e-12);
        }

        // Invariant: deltas are exact across the i32 wrap.
        #[test]
        fn delta_wraps(start in any::<i32>(), d in -100_000i32..100_000) {
            prop_assert_eq!(count_delta(start, start.wrapping_add(d)), d);
        }
    }
}
