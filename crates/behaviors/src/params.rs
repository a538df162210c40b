//! Settings of the behaviours: which side the wall is on, how far to keep from it, how fast to go,
//! the controller gains, the corner-detection thresholds and their hysteresis, and the shape of
//! the corner manoeuvres. Every field has a documented default; [`BehaviorParams::validate`] names
//! the field that is wrong and why.

use hal::CornerKind;
use serde::{Deserialize, Serialize};

/// Which side of the robot the followed wall is on.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub enum Side {
    /// The wall is on the robot's left (rangers 0 = side, 1 = diagonal).
    Left,
    /// The wall is on the robot's right (rangers 4 = side, 3 = diagonal).
    #[default]
    Right,
}

/// Every setting of [`WallFollower`](crate::WallFollower).
///
/// Distances called "axle" are measured from the axle midpoint (the robot frame's origin);
/// "reading" distances are what a ranger reports (from its mount).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BehaviorParams {
    /// The side the followed wall is on. Default [`Side::Right`].
    pub side: Side,
    /// Target distance from the axle midpoint to the followed wall, metres. Default 0.20 (the
    /// side ranger then reads 14 cm, well inside its 10–80 cm band).
    pub follow_distance: f64,
    /// Forward speed while following, m/s. Default 0.18 (60 % of the motors' 0.30 m/s).
    pub speed: f64,
    /// Forward speed when a wall ahead is near (front reading below `slow_reading`), m/s.
    /// Default 0.08: the interior corner is then detected within a centimetre of its threshold.
    pub approach_speed: f64,
    /// Front reading below which the robot slows to `approach_speed`, metres. Default 0.45.
    pub slow_reading: f64,
    /// Distance-error gain: desired heading relative to the wall per metre of distance error,
    /// rad/m. Default 4 (5 cm off → 11°).
    pub distance_gain: f64,
    /// Largest desired heading relative to the wall, degrees. Default 25.
    pub max_approach_deg: f64,
    /// Heading gain: turn rate per radian of heading error, 1/s. Default 4.
    pub heading_gain: f64,
    /// Largest turn rate while following, rad/s. Default 1.5.
    pub max_turn_rate: f64,
    /// In-place turn rate at an interior corner, rad/s. Default 1.2.
    pub turn_rate: f64,
    /// Forward speed on the arc round an exterior corner, m/s. Default 0.10.
    pub arc_speed: f64,
    /// Axle-to-wall-ahead distance at which the interior turn starts, metres. Default 0.22: after
    /// a 90° turn the robot is then about `follow_distance` from the new wall. It must exceed
    /// `follow_distance` (so raise it with `follow_distance`; `follow_distance + 0.02` works):
    /// a robot that must come closer to the wall ahead than to the wall it follows turns away
    /// from the wall ahead (its diagonal ranger sees it) and rounds the corner without ever
    /// detecting it.
    pub interior_distance: f64,
    /// A side or diagonal reading farther than this counts as "wall lost", metres (as well as
    /// out of range). Default 0.45: recesses and far walls seen past an exterior corner are
    /// lost, a follower 10 cm off its target is not.
    pub lost_reading: f64,
    /// Consecutive frames the interior condition must hold before the corner is taken. Default 3.
    pub interior_frames: u32,
    /// Consecutive frames the exterior condition must hold. Default 4 (rangers update every
    /// ~38 ms and hold, i.e. one bad measurement lasts about two 20 ms frames).
    pub exterior_frames: u32,
    /// A manoeuvre turns at least this much before it may end, degrees. Default 60.
    pub min_turn_deg: f64,
    /// A manoeuvre ends after turning this much whatever the rangers say, degrees. Default 150.
    pub max_turn_deg: f64,
    /// A manoeuvre ends when the new wall is within this angle of parallel, degrees. Default 4.
    pub align_tolerance_deg: f64,
    /// Distance followed after a manoeuvre before the corner event fires; the wall's heading is
    /// averaged over it, metres. Default 0.10.
    pub settle_distance: f64,
    /// Subtract from each corner's heading change the odometry heading drift measured while
    /// following the wall before it (the wall is straight, so any heading change seen along it
    /// is odometry error; module `drift`). Default true. `false`: the heading change is the plain
    /// difference of the wall headings at the two manoeuvre ends, drift included.
    pub drift_correction: bool,
    /// Travel at the start of steady following over which the wall heading is averaged for the
    /// drift correction, metres. Default 0.20.
    pub drift_window: f64,
    /// With `drift_correction`, sample the wall heading until the wall ahead nears the
    /// diagonal ranger's beam (not only until the robot slows for it), and also subtract the
    /// drift over the travel no wall measurement covers (settle phase, start window, the
    /// approach's last centimetres, an exterior corner's arc) at the run's drift rate per metre
    /// measured along the walls so far (module `drift`). Default true.
    pub drift_extrapolation: bool,
    /// With `drift_correction`, measure the drift along a wall reached by an interior turn
    /// from the settle phase's mean wall heading (the heading the previous event ended on)
    /// instead of from the first `drift_window` metres of steady following, so that no travel
    /// goes unmeasured between the two. After an in-place turn the robot is already parallel at
    /// the follow distance, so the settle estimate is as sound as the window's; after an exterior
    /// arc it is not (the robot is still converging, ~0.1° off each time, which adds up), so those
    /// walls keep the window. Default true.
    pub drift_from_settle: bool,
    /// Report an exterior corner's arc by where it goes rather than by its length: the edge
    /// ends at the corner of the two walls' lines at the follow distance, `follow_distance`
    /// past the arc's start, and the next edge begins there, `follow_distance` before the arc's
    /// end. The mapper lays each edge's length straight along its wall, so an arc's length (a
    /// quarter circle) laid along the old wall puts the vertex about 0.09 m too far along it
    /// and 0.2 m short across it, and around a world with many exterior corners that does not
    /// cancel (the comb's lap missed the start by ~1.5 m without noise). Exterior corners are
    /// taken to be right angles, as in the paper's worlds (at an angle ψ the split would be
    /// `follow_distance · tan(ψ/2)`; estimating ψ per corner made the lengths noisier than the
    /// error it removes). Default false: the lap then closes far better (hard floor: 99.7 %
    /// correct against 97 %), but in the self-similar worlds the wrong hypotheses the comb is
    /// built to provoke are made and confirmed more often: over the four noise profiles the two
    /// about cancel, and the `paper:σ` rows close fewer loops (docs/physics-study.md).
    pub arc_split: bool,
}

impl Default for BehaviorParams {
    fn default() -> Self {
        Self {
            side: Side::Right,
            follow_distance: 0.20,
            speed: 0.18,
            approach_speed: 0.08,
            slow_reading: 0.45,
            distance_gain: 4.0,
            max_approach_deg: 25.0,
            heading_gain: 4.0,
            max_turn_rate: 1.5,
            turn_rate: 1.2,
            arc_speed: 0.10,
            interior_distance: 0.22,
            lost_reading: 0.45,
            interior_frames: 3,
            exterior_frames: 4,
            min_turn_deg: 60.0,
            max_turn_deg: 150.0,
            align_tolerance_deg: 4.0,
            settle_distance: 0.10,
            drift_correction: true,
            drift_window: 0.20,
            drift_extrapolation: true,
            drift_from_settle: true,
            arc_split: false,
        }
    }
}

/// A setting is out of its valid range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// `field` has `value`, which is not `expected`.
    #[error("behaviour parameter `{field}` = {value} is invalid: expected {expected}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        expected: &'static str,
    },
    /// `field` has `value`, which does not work with another setting or with the robot.
    #[error("behaviour parameter `{field}` = {value} is invalid: {reason}")]
    Inconsistent {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why, naming the other setting or the robot's geometry.
        reason: String,
    },
}

impl BehaviorParams {
    /// Forward travel over which odometry heading drift still reaches the heading change of a
    /// corner of `kind`, metres, with drift correction (`None` without it: the whole edge). It is
    /// what the wall-heading measurements do not cover, counting the start of the wall a corner
    /// leads onto with that corner (so that over a lap each piece is counted once):
    /// - both kinds: the approach's last centimetres and half the settle phase (together about
    ///   `settle_distance`);
    /// - exterior: the diagonal's look-ahead once it has lost the wall (about `follow_distance`),
    ///   the arc (a quarter circle of radius `follow_distance`), and on the new wall half the
    ///   settle phase and half the drift window (its start heading is a mean over the window);
    /// - interior: nothing more with `drift_from_settle` (the new wall is measured from the
    ///   settle phase), else as exterior, half the settle phase and half the window. The
    ///   in-place turn's own wheel travel depends on the wheel base, which the error model adds.
    ///
    /// `drift_extrapolation` takes the systematic part of that drift out, but what is left (the
    /// rate's own error) is not modelled separately, so the travel stays the error model's
    /// conservative bound.
    #[must_use]
    pub fn uncorrected_drift_distance(&self, kind: CornerKind) -> Option<f64> {
        let new_wall_window = 0.5 * self.settle_distance + 0.5 * self.drift_window;
        let span = match kind {
            CornerKind::Interior if self.drift_from_settle => self.settle_distance,
            CornerKind::Interior => self.settle_distance + new_wall_window,
            CornerKind::Exterior => {
                self.settle_distance
                    + self.follow_distance
                    + std::f64::consts::FRAC_PI_2 * self.follow_distance
                    + new_wall_window
            }
        };
        self.drift_correction.then_some(span)
    }

    /// Distance from the axle midpoint to an interior corner's vertex when the corner is
    /// detected, metres: the robot is `follow_distance` from the followed wall and
    /// `interior_distance` from the wall ahead (0.30 m by default). An exterior corner is
    /// detected nearer its vertex (just past it, `follow_distance` out). Scoring matches a
    /// detection to a true corner within this reach plus a margin.
    #[must_use]
    pub fn detection_reach(&self) -> f64 {
        self.follow_distance.hypot(self.interior_distance)
    }

    /// Check every field; the first invalid one is reported.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive = [
            ("follow_distance", self.follow_distance),
            ("speed", self.speed),
            ("approach_speed", self.approach_speed),
            ("slow_reading", self.slow_reading),
            ("distance_gain", self.distance_gain),
            ("max_approach_deg", self.max_approach_deg),
            ("heading_gain", self.heading_gain),
            ("max_turn_rate", self.max_turn_rate),
            ("turn_rate", self.turn_rate),
            ("arc_speed", self.arc_speed),
            ("interior_distance", self.interior_distance),
            ("lost_reading", self.lost_reading),
            ("min_turn_deg", self.min_turn_deg),
            ("max_turn_deg", self.max_turn_deg),
            ("align_tolerance_deg", self.align_tolerance_deg),
            ("settle_distance", self.settle_distance),
            ("drift_window", self.drift_window),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamError::OutOfRange {
                    field,
                    value,
                    expected: "a finite number > 0",
                });
            }
        }
        for (field, value) in [
            ("interior_frames", self.interior_frames),
            ("exterior_frames", self.exterior_frames),
        ] {
            if value == 0 {
                return Err(ParamError::OutOfRange {
                    field,
                    value: 0.0,
                    expected: "at least 1 frame",
                });
            }
        }
        if self.max_turn_deg <= self.min_turn_deg || self.max_turn_deg > 270.0 {
            return Err(ParamError::OutOfRange {
                field: "max_turn_deg",
                value: self.max_turn_deg,
                expected: "min_turn_deg < max_turn_deg <= 270",
            });
        }
        if self.max_approach_deg >= 90.0 {
            return Err(ParamError::OutOfRange {
                field: "max_approach_deg",
                value: self.max_approach_deg,
                expected: "less than 90 degrees",
            });
        }
        Ok(())
    }

    /// Check that the settings can work together on the robot `spec`, beyond each field's own
    /// range ([`validate`](Self::validate)): settings that pass this may still be poorly tuned
    /// (the defaults are tuned at `follow_distance` 0.20 m), but settings that fail it cannot
    /// follow a wall and detect its corners at all. Scenario files are checked with it when
    /// they load; a [`WallFollower`](crate::WallFollower) is not, so a log recorded with such
    /// settings still replays.
    /// - The diagonal ranger's reading of the followed wall, with the robot parallel to it at
    ///   `follow_distance`, must be shorter than `lost_reading`, else the wall is "lost" all the
    ///   time and every stretch of wall reads as an exterior corner.
    /// - `interior_distance` must exceed `follow_distance`, else the robot steers away from the
    ///   wall ahead before it is near enough to count as a corner (checked second: no
    ///   interior_distance helps a follow distance refused above).
    pub fn check_for_robot(&self, spec: &hal::RobotSpec) -> Result<(), ParamError> {
        self.validate()?;
        // The follow distance's own limit first: when it is past it, no interior_distance
        // helps, so suggesting one would only lead to this second refusal.
        let g = crate::wall::Geometry::new(spec, self.side);
        // Canonical frame: the wall on the right, the line y = -follow_distance.
        let toward_wall = -g.diag.heading.sin();
        if toward_wall > 0.0 {
            let reading = (self.follow_distance + g.diag.y) / toward_wall;
            if reading >= self.lost_reading {
                return Err(ParamError::Inconsistent {
                    field: "follow_distance",
                    value: self.follow_distance,
                    reason: format!(
                        "at this distance the diagonal ranger reads {:.3} m of the followed wall, \
                         not less than lost_reading ({} m), so the wall would always count as lost \
                         (an exterior corner); keep follow_distance below {:.3} m or raise \
                         lost_reading",
                        reading,
                        hal::source::num(self.lost_reading),
                        self.lost_reading * toward_wall - g.diag.y,
                    ),
                });
            }
        }
        if self.interior_distance <= self.follow_distance {
            // A default the file never wrote is easy to miss in the message.
            let default = Self::default().interior_distance;
            let note = if self.interior_distance == default {
                format!(
                    "; {} m is interior_distance's default: set it with follow_distance",
                    hal::source::num(default)
                )
            } else {
                String::new()
            };
            return Err(ParamError::Inconsistent {
                field: "interior_distance",
                value: self.interior_distance,
                reason: format!(
                    "it must be larger than follow_distance ({} m): the interior turn starts when \
                     the wall ahead is interior_distance from the axle, and a robot that must come \
                     closer to it than to the followed wall steers away from it and never detects \
                     the corner (with follow_distance {} m, try interior_distance {:.2} m){}",
                    hal::source::num(self.follow_distance),
                    hal::source::num(self.follow_distance),
                    self.follow_distance + 0.02,
                    note,
                ),
            });
        }
        Ok(())
    }
}

impl BehaviorParams {
    /// What these settings will do badly on the robot `spec`, beyond what
    /// [`check_for_robot`](Self::check_for_robot) refuses: the defaults are absolute distances
    /// tuned on the paper's 20 cm robot, and a robot of another size or ranger layout can load
    /// and then run poorly. One sentence each, naming the setting, the geometry and the value
    /// that clears it; empty when there is nothing to say (the paper robot at the defaults).
    /// - The side ranger, parallel to the wall at `follow_distance`, would read it nearer than
    ///   its 10 cm band: it reads "too close" (fold-back) all along the wall, so the robot can
    ///   never see the distance it is asked to keep (the 30 cm robot of
    ///   `docs/own-robot.md`, side rangers 13 cm out: 28 wall contacts and a false alarm in an
    ///   L-room lap).
    /// - The diagonal ranger meets the followed wall farther ahead than `interior_distance`: a
    ///   wall ahead is then in its beam before the corner is detected, and the robot rounds
    ///   interior corners as one wall (diagonals at ±35° on the paper robot).
    /// - The chassis turning in place sweeps a circle of half its diagonal: at an interior
    ///   corner the robot turns `follow_distance` from the wall it followed, so a chassis whose
    ///   half-diagonal reaches that far strikes it (a 40 × 36 cm chassis: 42 contacts).
    #[must_use]
    pub fn robot_warnings(&self, spec: &hal::RobotSpec) -> Vec<String> {
        let mut out = Vec::new();
        let g = crate::wall::Geometry::new(spec, self.side);
        let fd = hal::source::num(self.follow_distance);
        // Canonical frame: the wall on the right, the line y = -follow_distance.
        let toward_wall = -g.side.heading.sin();
        if toward_wall > 0.0 {
            let reading = (self.follow_distance + g.side.y) / toward_wall;
            if reading < hal::gp2d12::MIN_RANGE {
                let needed = hal::gp2d12::MIN_RANGE * toward_wall - g.side.y;
                out.push(format!(
                    "follow_distance {fd} m: the {} ranger reads the followed wall at {:.3} m, \
                     inside the GP2D12's 10 cm fold-back, so it reads \"too close\" all along \
                     the wall and the robot cannot keep that distance (expect wall contacts and \
                     mis-measured corners); give this robot `behavior: (follow_distance: {:.2}, \
                     interior_distance: {:.2})` or more (docs/own-robot.md)",
                    match self.side {
                        Side::Left => "left side",
                        Side::Right => "right side",
                    },
                    reading.max(0.0),
                    (needed * 100.0).ceil() / 100.0,
                    (needed * 100.0).ceil() / 100.0 + 0.02,
                ));
            }
        }
        // Where the diagonal's beam meets the followed wall, ahead of the axle: a wall ahead
        // nearer than that is in the beam before the front ranger puts it within
        // interior_distance, the wall estimate bends towards it and the robot follows the
        // corner round as one wall (diagonals at ±35° on the paper robot: no corner of the
        // w1 room detected in 400 s; with interior_distance 0.29 m every one). The centimetre
        // of slack keeps the paper's 45°, which meets the wall exactly at 0.22 m, quiet.
        let (sin, cos) = g.diag.heading.sin_cos();
        if -sin > 0.0 && cos > 0.0 {
            let ahead = g.diag.x + (self.follow_distance + g.diag.y) / -sin * cos;
            if ahead > self.interior_distance + 0.01 {
                out.push(format!(
                    "interior_distance {} m: the {} diagonal ranger meets the followed wall \
                     {ahead:.3} m ahead of the axle, so a wall ahead enters its beam before the \
                     front ranger puts it within interior_distance, and the robot follows \
                     interior corners round without detecting them; give this robot \
                     `behavior: (interior_distance: {:.2})` or more, or turn that ranger \
                     farther from straight ahead (docs/own-robot.md)",
                    hal::source::num(self.interior_distance),
                    match self.side {
                        Side::Left => "front-left",
                        Side::Right => "front-right",
                    },
                    (ahead * 100.0).ceil() / 100.0,
                ));
            }
        }
        let sweep = 0.5 * spec.chassis.length.hypot(spec.chassis.width);
        if sweep >= self.follow_distance {
            let needed = (sweep * 100.0).floor() / 100.0 + 0.01;
            out.push(format!(
                "follow_distance {fd} m: the {} × {} m chassis turning in place sweeps a circle \
                 of radius {:.3} m (half its diagonal), so it strikes the followed wall at each \
                 interior corner; give this robot `behavior: (follow_distance: {needed:.2}, \
                 interior_distance: {:.2})` or more (docs/own-robot.md)",
                hal::source::num(spec.chassis.length),
                hal::source::num(spec.chassis.width),
                sweep,
                needed + 0.02,
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uncorrected_travel_by_corner_kind() {
        let p = BehaviorParams::default();
        let int = p.uncorrected_drift_distance(CornerKind::Interior).unwrap();
        let ext = p.uncorrected_drift_distance(CornerKind::Exterior).unwrap();
        // An in-place turn leaves the approach's end and half the settle phase; an arc adds
        // the look-ahead, the quarter circle and the next wall's window.
        assert!((int - 0.10).abs() < 1e-12, "{int}");
        assert!((ext - (0.10 + 0.20 + 0.2 * std::f64::consts::FRAC_PI_2 + 0.15)).abs() < 1e-12);
        let window = BehaviorParams {
            drift_from_settle: false,
            ..p
        };
        let w = window
            .uncorrected_drift_distance(CornerKind::Interior)
            .unwrap();
        assert!((w - 0.25).abs() < 1e-12, "{w}");
        let none = BehaviorParams {
            drift_correction: false,
            ..p
        };
        assert_eq!(none.uncorrected_drift_distance(CornerKind::Exterior), None);
    }

    #[test]
    fn defaults_are_valid_and_errors_name_the_field() {
        assert!(BehaviorParams::default().validate().is_ok());
        let p = BehaviorParams {
            speed: -1.0,
            ..BehaviorParams::default()
        };
        assert!(p.validate().unwrap_err().to_string().contains("`speed`"));
        let p = BehaviorParams {
            exterior_frames: 0,
            ..BehaviorParams::default()
        };
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .contains("exterior_frames"));
    }

    #[test]
    fn ron_with_defaults_and_unknown_fields() {
        let p: BehaviorParams = ron::from_str("(side: Left, speed: 0.1)").unwrap();
        assert_eq!(p.side, Side::Left);
        assert_eq!(p.follow_distance, 0.20);
        assert!(ron::from_str::<BehaviorParams>("(bogus: 1)").is_err());
    }
}
