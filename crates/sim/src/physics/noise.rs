//! Noise and error parameters of the physics back end, and the named profiles scenarios pick and
//! comparisons sweep.
//!
//! Every random number comes from the run's `ChaCha8Rng`, seeded from the scenario seed.
//!
//! | profile      | what it is for | wheel scale σ | base scale σ | slip σ (m^½) | common scale σ% | ranger σ_V | gain σ |
//! |--------------|----------------|---------------|--------------|--------------|-----------------|------------|--------|
//! | `ideal`      | no noise, no slip (the physics alone: quantisation, lag, contacts) | 0 | 0 | 0 | 0 | 0 | 0 |
//! | `paper`      | the paper's σ%-of-distance model, to compare with the idealised simulator | 0 | 0 | 0 | σ% (default 8), new every 2 m | 0 | 0 |
//! | `hard-floor` | a calibrated robot on a smooth hard floor | 0.3 % | 1 % | 0.005 | 0 | 10 mV | 2 % |
//! | `carpet`     | the same robot on carpet: more slip, wheels sink (base error) | 1 % | 3 % | 0.02 | 0 | 15 mV | 2 % |
//!
//! The realistic profiles' figures are informed guesses for a small geared robot (there is no
//! measurement behind them): what they fix is the *shape* of the error (systematic per run vs.
//! random, growing as √distance vs. ∝ distance).

use serde::{Deserialize, Serialize};

/// All noise and error parameters of one run.
///
/// Wheel motion → ground motion, per wheel `i` and physics step (`dw_i` = wheel travel at the
/// nominal radius):
/// `dg_i = dw_i · (1 + s_i) · (1 + ε) + slip_sigma · √|dw_i| · z`, z ~ N(0, 1),
/// where `s_i ~ N(0, wheel_scale_sigma²)` is drawn once per run (radius calibration error) and
/// `ε ~ N(0, (distance_sigma_percent/100)²)` is the common scale error of the paper's model, drawn
/// anew every `scale_resample_distance` metres of wheel travel. The random-walk term makes the
/// variance of the accumulated error grow ∝ distance (`slip_sigma²` per metre); the common term
/// makes its standard deviation grow ∝ distance (σ% of it) between resamplings, and applies to
/// turns too (σ_θ = σ% · |Δθ|, algorithm notes). The ground rotation uses the true wheel base
/// `base · (1 + b)`, `b ~ N(0, base_scale_sigma²)` drawn once per run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseParams {
    /// Relative standard deviation of each wheel's true radius vs. the nominal one (drawn once per
    /// run and wheel). ≥ 0.
    pub wheel_scale_sigma: f64,
    /// Relative standard deviation of the true wheel base (drawn once per run). ≥ 0.
    pub base_scale_sigma: f64,
    /// Random slip per wheel: standard deviation of the accumulated ground-vs-wheel error after
    /// one metre of travel, m^½ (after `d` metres: `slip_sigma · √d`). ≥ 0.
    pub slip_sigma: f64,
    /// The paper's model: standard deviation of the common ground/wheel scale error, percent of
    /// the distance travelled. ≥ 0.
    pub distance_sigma_percent: f64,
    /// Wheel travel after which the common scale error is drawn anew, metres (> 0). Roughly one
    /// wall of a paper world, so consecutive edges get (nearly) independent errors as in the
    /// idealised simulator.
    #[serde(default = "default_resample")]
    pub scale_resample_distance: f64,
    /// Ranger output noise: standard deviation of the voltage added to each measurement, volts.
    /// ≥ 0.
    pub sensor_voltage_sigma: f64,
    /// Ranger unit-to-unit spread: relative standard deviation of each sensor's gain vs. its
    /// calibration (drawn once per run and sensor). ≥ 0.
    pub sensor_gain_sigma: f64,
}

fn default_resample() -> f64 {
    2.0
}

impl NoiseParams {
    /// No noise at all.
    pub fn ideal() -> Self {
        Self {
            scale_resample_distance: default_resample(),
            ..Self::default()
        }
    }

    /// Check every parameter is a finite non-negative number (`scale_resample_distance` > 0);
    /// on failure the field name and the reason.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let fields = [
            ("wheel_scale_sigma", self.wheel_scale_sigma),
            ("base_scale_sigma", self.base_scale_sigma),
            ("slip_sigma", self.slip_sigma),
            ("distance_sigma_percent", self.distance_sigma_percent),
            ("sensor_voltage_sigma", self.sensor_voltage_sigma),
            ("sensor_gain_sigma", self.sensor_gain_sigma),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err((name, format!("must be a finite number ≥ 0, got {v}")));
            }
        }
        if !(self.scale_resample_distance.is_finite() && self.scale_resample_distance > 0.0) {
            return Err((
                "scale_resample_distance",
                format!(
                    "must be a positive number of metres, got {}",
                    self.scale_resample_distance
                ),
            ));
        }
        Ok(())
    }
}

/// A named noise profile, or inline parameters.
///
/// In a scenario file: `noise: Ideal`, `noise: Paper(sigma_percent: 8.0)`, `noise: HardFloor`,
/// `noise: Carpet`, or `noise: Custom((slip_sigma: 0.01, …))`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum NoiseProfile {
    /// No noise, no slip.
    Ideal,
    /// The paper's error model: odometry error with standard deviation σ% of the distance.
    Paper {
        /// σ%, percent (default 8).
        #[serde(default = "default_sigma_percent")]
        sigma_percent: f64,
    },
    /// A calibrated robot on a hard floor.
    HardFloor,
    /// The same robot on carpet.
    Carpet,
    /// Explicit parameters.
    Custom(NoiseParams),
}

fn default_sigma_percent() -> f64 {
    8.0
}

impl Default for NoiseProfile {
    fn default() -> Self {
        NoiseProfile::Paper {
            sigma_percent: default_sigma_percent(),
        }
    }
}

impl NoiseProfile {
    /// The names [`from_name`](Self::from_name) accepts (besides `paper:<σ%>`).
    pub const NAMES: [&'static str; 4] = ["ideal", "paper", "hard-floor", "carpet"];

    /// The profile's parameters.
    pub fn params(&self) -> NoiseParams {
        match *self {
            NoiseProfile::Ideal => NoiseParams::ideal(),
            NoiseProfile::Paper { sigma_percent } => NoiseParams {
                distance_sigma_percent: sigma_percent,
                ..NoiseParams::ideal()
            },
            NoiseProfile::HardFloor => NoiseParams {
                wheel_scale_sigma: 0.003,
                base_scale_sigma: 0.01,
                slip_sigma: 0.005,
                sensor_voltage_sigma: 0.010,
                sensor_gain_sigma: 0.02,
                ..NoiseParams::ideal()
            },
            NoiseProfile::Carpet => NoiseParams {
                wheel_scale_sigma: 0.01,
                base_scale_sigma: 0.03,
                slip_sigma: 0.02,
                sensor_voltage_sigma: 0.015,
                sensor_gain_sigma: 0.02,
                ..NoiseParams::ideal()
            },
            NoiseProfile::Custom(p) => p,
        }
    }

    /// The profile's name: `ideal`, `paper:8`, `hard-floor`, `carpet`, `custom`.
    pub fn name(&self) -> String {
        match self {
            NoiseProfile::Ideal => "ideal".into(),
            NoiseProfile::Paper { sigma_percent } => format!("paper:{sigma_percent}"),
            NoiseProfile::HardFloor => "hard-floor".into(),
            NoiseProfile::Carpet => "carpet".into(),
            NoiseProfile::Custom(_) => "custom".into(),
        }
    }

    /// A profile by name, for sweeps and the command line: `ideal`, `paper` (σ% = 8),
    /// `paper:<σ%>`, `hard-floor` (or `hard_floor`), `carpet`. `None` for anything else.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ideal" => Some(NoiseProfile::Ideal),
            "paper" => Some(NoiseProfile::default()),
            "hard-floor" | "hard_floor" => Some(NoiseProfile::HardFloor),
            "carpet" => Some(NoiseProfile::Carpet),
            _ => {
                let s = name.strip_prefix("paper:")?;
                let sigma_percent: f64 = s.parse().ok()?;
                (sigma_percent.is_finite() && sigma_percent >= 0.0)
                    .then_some(NoiseProfile::Paper { sigma_percent })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in NoiseProfile::NAMES {
            let p = NoiseProfile::from_name(name).unwrap();
            assert!(p.params().validate().is_ok());
            assert_eq!(NoiseProfile::from_name(&p.name()), Some(p));
        }
        assert_eq!(
            NoiseProfile::from_name("paper:12")
                .unwrap()
                .params()
                .distance_sigma_percent,
            12.0
        );
        assert!(NoiseProfile::from_name("paper:-1").is_none());
        assert!(NoiseProfile::from_name("gravel").is_none());
    }

    #[test]
    fn negative_noise_rejected() {
        let p = NoiseParams {
            slip_sigma: -0.1,
            ..NoiseParams::ideal()
        };
        assert_eq!(p.validate().unwrap_err().0, "slip_sigma");
    }

    #[test]
    fn profiles_parse_from_ron() {
        let p: NoiseProfile = ron::from_str("Paper(sigma_percent: 4.0)").unwrap();
        assert_eq!(p.params().distance_sigma_percent, 4.0);
        let p: NoiseProfile = ron::from_str("Custom((slip_sigma: 0.01))").unwrap();
        assert_eq!(p.params().slip_sigma, 0.01);
        assert_eq!(p.params().scale_resample_distance, 2.0);
        let p: NoiseProfile = ron::from_str("HardFloor").unwrap();
        assert_eq!(p, NoiseProfile::HardFloor);
    }
}
