//! The followed wall as the rangers see it: distance from the axle midpoint and angle relative to
//! the robot's heading, estimated from the side and diagonal rangers' classified readings
//! (`hal::gp2d12`), never from ground truth.
//!
//! # Canonical frame
//! All behaviour geometry is worked out as if the wall were on the robot's **right**. For a wall
//! on the left, sensor mounts are mirrored (`y → −y`, heading → −heading), and so are angles and
//! turn rates on the way out. `mirror = +1` (right) or `−1` (left) converts between the two.
//!
//! # Estimate
//! Each valid reading `r` of a ranger mounted at `(x, y)` looking along `h` is a point of the wall,
//! `p = (x, y) + r (cos h, sin h)`. With both the side and the diagonal point, the wall is the
//! line through them: its direction gives the angle `φ` (wall direction in the robot frame,
//! counter-clockwise positive; `φ > 0` means the robot is heading *into* a wall on its right),
//! its distance from the origin the distance. With one point only, the wall is assumed parallel.

use hal::spec::SensorMount;
use hal::{Reading, RobotSpec};

use crate::params::Side;

/// Index of the front ranger in a frame.
pub(crate) const FRONT: usize = 2;

/// A ranger's pose in the canonical frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mount {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    /// `heading.cos()` and `heading.sin()`, computed once (the mount is fixed; the same values
    /// as computing them per reading).
    cos: f64,
    sin: f64,
}

impl Mount {
    fn new(x: f64, y: f64, heading: f64) -> Self {
        Self {
            x,
            y,
            heading,
            cos: heading.cos(),
            sin: heading.sin(),
        }
    }

    fn from_spec(m: &SensorMount, mirror: f64) -> Self {
        Self::new(m.x, mirror * m.y, mirror * m.heading())
    }

    /// The point a reading of `r` metres hits.
    pub(crate) fn point(&self, r: f64) -> [f64; 2] {
        [self.x + r * self.cos, self.y + r * self.sin]
    }
}

/// Which rangers a behaviour uses, and where they sit (canonical frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Geometry {
    /// `+1` wall on the right, `−1` on the left.
    pub mirror: f64,
    pub side_index: usize,
    pub diag_index: usize,
    pub side: Mount,
    pub diag: Mount,
    pub front: Mount,
}

impl Geometry {
    /// The rangers of `side` in the paper robot's order (left, front-left, front, front-right,
    /// right).
    pub fn new(spec: &RobotSpec, side: Side) -> Self {
        let (mirror, side_index, diag_index) = match side {
            Side::Right => (1.0, 4, 3),
            Side::Left => (-1.0, 0, 1),
        };
        let mount = |i: usize| {
            spec.sensors
                .get(i)
                .map_or(Mount::new(0.0, 0.0, 0.0), |m| Mount::from_spec(m, mirror))
        };
        Self {
            mirror,
            side_index,
            diag_index,
            side: mount(side_index),
            diag: mount(diag_index),
            front: mount(FRONT),
        }
    }
}

/// What the side rangers say about the followed wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct WallEstimate {
    /// Axle midpoint to the wall, metres.
    pub distance: f64,
    /// Wall direction in the robot frame, radians (canonical sign), when both rangers see it.
    pub angle: Option<f64>,
}

/// Both points further apart than this in angle from the robot's heading are taken to lie on two
/// different walls (near a corner): the angle is not used.
const MAX_PLAUSIBLE_ANGLE: f64 = 1.0; // ≈ 57°

/// A reading as a usable distance: valid and not farther than `lost`.
pub(crate) fn near(r: Reading, lost: f64) -> Option<f64> {
    match r {
        Reading::Valid(d) if d <= lost => Some(d),
        _ => None,
    }
}

/// A reading says the wall is lost: out of range or farther than `lost`.
pub(crate) fn lost(r: Reading, lost: f64) -> bool {
    match r {
        Reading::OutOfRange => true,
        Reading::Valid(d) => d > lost,
        Reading::TooCloseOrAmbiguous => false,
    }
}

/// Estimate the wall from the side and diagonal readings; `None` when neither sees it.
pub(crate) fn estimate(
    g: &Geometry,
    side: Reading,
    diag: Reading,
    lost: f64,
) -> Option<WallEstimate> {
    let s = near(side, lost).map(|r| g.side.point(r));
    let d = near(diag, lost).map(|r| g.diag.point(r));
    match (s, d, side) {
        (Some(ps), Some(pd), _) => {
            let (dx, dy) = (pd[0] - ps[0], pd[1] - ps[1]);
            let len = dx.hypot(dy);
            let angle = dy.atan2(dx);
            if len > 1e-3 && angle.abs() < MAX_PLAUSIBLE_ANGLE {
                let (ux, uy) = (dx / len, dy / len);
                Some(WallEstimate {
                    distance: ps[0] * uy - ps[1] * ux,
                    angle: Some(angle),
                })
            } else {
                Some(WallEstimate {
                    distance: -ps[1],
                    angle: None,
                })
            }
        }
        (Some(ps), None, _) => Some(WallEstimate {
            distance: -ps[1],
            angle: None,
        }),
        // The side ranger is folded back: the wall is nearer than its 10 cm band.
        (None, _, Reading::TooCloseOrAmbiguous) => Some(WallEstimate {
            distance: -g.side.point(0.8 * hal::gp2d12::MIN_RANGE)[1],
            angle: None,
        }),
        (None, Some(pd), _) => Some(WallEstimate {
            distance: -pd[1],
            angle: None,
        }),
        (None, None, _) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The reading a ranger at `m` gives of the line y = −dist rotated by `psi` about the origin
    /// (robot heading ψ relative to the wall), or None if it looks away.
    fn ray_to_wall(m: &Mount, dist: f64, psi: f64) -> Option<f64> {
        // Wall direction in the robot frame is φ = −ψ; its normal n = (sin φ, −cos φ) points to
        // the wall; the wall is the set {p : p·n = dist}.
        let phi = -psi;
        let n = [phi.sin(), -phi.cos()];
        let dir = [m.heading.cos(), m.heading.sin()];
        let denom = dir[0] * n[0] + dir[1] * n[1];
        if denom <= 1e-9 {
            return None;
        }
        Some((dist - (m.x * n[0] + m.y * n[1])) / denom)
    }

    proptest! {
        // Invariant: for exact readings of a straight wall the estimate recovers its distance and
        // angle, on either side.
        #[test]
        fn exact_readings_recover_the_wall(dist in 0.17f64..0.4, psi in -0.4f64..0.4, left in any::<bool>()) {
            let spec = RobotSpec::paper();
            let g = Geometry::new(&spec, if left { Side::Left } else { Side::Right });
            let rs = ray_to_wall(&g.side, dist, psi).unwrap();
            let rd = ray_to_wall(&g.diag, dist, psi).unwrap();
            prop_assume!((0.10..=0.80).contains(&rs) && (0.10..=0.80).contains(&rd));
            let e = estimate(&g, Reading::Valid(rs), Reading::Valid(rd), 0.9).unwrap();
            prop_assert!((e.distance - dist).abs() < 1e-9, "{e:?}");
            prop_assert!((e.angle.unwrap() + psi).abs() < 1e-9, "{e:?}");
        }
    }

    #[test]
    fn missing_readings_fall_back() {
        let g = Geometry::new(&RobotSpec::paper(), Side::Right);
        let e = estimate(&g, Reading::Valid(0.14), Reading::OutOfRange, 0.45).unwrap();
        assert!((e.distance - 0.20).abs() < 1e-9 && e.angle.is_none());
        let e = estimate(&g, Reading::TooCloseOrAmbiguous, Reading::OutOfRange, 0.45).unwrap();
        assert!(e.distance < 0.06 + 0.10);
        assert!(estimate(&g, Reading::OutOfRange, Reading::Valid(0.7), 0.45).is_none());
    }
}
