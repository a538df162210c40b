//! The robot description: chassis, wheels, motors, ADC and the five rangers' mounts and
//! calibrations, loaded from `assets/robots/*.ron` and validated.
//!
//! Describing another robot, and what the behaviours need of it: `docs/own-robot.md`.
//!
//! Frames: the robot frame has its origin at the midpoint of the wheel axle, +x forward, +y to the
//! left. The chassis footprint is a `length × width` rectangle centred on that origin.

use crate::gp2d12::{self, Adc, Calibration, Reading};
use crate::source::{Seg, SourceError};
use crate::{Pose2, SensorFrame, NUM_RANGERS};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The chassis footprint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chassis {
    /// Length along +x, metres (> 0).
    pub length: f64,
    /// Width along +y, metres (> 0).
    pub width: f64,
}

impl Chassis {
    /// Whether the point (robot frame) lies inside or on the footprint.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x.abs() <= 0.5 * self.length && y.abs() <= 0.5 * self.width
    }
}

/// Wheel geometry and encoders.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheels {
    /// Nominal wheel radius, metres (> 0).
    pub radius: f64,
    /// Distance between the wheels' contact points, metres (> 0, ≤ chassis width).
    pub base: f64,
    /// Encoder counts per wheel revolution (> 0).
    pub counts_per_rev: u32,
}

impl Wheels {
    /// Wheel travel per encoder count, metres: `2π r / CPR`.
    pub fn metres_per_count(&self) -> f64 {
        std::f64::consts::TAU * self.radius / f64::from(self.counts_per_rev)
    }

    /// The cumulative count a wheel's encoder shows after `travel` metres of cumulative rim
    /// travel since power-up (forward positive): `⌊travel / metres_per_count⌋`, wrapped to `i32`
    /// as the board's 32-bit counter wraps. What a simulated back end puts in
    /// [`SensorFrame::encoders`]; [`Odometry`](crate::Odometry) takes wrapping deltas of it.
    pub fn encoder_count(&self, travel: f64) -> i32 {
        let c = (travel / self.metres_per_count()).floor();
        // `as i64` saturates (NaN → 0); the `as i32` that follows wraps like the board's counter.
        c as i64 as i32
    }
}

/// Drive motors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motors {
    /// Wheel rim speed at a set-point of 1.0, m/s (> 0).
    pub max_wheel_speed: f64,
    /// First-order lag from set-point to wheel speed, seconds (≥ 0; 0 = instantaneous).
    pub time_constant: f64,
    /// The board stops the motors when no command arrives for this long, seconds (> 0).
    #[serde(default = "default_command_timeout")]
    pub command_timeout: f64,
}

fn default_command_timeout() -> f64 {
    0.2
}

/// How the rays of one ranger's beam are combined into one voltage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum BeamMix {
    /// The nearest hit over the rays decides (a spot partly on a near surface reads near).
    #[default]
    Nearest,
    /// The mean of the rays' voltages (the position-sensitive detector sees the centroid of the
    /// spot; rays that hit nothing count with the no-target voltage).
    Mean,
}

/// The model of a ranger's beam. The datasheet gives no beam width: these are parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Beam {
    /// Rays per measurement, spread evenly over the cone (1 = the axis only). 1‥=64.
    pub rays: u32,
    /// Half-angle of the cone, degrees (0‥=30).
    pub half_angle_deg: f64,
    /// Longest distance a ray is cast, metres (≥ 0.8). Nothing nearer: the no-target voltage
    /// `V(max_range)`.
    pub max_range: f64,
    /// How rays are combined.
    pub mix: BeamMix,
}

impl Beam {
    /// Direction of each ray relative to the mount's heading, radians: `rays` directions spread
    /// evenly over `±half_angle_deg`, the axis alone for one ray (`rays` is clamped to 1‥=64).
    pub fn ray_offsets(&self) -> impl Iterator<Item = f64> {
        let rays = self.rays.clamp(1, 64);
        let half = self.half_angle_deg.to_radians();
        (0..rays).map(move |k| {
            if rays == 1 {
                0.0
            } else {
                -half + 2.0 * half * f64::from(k) / f64::from(rays - 1)
            }
        })
    }

    /// The noise-free output voltage of a sensor with `calibration` whose rays hit at
    /// `distances` (metres; `None`, NaN or farther than `max_range`: nothing within `max_range`,
    /// which reads as `max_range`), combined by [`Beam::mix`]. No distances: the no-target
    /// voltage `V(max_range)`.
    pub fn voltage(
        &self,
        calibration: &Calibration,
        distances: impl IntoIterator<Item = Option<f64>>,
    ) -> f64 {
        // A NaN from a caller's ray cast counts as no hit rather than poisoning the voltage.
        let range = |d: Option<f64>| {
            d.filter(|d| !d.is_nan())
                .map_or(self.max_range, |d| d.clamp(0.0, self.max_range))
        };
        let mut distances = distances.into_iter().map(range).peekable();
        if distances.peek().is_none() {
            return calibration.voltage(self.max_range);
        }
        match self.mix {
            BeamMix::Nearest => calibration.voltage(distances.fold(f64::INFINITY, f64::min)),
            BeamMix::Mean => {
                let (sum, n) =
                    distances.fold((0.0, 0u32), |(s, n), d| (s + calibration.voltage(d), n + 1));
                sum / f64::from(n)
            }
        }
    }
}

impl Default for Beam {
    fn default() -> Self {
        Self {
            rays: 3,
            half_angle_deg: 2.0,
            max_range: 1.5,
            mix: BeamMix::Nearest,
        }
    }
}

/// Where one ranger sits and how it is calibrated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorMount {
    /// A name for logs (`"left"`, `"front"`, …).
    pub name: String,
    /// Mount position, robot frame, metres (inside the chassis footprint).
    pub x: f64,
    /// Mount position, robot frame, metres.
    pub y: f64,
    /// Beam direction, degrees counter-clockwise from +x (within ±[`MAX_HEADING_DEG`]).
    pub heading_deg: f64,
    /// Distance → voltage calibration of this unit. At least two ADC counts must read as a
    /// distance on 10–80 cm through the description's ADC ([`RobotSpec::validate`]).
    #[serde(default = "default_calibration")]
    pub calibration: Calibration,
}

fn default_calibration() -> Calibration {
    Calibration::Datasheet
}

impl SensorMount {
    /// Beam direction in radians.
    pub fn heading(&self) -> f64 {
        self.heading_deg.to_radians()
    }
}

/// The whole robot description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// A name for logs.
    pub name: String,
    /// Chassis footprint.
    pub chassis: Chassis,
    /// Wheels and encoders.
    pub wheels: Wheels,
    /// Motors.
    pub motors: Motors,
    /// The ADC the rangers are read through.
    #[serde(default)]
    pub adc: Adc,
    /// Beam model shared by the rangers.
    #[serde(default)]
    pub beam: Beam,
    /// The rangers, in the order of [`SensorFrame::ranges`]. Exactly [`NUM_RANGERS`], each
    /// looking the way its role ([`ROLES`]) needs: 0 to the left, 1 forward-left, 2 forward,
    /// 3 forward-right, 4 to the right.
    pub sensors: Vec<SensorMount>,
}

/// What each ranger of [`RobotSpec::sensors`] is, by its place in the list (the behaviours use
/// 0 and 1 for a wall on the left, 3 and 4 for one on the right, 2 for the wall ahead).
pub const ROLES: [&str; NUM_RANGERS] = [
    "left side ranger",
    "front-left diagonal ranger",
    "front ranger",
    "front-right diagonal ranger",
    "right side ranger",
];

/// The largest heading of a ranger mount, degrees either way (a turn and more is a slip).
pub const MAX_HEADING_DEG: f64 = 360.0;

/// The bundled description of the paper's robot (`assets/robots/paper.ron`).
pub const PAPER_RON: &str = include_str!("../../../assets/robots/paper.ron");

/// Whether a sensor name can name a log channel (`/scan/NAME`): non-empty, letters, digits,
/// `_` and `-` only. Robot descriptions and the recorder both hold sensors to it.
pub fn is_channel_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

impl RobotSpec {
    /// The paper's robot, from the bundled `assets/robots/paper.ron`.
    ///
    /// # Panics
    /// Never in a released build: the bundled file is checked by this crate's tests.
    pub fn paper() -> Self {
        match Self::from_ron_str(PAPER_RON, "assets/robots/paper.ron") {
            Ok(spec) => spec,
            Err(e) => panic!("bundled robot description is invalid: {e}"),
        }
    }

    /// Parse and validate a description; `origin` names the file in errors.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<Self, SourceError> {
        let text = crate::source::strip_bom(text);
        let spec: RobotSpec = ron::Options::default()
            .from_str(text)
            .map_err(|e| SourceError::from_ron(origin, &e))?;
        spec.validate()
            .map_err(|(path, reason)| SourceError::at_path(origin, text, &path, reason))?;
        Ok(spec)
    }

    /// Read, parse and validate a description file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SourceError> {
        let path = path.as_ref();
        let text = crate::source::read_text(path).map_err(|e| SourceError::io(path, &e))?;
        Self::from_ron_str(&text, &crate::source::shown(path).to_string())
    }

    /// Check every constraint; on failure the path of the offending field and the reason.
    pub fn validate(&self) -> Result<(), (Vec<Seg<'static>>, String)> {
        use Seg::{Field as F, Index as I};
        fn positive(
            v: f64,
            path: Vec<Seg<'static>>,
            what: &str,
        ) -> Result<(), (Vec<Seg<'static>>, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((path, format!("{what} must be a positive number, got {v}")))
            }
        }
        positive(
            self.chassis.length,
            vec![F("chassis"), F("length")],
            "chassis length",
        )?;
        positive(
            self.chassis.width,
            vec![F("chassis"), F("width")],
            "chassis width",
        )?;
        positive(
            self.wheels.radius,
            vec![F("wheels"), F("radius")],
            "wheel radius",
        )?;
        positive(self.wheels.base, vec![F("wheels"), F("base")], "wheel base")?;
        if self.wheels.base > self.chassis.width {
            return Err((
                vec![F("wheels"), F("base")],
                format!(
                    "wheel base {} m is wider than the chassis ({} m)",
                    self.wheels.base, self.chassis.width
                ),
            ));
        }
        if self.wheels.counts_per_rev == 0 {
            return Err((
                vec![F("wheels"), F("counts_per_rev")],
                "counts per revolution must be > 0".into(),
            ));
        }
        positive(
            self.motors.max_wheel_speed,
            vec![F("motors"), F("max_wheel_speed")],
            "max wheel speed",
        )?;
        if !(self.motors.time_constant.is_finite() && self.motors.time_constant >= 0.0) {
            return Err((
                vec![F("motors"), F("time_constant")],
                format!(
                    "motor time constant must be ≥ 0, got {}",
                    self.motors.time_constant
                ),
            ));
        }
        positive(
            self.motors.command_timeout,
            vec![F("motors"), F("command_timeout")],
            "command timeout",
        )?;
        positive(
            self.adc.reference_voltage,
            vec![F("adc"), F("reference_voltage")],
            "ADC reference voltage",
        )?;
        if !(1..=64).contains(&self.beam.rays) {
            return Err((
                vec![F("beam"), F("rays")],
                format!("rays must be 1..=64, got {}", self.beam.rays),
            ));
        }
        if !(self.beam.half_angle_deg.is_finite()
            && (0.0..=30.0).contains(&self.beam.half_angle_deg))
        {
            return Err((
                vec![F("beam"), F("half_angle_deg")],
                format!(
                    "beam half-angle must be 0..=30 degrees, got {}",
                    self.beam.half_angle_deg
                ),
            ));
        }
        if !(self.beam.max_range.is_finite() && self.beam.max_range >= gp2d12::MAX_RANGE) {
            return Err((
                vec![F("beam"), F("max_range")],
                format!(
                    "beam max_range must be ≥ 0.8 m, got {}",
                    self.beam.max_range
                ),
            ));
        }
        if self.sensors.len() != NUM_RANGERS {
            return Err((
                vec![F("sensors")],
                format!(
                    "expected {NUM_RANGERS} sensors, found {}",
                    self.sensors.len()
                ),
            ));
        }
        for (i, s) in self.sensors.iter().enumerate() {
            // Names become log channels (`/scan/NAME`), so they must be usable and distinct.
            if !is_channel_name(&s.name) {
                return Err((
                    vec![F("sensors"), I(i), F("name")],
                    format!(
                        "sensor {i}: name `{}` is not a usable channel name; use letters, digits, `_` and `-`",
                        s.name
                    ),
                ));
            }
            if let Some(j) = self.sensors[..i].iter().position(|o| o.name == s.name) {
                return Err((
                    vec![F("sensors"), I(i), F("name")],
                    format!(
                        "sensor {i}: name `{}` is already used by sensor {j} (names must differ)",
                        s.name
                    ),
                ));
            }
            if !(s.x.is_finite() && s.y.is_finite() && s.heading_deg.is_finite()) {
                return Err((
                    vec![F("sensors"), I(i)],
                    format!("sensor `{}`: pose must be finite", s.name),
                ));
            }
            // Added to the robot's heading in radians: at 1e300° the sum would stay the mount's
            // heading alone, whatever the robot's.
            if s.heading_deg.abs() > MAX_HEADING_DEG {
                return Err((
                    vec![F("sensors"), I(i), F("heading_deg")],
                    format!(
                        "sensor `{}`: heading_deg must be within ±{MAX_HEADING_DEG} degrees, got {}",
                        s.name,
                        crate::source::num(s.heading_deg)
                    ),
                ));
            }
            // The behaviours take each ranger's role from its place in the list (`ROLES`): a
            // list written right to left, or a side ranger turned to the other side, loads and
            // then drives along the wall with the wrong ranger (160 contacts in an L-room lap).
            // Straight ahead suits a diagonal whichever way round it is written: sin(±360°)
            // is ±2e-16, so the diagonals' sign tests allow as much as the others.
            let (sin, cos) = s.heading().sin_cos();
            let (looks, ok) = match i {
                0 => ("to the left (heading between 0° and 180°)", sin > 1e-9),
                1 => (
                    "forward and to the left (heading from 0° up to, not including, 90°)",
                    sin >= -1e-9 && cos > 1e-9,
                ),
                2 => ("forward (heading between −90° and 90°)", cos > 1e-9),
                3 => (
                    "forward and to the right (heading from 0° down to, not including, −90°)",
                    sin <= 1e-9 && cos > 1e-9,
                ),
                _ => ("to the right (heading between −180° and 0°)", sin < -1e-9),
            };
            if !ok {
                return Err((
                    vec![F("sensors"), I(i), F("heading_deg")],
                    format!(
                        "sensor `{}` is sensor {i}, the {}, which must look {looks}, but its \
                         heading_deg is {}; the order of `sensors` says which ranger is which \
                         (left side, front-left diagonal, front, front-right diagonal, right \
                         side), whatever their names",
                        s.name,
                        ROLES[i.min(NUM_RANGERS - 1)],
                        crate::source::num(s.heading_deg)
                    ),
                ));
            }
            if !self.chassis.contains(s.x, s.y) {
                return Err((
                    vec![F("sensors"), I(i), F("x")],
                    format!(
                        "sensor `{}` mount ({}, {}) is outside the chassis footprint ({} × {} m)",
                        s.name, s.x, s.y, self.chassis.length, self.chassis.width
                    ),
                ));
            }
            if let Err(e) = s.calibration.validate() {
                let mut path = vec![F("sensors"), I(i), F("calibration")];
                path.extend(e.point().map(I));
                // A table measured in centimetres "covers 10–80 m": say which unit is wanted.
                let hint = match e {
                    gp2d12::CalibrationError::DoesNotCover(_, hi) if hi >= 8.0 => {
                        " (distances are in metres: 10 cm is 0.10)"
                    }
                    _ => "",
                };
                return Err((path, format!("sensor `{}` calibration: {e}{hint}", s.name)));
            }
            let v10 = s.calibration.voltage_at_min_range();
            if v10 >= self.adc.reference_voltage {
                // Ranger tables are often measured as ADC counts or millivolts.
                let hint = if v10 > 20.0 {
                    "; a table's voltages are in volts, not millivolts or ADC counts (a count c \
                     of the 10-bit ADC is (c + 0.5) · reference / 1024 V)"
                } else {
                    ""
                };
                return Err((
                    vec![F("sensors"), I(i), F("calibration")],
                    format!(
                        "sensor `{}`: 10 cm voltage {v10} V is not below the ADC reference {} V{hint}",
                        s.name, self.adc.reference_voltage
                    ),
                ));
            }
            // A band narrower than two ADC steps reads every distance alike (an ADC reference
            // of 1e300 V, a fit of 1e-300 V): the ranger could never tell a wall's distance,
            // and the robot would turn on the spot, "detecting" corners.
            let readable = (0..=gp2d12::ADC_MAX)
                .filter(|&c| {
                    gp2d12::classify(c, &s.calibration, &self.adc)
                        .distance()
                        .is_some()
                })
                .count();
            if readable < 2 {
                return Err((
                    vec![F("sensors"), I(i), F("calibration")],
                    format!(
                        "sensor `{}`: {readable} of the ADC's 1024 counts read as a distance on \
                         10–80 cm (V(80 cm) = {:e} V to V(10 cm) = {v10:e} V against the ADC \
                         reference {:e} V): at least 2 must, or the ranger cannot tell distances apart",
                        s.name,
                        s.calibration.voltage_at_max_range(),
                        self.adc.reference_voltage
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Classify the raw count of ranger `sensor` with its calibration (`OutOfRange` for an index
    /// past the sensor list).
    pub fn reading(&self, sensor: usize, count: u16) -> Reading {
        match self.sensors.get(sensor) {
            Some(s) => gp2d12::classify(count, &s.calibration, &self.adc),
            None => Reading::OutOfRange,
        }
    }

    /// Classify all five ranges of a frame.
    pub fn readings(&self, frame: &SensorFrame) -> [Reading; NUM_RANGERS] {
        std::array::from_fn(|i| self.reading(i, frame.ranges[i]))
    }

    /// The noise-free voltage of ranger `sensor` with the robot (axle midpoint) at `pose` in
    /// the world frame, by the beam model: one ray per [`Beam::ray_offsets`] from the mount, in
    /// world coordinates, cast by `cast(origin, unit_direction)`, which returns the distance to
    /// the nearest wall along the ray (`None`: nothing); the hits combined by [`Beam::voltage`].
    /// `None` for an index past the sensor list.
    ///
    /// This is what a simulated back end needs to fill [`SensorFrame::ranges`] (through
    /// [`Adc::count`]; see [`RobotSpec::ranger_counts`]): it brings its own geometry in `cast`.
    pub fn ranger_voltage(
        &self,
        sensor: usize,
        pose: &Pose2,
        mut cast: impl FnMut([f64; 2], [f64; 2]) -> Option<f64>,
    ) -> Option<f64> {
        let s = self.sensors.get(sensor)?;
        let origin = pose.transform_point([s.x, s.y]);
        let axis = pose.theta + s.heading();
        let hits = self.beam.ray_offsets().map(|o| {
            let (sin, cos) = (axis + o).sin_cos();
            cast(origin, [cos, sin])
        });
        Some(self.beam.voltage(&s.calibration, hits))
    }

    /// The noise-free ADC counts of the five rangers with the robot at `pose`, in frame order:
    /// [`RobotSpec::ranger_voltage`] through [`Adc::count`]. A sensor missing from an
    /// unvalidated description reads 0.
    pub fn ranger_counts(
        &self,
        pose: &Pose2,
        mut cast: impl FnMut([f64; 2], [f64; 2]) -> Option<f64>,
    ) -> [u16; NUM_RANGERS] {
        std::array::from_fn(|i| {
            self.ranger_voltage(i, pose, &mut cast)
                .map_or(0, |v| self.adc.count(v))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_paper_robot_loads() {
        let spec = RobotSpec::paper();
        assert_eq!(spec.sensors.len(), NUM_RANGERS);
        assert_eq!(spec.wheels.counts_per_rev, 256);
        assert!((spec.wheels.radius - 0.02).abs() < 1e-12);
        assert!((spec.chassis.length - 0.20).abs() < 1e-12);
    }

    fn with(replace: &str, by: &str) -> Result<RobotSpec, SourceError> {
        assert!(PAPER_RON.contains(replace), "{replace}");
        RobotSpec::from_ron_str(&PAPER_RON.replacen(replace, by, 1), "x.ron")
    }

    #[test]
    fn errors_name_place_and_reason() {
        let e = with("width: 0.18", "width: -0.18").unwrap_err();
        assert!(e.to_string().starts_with("x.ron:"), "{e}");
        assert!(e.reason.contains("chassis width must be a positive"), "{e}");
        let line = e.location.unwrap().line;
        assert_eq!(
            PAPER_RON.lines().nth(line - 1).map(|l| l.contains("width")),
            Some(true),
            "{e}"
        );

        let e = with("x: 0.09,", "x: 0.5,").unwrap_err();
        assert!(e.reason.contains("outside the chassis footprint"), "{e}");

        let e = with("counts_per_rev: 256", "counts_per_rev: 256, bogus: 1").unwrap_err();
        assert!(e.reason.contains("bogus"), "{e}");
        assert!(e.location.is_some());
    }

    #[test]
    fn needs_five_sensors() {
        let text = PAPER_RON.replacen(
            "sensors: [",
            "sensors: [\n    (name: \"extra\", x: 0.0, y: 0.0, heading_deg: 0.0),",
            1,
        );
        let e = RobotSpec::from_ron_str(&text, "x.ron").unwrap_err();
        assert!(e.reason.contains("expected 5 sensors, found 6"), "{e}");
    }

    #[test]
    fn sensor_names_must_be_distinct_and_non_empty() {
        let e = with("(name: \"front\",", "(name: \"left\",").unwrap_err();
        assert!(
            e.reason
                .contains("sensor 2: name `left` is already used by sensor 0"),
            "{e}"
        );
        let line = e.location.unwrap().line;
        assert_eq!(
            PAPER_RON
                .lines()
                .nth(line - 1)
                .map(|l| l.contains("\"front\"")),
            Some(true),
            "{e}"
        );
        let e = with("(name: \"right\",", "(name: \"\",").unwrap_err();
        assert!(
            e.reason.contains("sensor 4: name `` is not a usable"),
            "{e}"
        );
        let e = with("(name: \"right\",", "(name: \"far right\",").unwrap_err();
        assert!(e.reason.contains("name `far right` is not a usable"), "{e}");
    }

    #[test]
    fn encoder_count_floors_and_wraps_like_the_board() {
        let w = RobotSpec::paper().wheels;
        let m = w.metres_per_count();
        assert_eq!(w.encoder_count(0.0), 0);
        assert_eq!(w.encoder_count(0.999 * m), 0);
        assert_eq!(w.encoder_count(1.001 * m), 1);
        assert_eq!(w.encoder_count(-0.001 * m), -1);
        assert_eq!(w.encoder_count(f64::NAN), 0);
        // Past i32::MAX the counter wraps, and odometry's wrapping delta stays small.
        let top = (f64::from(i32::MAX) + 0.5) * m;
        let (a, b) = (w.encoder_count(top), w.encoder_count(top + 3.0 * m));
        assert_eq!((a, b), (i32::MAX, i32::MIN + 2));
        assert_eq!(crate::odometry::count_delta(a, b), 3);
    }

    #[test]
    fn ray_offsets_spread_over_the_cone() {
        let mut beam = Beam::default();
        let got: Vec<f64> = beam.ray_offsets().map(f64::to_degrees).collect();
        assert_eq!(got.len(), 3);
        for (g, want) in got.iter().zip([-2.0, 0.0, 2.0]) {
            assert!((g - want).abs() < 1e-12, "{got:?}");
        }
        beam.rays = 1;
        assert_eq!(beam.ray_offsets().collect::<Vec<_>>(), vec![0.0]);
    }

    #[test]
    fn ranger_counts_follow_the_beam_model() {
        let mut spec = RobotSpec::paper();
        // A wall across +x at x = 0.39: the front ranger (x = 0.09, heading 0) is 30 cm from it.
        let wall = |o: [f64; 2], d: [f64; 2]| (d[0] > 1e-9).then(|| (0.39 - o[0]) / d[0]);
        let pose = Pose2::default();
        let counts = spec.ranger_counts(&pose, wall);
        let cal = Calibration::Datasheet;
        assert_eq!(counts[2], spec.adc.count(cal.voltage(0.30)));
        match spec.reading(2, counts[2]) {
            Reading::Valid(d) => assert!((d - 0.30).abs() < 0.01, "{d}"),
            other => panic!("{other:?}"),
        }
        // The side rangers look parallel to the wall: nothing, the no-target count.
        let none = spec.adc.count(cal.voltage(spec.beam.max_range));
        assert_eq!((counts[0], counts[4]), (none, none));
        assert_eq!(spec.reading(0, counts[0]), Reading::OutOfRange);
        // Turned by −90°, 25 cm from the left ranger's mount: the left ranger faces the wall.
        let turned = Pose2::new(0.39 - 0.06 - 0.25, -0.02, -std::f64::consts::FRAC_PI_2);
        let counts = spec.ranger_counts(&turned, wall);
        assert_eq!(counts[0], spec.adc.count(cal.voltage(0.25)));
        // Mean mix: the rays' voltages averaged; past the sensor list, nothing.
        spec.beam.mix = BeamMix::Mean;
        let v = spec.ranger_voltage(2, &pose, wall).unwrap();
        let rays: Vec<f64> = spec
            .beam
            .ray_offsets()
            .map(|o| cal.voltage(0.30 / o.cos()))
            .collect();
        assert!((v - rays.iter().sum::<f64>() / 3.0).abs() < 1e-12);
        assert_eq!(spec.ranger_voltage(5, &pose, wall), None);
        let none = cal.voltage(spec.beam.max_range);
        assert_eq!(spec.beam.voltage(&cal, [Some(f64::NAN), None]), none);
        assert_eq!(spec.beam.voltage(&cal, []), none);
    }

    #[test]
    fn a_byte_order_mark_is_ignored() {
        let spec = RobotSpec::from_ron_str(&format!("\u{feff}{PAPER_RON}"), "x.ron").unwrap();
        assert_eq!(spec, RobotSpec::paper());
        let e = RobotSpec::from_ron_str("\u{feff}(\n  nme: 1)", "x.ron").unwrap_err();
        assert_eq!(e.location.map(|l| (l.line, l.col)), Some((2, 3)), "{e}");
    }
}
