//! The robot description: chassis, wheels, motors, ADC and the five rangers' mounts and
//! calibrations, loaded from `assets/robots/*.ron` and validated.
//!
//! Frames: the robot frame has its origin at the midpoint of the wheel axle, +x forward, +y to the
//! left. The chassis footprint is a `length × width` rectangle centred on that origin.

use crate::gp2d12::{self, Adc, Calibration, Reading};
use crate::source::{Seg, SourceError};
use crate::{SensorFrame, NUM_RANGERS};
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
    /// Beam direction, degrees counter-clockwise from +x.
    pub heading_deg: f64,
    /// Distance → voltage calibration of this unit.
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
    /// The rangers, in the order of [`SensorFrame::ranges`]. Exactly [`NUM_RANGERS`].
    pub sensors: Vec<SensorMount>,
}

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
        Self::from_ron_str(&text, &path.display().to_string())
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
                return Err((path, format!("sensor `{}` calibration: {e}", s.name)));
            }
            let v10 = s.calibration.voltage_at_min_range();
            if v10 >= self.adc.reference_voltage {
                return Err((
                    vec![F("sensors"), I(i), F("calibration")],
                    format!(
                        "sensor `{}`: 10 cm voltage {v10} V is not below the ADC reference {} V",
                        s.name, self.adc.reference_voltage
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
    fn a_byte_order_mark_is_ignored() {
        let spec = RobotSpec::from_ron_str(&format!("\u{feff}{PAPER_RON}"), "x.ron").unwrap();
        assert_eq!(spec, RobotSpec::paper());
        let e = RobotSpec::from_ron_str("\u{feff}(\n  nme: 1)", "x.ron").unwrap_err();
        assert_eq!(e.location.map(|l| (l.line, l.col)), Some((2, 3)), "{e}");
    }
}
