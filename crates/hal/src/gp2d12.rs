//! The Sharp GP2D12 infrared ranger, shared by the simulation (distance → voltage → ADC count)
//! and by consumers (ADC count → classified distance).
//!
//! The sensor triangulates: its output voltage falls roughly as `1 / (d + 4 cm)` over its valid
//! band of 10–80 cm (datasheet curve, [`DATASHEET`]). Below 10 cm the output folds back — it rises
//! to a peak of about 2.55 V near 7.5 cm and falls again closer in — so one voltage maps to two
//! distances; the firmware and behaviours must treat "too close" explicitly
//! ([`Reading::TooCloseOrAmbiguous`]). The fold-back shape ([`FOLD_BACK`]) and the tail beyond
//! 80 cm are approximations (no sourced curve), documented as such.
//!
//! Interpolation: between calibration points the voltage is linear in `x = 1 / (d + D_REF)` with
//! `D_REF` = 4 cm, the variable in which the sensor is nearly linear, so a sparse table stays close
//! to the physical curve.

use serde::{Deserialize, Serialize};

/// Lower end of the valid band, metres.
pub const MIN_RANGE: f64 = 0.10;
/// Upper end of the valid band, metres.
pub const MAX_RANGE: f64 = 0.80;
/// Offset of the hyperbolic linearisation, metres (`V ≈ k / (d + D_REF) + v0`).
pub const D_REF: f64 = 0.04;

/// Typical distance (m) → output voltage (V) curve from the GP2D12 datasheet.
pub const DATASHEET: [[f64; 2]; 12] = [
    [0.10, 2.45],
    [0.12, 2.125],
    [0.14, 1.86],
    [0.16, 1.66],
    [0.20, 1.38],
    [0.30, 0.975],
    [0.35, 0.85],
    [0.40, 0.76],
    [0.50, 0.62],
    [0.60, 0.54],
    [0.70, 0.48],
    [0.80, 0.42],
];

/// Approximate fold-back below 10 cm: distance (m) → voltage relative to the 10 cm voltage.
/// Peak ≈ 1.04 × V(10 cm) ≈ 2.55 V at 7.5 cm, falling to ≈ 0.2 × at contact. Not sourced: the
/// datasheet only shows the shape; treat as illustrative.
pub const FOLD_BACK: [[f64; 2]; 7] = [
    [0.000, 0.20],
    [0.020, 0.45],
    [0.040, 0.75],
    [0.060, 0.98],
    [0.075, 1.04],
    [0.090, 1.025],
    [0.100, 1.00],
];

/// Bits of the ATmega64's ADC.
pub const ADC_BITS: u32 = 10;
/// Largest ADC count.
pub const ADC_MAX: u16 = (1 << ADC_BITS) - 1;

/// A distance → voltage calibration of one sensor on the valid band 10–80 cm.
///
/// Below 10 cm the fold-back shape [`FOLD_BACK`] is scaled to meet the calibration at 10 cm; above
/// 80 cm the curve continues as `V(80 cm) · (0.80 + D_REF) / (d + D_REF)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Calibration {
    /// The typical datasheet curve [`DATASHEET`].
    Datasheet,
    /// Measured points `(distance m, voltage V)`: distances increasing, voltages decreasing,
    /// covering 10–80 cm.
    Table(Vec<[f64; 2]>),
    /// The hyperbolic fit `V = k / (d + d0) + v0` (d in metres). The common 10-bit/5 V fit
    /// `d[cm] = 6787 / (ADC − 3) − 4` is `k = 0.332`, `d0 = 0.04`, `v0 = 0.015`.
    Fit {
        /// Gain, V·m (> 0).
        k: f64,
        /// Distance offset, metres (> −0.10).
        d0: f64,
        /// Voltage offset, volts.
        v0: f64,
    },
}

/// What is wrong with a calibration.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// A table needs at least two points.
    #[error("a calibration table needs at least 2 points, got {0}")]
    TooFewPoints(usize),
    /// A number is NaN or infinite.
    #[error("calibration value is not finite")]
    NotFinite,
    /// Table distances must increase strictly.
    #[error("table distances must increase strictly (point {0})")]
    DistanceNotIncreasing(usize),
    /// Voltage must fall strictly with distance on the valid band.
    #[error("voltage must decrease strictly with distance on 10–80 cm (point {0})")]
    NotMonotone(usize),
    /// The table must span the valid band.
    #[error("table must cover 0.10–0.80 m, covers {0}–{1} m")]
    DoesNotCover(f64, f64),
    /// Voltages must be positive.
    #[error("voltages must be positive on 10–80 cm")]
    NonPositiveVoltage,
    /// Fit parameters out of their domain.
    #[error("fit needs k > 0 and d0 > -0.10 m")]
    BadFit,
}

impl CalibrationError {
    /// The table point the error is about, if it is about one.
    pub fn point(&self) -> Option<usize> {
        match *self {
            CalibrationError::DistanceNotIncreasing(i) | CalibrationError::NotMonotone(i) => {
                Some(i)
            }
            _ => None,
        }
    }
}

/// Linear interpolation of `y` at `x` over points sorted by increasing `x` (clamped at the ends).
fn interp(points: &[[f64; 2]], x: f64, key: impl Fn(f64) -> f64) -> f64 {
    let kx = key(x);
    let first = points[0];
    let last = points[points.len() - 1];
    if x <= first[0] {
        return first[1];
    }
    if x >= last[0] {
        return last[1];
    }
    let i = points
        .partition_point(|p| p[0] <= x)
        .clamp(1, points.len() - 1);
    let (a, b) = (points[i - 1], points[i]);
    let (ka, kb) = (key(a[0]), key(b[0]));
    let t = if kb == ka { 0.0 } else { (kx - ka) / (kb - ka) };
    a[1] + t * (b[1] - a[1])
}

fn hyper(d: f64) -> f64 {
    1.0 / (d + D_REF)
}

impl Calibration {
    /// The points of a tabulated calibration (the datasheet or a table).
    fn points(&self) -> Option<&[[f64; 2]]> {
        match self {
            Calibration::Datasheet => Some(&DATASHEET),
            Calibration::Table(p) => Some(p),
            Calibration::Fit { .. } => None,
        }
    }

    /// Voltage on the valid band (`d` clamped to 10–80 cm).
    fn band_voltage(&self, d: f64) -> f64 {
        let d = d.clamp(MIN_RANGE, MAX_RANGE);
        match self {
            Calibration::Fit { k, d0, v0 } => k / (d + d0) + v0,
            _ => interp(self.points().unwrap_or(&DATASHEET), d, hyper),
        }
    }

    /// Output voltage at distance `d` metres, over the whole range: fold-back below 10 cm, the
    /// calibrated curve on 10–80 cm, the hyperbolic tail beyond.
    pub fn voltage(&self, d: f64) -> f64 {
        if d < MIN_RANGE {
            let v10 = self.band_voltage(MIN_RANGE);
            v10 * interp(&FOLD_BACK, d.max(0.0), |x| x)
        } else if d <= MAX_RANGE {
            self.band_voltage(d)
        } else {
            self.band_voltage(MAX_RANGE) * (MAX_RANGE + D_REF) / (d + D_REF)
        }
    }

    /// Voltage at 10 cm: anything above is too close or ambiguous (fold-back).
    pub fn voltage_at_min_range(&self) -> f64 {
        self.band_voltage(MIN_RANGE)
    }

    /// Voltage at 80 cm: anything below is out of range.
    pub fn voltage_at_max_range(&self) -> f64 {
        self.band_voltage(MAX_RANGE)
    }

    /// Distance (m) for a voltage on the valid band, or `None` outside
    /// `[V(80 cm), V(10 cm)]`.
    ///
    /// Invariant: for a valid calibration, `distance(voltage(d)) = d` on 10–80 cm, whatever a
    /// table holds outside the band (tested).
    pub fn distance(&self, v: f64) -> Option<f64> {
        let (vmin, vmax) = (self.voltage_at_max_range(), self.voltage_at_min_range());
        self.distance_in_band(v, vmin, vmax)
    }

    /// [`Self::distance`] with the band's voltages `vmin = V(80 cm)`, `vmax = V(10 cm)` given.
    fn distance_in_band(&self, v: f64, vmin: f64, vmax: f64) -> Option<f64> {
        if !(vmin..=vmax).contains(&v) {
            return None;
        }
        let d = match self {
            Calibration::Fit { k, d0, v0 } => k / (v - v0) - d0,
            _ => {
                let all = self.points().unwrap_or(&DATASHEET);
                // Only the segments that touch 10–80 cm must be monotone (`validate`); points
                // beyond (a measured fold-back, a noisy tail) may not be, and would mislead the
                // binary search. Search the band's segments only: from the last point at or
                // before 10 cm to the first at or after 80 cm.
                let n = all.len();
                if n < 2 {
                    return None;
                }
                let first = all
                    .partition_point(|p| p[0] <= MIN_RANGE)
                    .saturating_sub(1)
                    .min(n - 2);
                let last = all
                    .partition_point(|p| p[0] < MAX_RANGE)
                    .max(first + 1)
                    .min(n - 1);
                let pts = &all[first..=last];
                // Voltages fall with distance: find the segment [a, b] with v(a) ≥ v ≥ v(b).
                let i = pts.partition_point(|p| p[1] > v).clamp(1, pts.len() - 1);
                let (a, b) = (pts[i - 1], pts[i]);
                let t = if a[1] == b[1] {
                    0.0
                } else {
                    (v - a[1]) / (b[1] - a[1])
                };
                let x = hyper(a[0]) + t * (hyper(b[0]) - hyper(a[0]));
                1.0 / x - D_REF
            }
        };
        Some(d.clamp(MIN_RANGE, MAX_RANGE))
    }

    /// Check the calibration is usable: finite, positive, strictly decreasing on 10–80 cm.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        match self {
            Calibration::Datasheet => Ok(()),
            Calibration::Fit { k, d0, v0 } => {
                if !(k.is_finite() && d0.is_finite() && v0.is_finite()) {
                    return Err(CalibrationError::NotFinite);
                }
                if *k <= 0.0 || *d0 <= -MIN_RANGE {
                    return Err(CalibrationError::BadFit);
                }
                if self.voltage_at_max_range() <= 0.0 {
                    return Err(CalibrationError::NonPositiveVoltage);
                }
                Ok(())
            }
            Calibration::Table(points) => {
                if points.len() < 2 {
                    return Err(CalibrationError::TooFewPoints(points.len()));
                }
                if points.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(CalibrationError::NotFinite);
                }
                for (i, w) in points.windows(2).enumerate() {
                    if w[1][0] <= w[0][0] {
                        return Err(CalibrationError::DistanceNotIncreasing(i + 1));
                    }
                }
                let (lo, hi) = (points[0][0], points[points.len() - 1][0]);
                if lo > MIN_RANGE || hi < MAX_RANGE {
                    return Err(CalibrationError::DoesNotCover(lo, hi));
                }
                // Monotone where it matters: every segment touching the valid band.
                for (i, w) in points.windows(2).enumerate() {
                    let touches = w[1][0] > MIN_RANGE && w[0][0] < MAX_RANGE;
                    if touches && w[1][1] >= w[0][1] {
                        return Err(CalibrationError::NotMonotone(i + 1));
                    }
                }
                if self.voltage_at_max_range() <= 0.0 {
                    return Err(CalibrationError::NonPositiveVoltage);
                }
                Ok(())
            }
        }
    }
}

/// The ADC the rangers are read through: 10 bits against a reference voltage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Adc {
    /// Reference voltage (AREF/AVCC), volts (> 0). The paper's board: 5 V.
    pub reference_voltage: f64,
}

impl Default for Adc {
    fn default() -> Self {
        Self {
            reference_voltage: 5.0,
        }
    }
}

impl Adc {
    /// The count the ATmega64 returns for input voltage `v`: `⌊v · 1024 / Vref⌋`, saturated to
    /// 0‥=1023 (datasheet conversion formula).
    pub fn count(&self, v: f64) -> u16 {
        let c = (v * f64::from(1u32 << ADC_BITS) / self.reference_voltage).floor();
        if c.is_nan() || c <= 0.0 {
            0
        } else if c >= f64::from(ADC_MAX) {
            ADC_MAX
        } else {
            c as u16
        }
    }

    /// The voltage a count stands for: the middle of its quantisation step.
    pub fn voltage(&self, count: u16) -> f64 {
        (f64::from(count.min(ADC_MAX)) + 0.5) * self.reference_voltage / f64::from(1u32 << ADC_BITS)
    }
}

/// What a raw count says about the distance ahead.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Reading {
    /// A distance on the valid band, metres (10–80 cm).
    Valid(f64),
    /// Voltage above the 10 cm level: the target is closer than 10 cm (fold-back), so the
    /// distance cannot be told.
    TooCloseOrAmbiguous,
    /// Voltage below the 80 cm level: nothing within range.
    OutOfRange,
}

impl Reading {
    /// The distance, if valid.
    pub fn distance(self) -> Option<f64> {
        match self {
            Reading::Valid(d) => Some(d),
            _ => None,
        }
    }
}

/// Classify a raw ADC count with a sensor's calibration.
pub fn classify(count: u16, calibration: &Calibration, adc: &Adc) -> Reading {
    let v = adc.voltage(count);
    if v > calibration.voltage_at_min_range() {
        Reading::TooCloseOrAmbiguous
    } else if v < calibration.voltage_at_max_range() {
        Reading::OutOfRange
    } else {
        calibration
            .distance(v)
            .map_or(Reading::OutOfRange, Reading::Valid)
    }
}

/// Number of distinct ADC counts (10 bits).
const COUNTS: usize = 1 << ADC_BITS;

/// [`classify`] of every count for one sensor, computed once: classifying a count is then one
/// table lookup instead of several interpolations. The readings are those of [`classify`] bit
/// for bit (the same steps on the same numbers; a test compares every count); counts above
/// [`ADC_MAX`] read as `ADC_MAX` does, as in [`Adc::voltage`].
#[derive(Clone, PartialEq)]
pub struct ReadingTable {
    readings: Box<[Reading; COUNTS]>,
}

impl ReadingTable {
    /// The table of a sensor with `calibration`, read through `adc`.
    pub fn new(calibration: &Calibration, adc: &Adc) -> Self {
        // `classify`, with the band's voltages computed once instead of per count.
        let v10 = calibration.voltage_at_min_range();
        let v80 = calibration.voltage_at_max_range();
        Self {
            readings: Box::new(std::array::from_fn(|count| {
                // `count < COUNTS = 1024`, so the cast is exact.
                let v = adc.voltage(count as u16);
                if v > v10 {
                    Reading::TooCloseOrAmbiguous
                } else if v < v80 {
                    Reading::OutOfRange
                } else {
                    calibration
                        .distance_in_band(v, v80, v10)
                        .map_or(Reading::OutOfRange, Reading::Valid)
                }
            })),
        }
    }

    /// A table that reads every count as `reading` (e.g. [`Reading::OutOfRange`] for a sensor
    /// the robot does not have).
    pub fn constant(reading: Reading) -> Self {
        Self {
            readings: Box::new([reading; COUNTS]),
        }
    }

    /// The reading of a raw count: `classify(count, calibration, adc)`.
    #[inline]
    pub fn get(&self, count: u16) -> Reading {
        self.readings[usize::from(count.min(ADC_MAX))]
    }
}

impl std::fmt::Debug for ReadingTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // 1024 entries say nothing useful; show the band the valid readings cover.
        let valid: Vec<f64> = self.readings.iter().filter_map(|r| r.distance()).collect();
        f.debug_struct("ReadingTable")
            .field("valid_counts", &valid.len())
            .field("nearest", &valid.iter().copied().reduce(f64::min))
            .field("farthest", &valid.iter().copied().reduce(f64::max))
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Bit-exact equality of readings (distances compared as bits).
    fn same(a: Reading, b: Reading) -> bool {
        match (a, b) {
            (Reading::Valid(x), Reading::Valid(y)) => x.to_bits() == y.to_bits(),
            _ => a == b,
        }
    }

    #[test]
    fn table_is_classify_bit_for_bit() {
        let table: Vec<[f64; 2]> = DATASHEET.iter().map(|&[d, v]| [d, v * 0.97]).collect();
        let calibrations = [
            Calibration::Datasheet,
            Calibration::Table(table),
            Calibration::Fit {
                k: 0.332,
                d0: 0.04,
                v0: 0.015,
            },
        ];
        for cal in &calibrations {
            for reference_voltage in [5.0, 3.3, 2.56] {
                let adc = Adc { reference_voltage };
                let t = ReadingTable::new(cal, &adc);
                for count in 0..=u16::MAX {
                    let (got, want) = (t.get(count), classify(count, cal, &adc));
                    assert!(
                        same(got, want),
                        "{cal:?} {adc:?} {count}: {got:?} vs {want:?}"
                    );
                }
            }
        }
        let none = ReadingTable::constant(Reading::OutOfRange);
        assert!((0..=u16::MAX).all(|c| none.get(c) == Reading::OutOfRange));
    }

    const ADC: Adc = Adc {
        reference_voltage: 5.0,
    };

    #[test]
    fn datasheet_points_within_two_percent() {
        for cal in [
            Calibration::Datasheet,
            Calibration::Table(DATASHEET.to_vec()),
        ] {
            for [d, v] in DATASHEET {
                let got = cal.voltage(d);
                assert!((got - v).abs() / v < 0.02, "{d} m: {got} V vs {v} V");
            }
        }
    }

    #[test]
    fn interpolation_between_points_follows_the_hyperbola() {
        // Between points the model should stay near the common fit V = 0.332/(d+0.04)+0.015,
        // which itself is within ~3 % of the datasheet.
        let fit = Calibration::Fit {
            k: 0.332,
            d0: 0.04,
            v0: 0.015,
        };
        for i in 0..=70 {
            let d = 0.10 + i as f64 * 0.01;
            let a = Calibration::Datasheet.voltage(d);
            let b = fit.voltage(d);
            assert!((a - b).abs() / b < 0.04, "{d}: {a} vs {b}");
        }
    }

    #[test]
    fn adc_count_to_distance_round_trip_within_two_percent() {
        for i in 0..=700 {
            let d = 0.10 + i as f64 * 0.001;
            let c = ADC.count(Calibration::Datasheet.voltage(d));
            match classify(c, &Calibration::Datasheet, &ADC) {
                Reading::Valid(got) => assert!((got - d).abs() / d < 0.02, "{d}: {got}"),
                other => panic!("{d} m gave {other:?} (count {c})"),
            }
        }
    }

    #[test]
    fn fold_back_is_ambiguous_and_far_is_out_of_range() {
        let cal = Calibration::Datasheet;
        // Peak near 6–9 cm, 2.5–2.6 V.
        let (mut peak_d, mut peak_v) = (0.0, 0.0);
        for i in 0..=100 {
            let d = i as f64 * 0.001;
            if cal.voltage(d) > peak_v {
                peak_v = cal.voltage(d);
                peak_d = d;
            }
        }
        assert!((0.06..=0.09).contains(&peak_d), "peak at {peak_d}");
        assert!((2.5..=2.6).contains(&peak_v), "peak {peak_v}");
        for d in [0.07, 0.08, 0.09] {
            assert_eq!(
                classify(ADC.count(cal.voltage(d)), &cal, &ADC),
                Reading::TooCloseOrAmbiguous
            );
        }
        // Closer still, the voltage falls back into the valid band: the ambiguity the
        // behaviours must handle (a 3 cm target reads like a ~15 cm one).
        let v3 = cal.voltage(0.03);
        assert!(matches!(classify(ADC.count(v3), &cal, &ADC), Reading::Valid(d) if d > 0.12));
        for d in [0.85, 1.0, 1.5] {
            assert_eq!(
                classify(ADC.count(cal.voltage(d)), &cal, &ADC),
                Reading::OutOfRange
            );
        }
    }

    #[test]
    fn quantisation_is_the_atmega_formula() {
        assert_eq!(ADC.count(0.0), 0);
        assert_eq!(ADC.count(-1.0), 0);
        assert_eq!(ADC.count(5.0), 1023);
        assert_eq!(ADC.count(2.45), 501); // 2.45 · 1024 / 5 = 501.76
        assert_eq!(ADC.count(0.42), 86);
        let step = 5.0 / 1024.0;
        assert!((ADC.voltage(501) - 501.5 * step).abs() < 1e-12);
    }

    #[test]
    fn validation_rejects_bad_tables() {
        let mut t = DATASHEET.to_vec();
        t[5][1] = 1.5; // rises between 20 and 30 cm
        assert!(matches!(
            Calibration::Table(t).validate(),
            Err(CalibrationError::NotMonotone(_))
        ));
        let short = DATASHEET[..6].to_vec();
        assert!(matches!(
            Calibration::Table(short).validate(),
            Err(CalibrationError::DoesNotCover(..))
        ));
        assert!(Calibration::Fit {
            k: -1.0,
            d0: 0.04,
            v0: 0.0
        }
        .validate()
        .is_err());
        assert!(Calibration::Datasheet.validate().is_ok());
    }

    proptest! {
        // Invariant: on the valid band the curve is strictly decreasing and `distance` inverts
        // `voltage` (for every kind of calibration).
        #[test]
        fn inverse_on_band(d in 0.10f64..0.80, k in 0.2f64..0.5, v0 in 0.0f64..0.05) {
            for cal in [Calibration::Datasheet, Calibration::Fit { k, d0: 0.04, v0 }] {
                let v = cal.voltage(d);
                let back = cal.distance(v).unwrap();
                prop_assert!((back - d).abs() < 1e-9);
                prop_assert!(cal.voltage(d + 1e-4) < v);
            }
        }

        // Invariant: the count is monotone non-increasing in distance on and beyond the band.
        #[test]
        fn count_monotone(d in 0.10f64..2.0, dd in 0.0f64..0.5) {
            let cal = Calibration::Datasheet;
            prop_assert!(ADC.count(cal.voltage(d + dd)) <= ADC.count(cal.voltage(d)));
        }
    }
}
