//! Numerical invariants of the sensor and encoder models: the GP2D12 calibrations (monotone on the
//! valid band, the inverse inverts the forward model for every kind of calibration, continuous at
//! the band's ends, every ADC count classified without NaN and monotonically), the encoder counts
//! across the 32-bit wrap, and dead reckoning (straight lines do not turn, left/right mirror
//! symmetry, the heading change is the sum of the steps'). Case counts are modest so that the file
//! runs in seconds in a debug build.

use cornerbot_hal as hal;
use hal::gp2d12::{classify, Adc, Calibration, Reading, ReadingTable, MAX_RANGE, MIN_RANGE};
use hal::odometry::{count_delta, integrate};
use hal::spec::Wheels;
use hal::{Odometry, Pose2};
use proptest::prelude::*;

/// A valid measured table: strictly decreasing voltages over points spanning 10–80 cm, and
/// optionally points outside the band whose voltages follow no rule (a measured fold-back below
/// 10 cm, a noisy tail beyond 80 cm), which `validate` accepts.
fn table_strategy() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (
        0.05f64..=0.10,
        0.80f64..1.0,
        proptest::collection::vec(0.101f64..0.799, 0..10),
        2.0f64..3.0,
        proptest::collection::vec(0.01f64..1.0, 12),
        proptest::collection::vec((0.0f64..0.05, 0.1f64..3.0), 0..5),
        proptest::collection::vec((1.0f64..2.0, 0.05f64..1.5), 0..4),
    )
        .prop_map(|(first, last, mut inner, v_first, steps, below, above)| {
            inner.push(first);
            inner.push(last);
            inner.sort_by(f64::total_cmp);
            inner.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
            // Voltages fall by a positive step per point, ending well above 0.
            let n = inner.len();
            let total: f64 = steps[..n - 1].iter().sum();
            let span = v_first - 0.2;
            let mut v = v_first;
            let mut pts: Vec<[f64; 2]> = Vec::new();
            for (i, d) in inner.into_iter().enumerate() {
                pts.push([d, v]);
                if i + 1 < n {
                    v -= span * steps[i] / total;
                }
            }
            let mut below: Vec<[f64; 2]> = below.into_iter().map(|(d, v)| [d, v]).collect();
            below.sort_by(|a, b| a[0].total_cmp(&b[0]));
            below.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-4);
            let mut above: Vec<[f64; 2]> = above.into_iter().map(|(d, v)| [d, v]).collect();
            above.sort_by(|a, b| a[0].total_cmp(&b[0]));
            above.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-4);
            below.into_iter().chain(pts).chain(above).collect()
        })
}

fn calibration_strategy() -> impl Strategy<Value = Calibration> {
    prop_oneof![
        1 => Just(Calibration::Datasheet),
        3 => table_strategy().prop_map(Calibration::Table),
        2 => (0.2f64..0.5, -0.05f64..0.1, 0.0f64..0.05)
            .prop_map(|(k, d0, v0)| Calibration::Fit { k, d0, v0 }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// On the valid band every kind of calibration is strictly decreasing and `distance` inverts
    /// `voltage`; the curve is continuous where the fold-back and the tail meet the band, and
    /// positive and finite everywhere beyond contact.
    #[test]
    fn every_calibration_inverts_on_the_band(cal in calibration_strategy(), t in 0.0f64..=1.0, far in 0.0f64..20.0) {
        prop_assert!(cal.validate().is_ok(), "{:?}: {:?}", cal, cal.validate());
        let d = MIN_RANGE + t * (MAX_RANGE - MIN_RANGE);
        let v = cal.voltage(d);
        let back = cal.distance(v);
        prop_assert!(back.is_some_and(|b| (b - d).abs() < 1e-9), "{:?}: {} m -> {} V -> {:?}", cal, d, v, back);
        if d + 1e-4 <= MAX_RANGE {
            prop_assert!(cal.voltage(d + 1e-4) < v);
        }
        for edge in [MIN_RANGE, MAX_RANGE] {
            let jump = (cal.voltage(edge - 1e-9) - cal.voltage(edge + 1e-9)).abs();
            prop_assert!(jump < 1e-6, "{:?}: jump {} V at {} m", cal, jump, edge);
        }
        let vf = cal.voltage(far);
        prop_assert!(vf.is_finite() && vf > 0.0, "{:?}: V({}) = {}", cal, far, vf);
    }

    /// Every u16 ADC count, through any calibration and reference voltage, is classified: a
    /// distance inside 10–80 cm (finite, never NaN) that does not grow as the count (the voltage)
    /// grows, "too close" above the 10 cm voltage and "out of range" below the 80 cm one.
    #[test]
    fn every_count_is_classified_monotonically(cal in calibration_strategy(), vref in 1.0f64..6.0) {
        let adc = Adc { reference_voltage: vref };
        let table = ReadingTable::new(&cal, &adc);
        let (v10, v80) = (cal.voltage_at_min_range(), cal.voltage_at_max_range());
        let mut last_distance = f64::INFINITY;
        let mut seen_too_close = false;
        for count in 0..=u16::MAX {
            let r = table.get(count);
            let v = adc.voltage(count);
            match r {
                Reading::Valid(d) => {
                    prop_assert!((MIN_RANGE..=MAX_RANGE).contains(&d), "count {}: {}", count, d);
                    prop_assert!(d <= last_distance, "count {}: {} after {}", count, d, last_distance);
                    prop_assert!(!seen_too_close);
                    prop_assert!((v80..=v10).contains(&v));
                    last_distance = d;
                }
                Reading::TooCloseOrAmbiguous => {
                    prop_assert!(v > v10);
                    seen_too_close = true;
                }
                Reading::OutOfRange => {
                    prop_assert!(v < v80, "count {} ({} V) out of range in [{}, {}]", count, v, v80, v10);
                    prop_assert!(last_distance.is_infinite() && !seen_too_close);
                }
            }
            if count < 1100 {
                // The table is `classify`, count for count.
                prop_assert_eq!(r, classify(count, &cal, &adc));
            }
        }
    }

    /// The count a wheel shows wraps like the board's 32-bit counter, and the wrapping delta of
    /// two readings is the travel between them, also across the i32 boundary.
    #[test]
    fn encoder_deltas_survive_the_wrap(
        laps in -3i64..3, offset in -5_000i64..5_000, step in -100_000i64..100_000
    ) {
        let w = Wheels { radius: 0.02, base: 0.15, counts_per_rev: 256 };
        let m = w.metres_per_count();
        let c0 = laps * (1i64 << 32) + (1i64 << 31) + offset;
        // Half a count in, so floor() is not at the mercy of rounding.
        let t0 = (c0 as f64 + 0.5) * m;
        let t1 = ((c0 + step) as f64 + 0.5) * m;
        let (a, b) = (w.encoder_count(t0), w.encoder_count(t1));
        prop_assert_eq!(i64::from(count_delta(a, b)), step);
        let mut o = Odometry::new(w);
        o.update([a, a]);
        let s = o.update([b, b]);
        prop_assert!((s.distance - step as f64 * m).abs() < 1e-9);
        prop_assert_eq!(s.rotation, 0.0);
    }

    /// Dead reckoning: equal wheel deltas never turn; swapping the wheels mirrors the path
    /// (y and θ change sign); the heading change is the sum of the steps' rotations.
    #[test]
    fn dead_reckoning_is_mirror_symmetric(
        deltas in proptest::collection::vec((-400i32..400, -400i32..400), 1..40)
    ) {
        let w = Wheels { radius: 0.02, base: 0.15, counts_per_rev: 256 };
        let (mut o, mut mirror, mut straight) = (Odometry::new(w), Odometry::new(w), Odometry::new(w));
        let (mut l, mut r) = (0i32, 0i32);
        o.update([0, 0]);
        mirror.update([0, 0]);
        straight.update([0, 0]);
        let mut rot_sum = 0.0;
        let mut fwd = 0i32;
        for &(dl, dr) in &deltas {
            l = l.wrapping_add(dl);
            r = r.wrapping_add(dr);
            fwd = fwd.wrapping_add(dl);
            rot_sum += o.update([l, r]).rotation;
            mirror.update([r, l]);
            straight.update([fwd, fwd]);
        }
        let (p, q) = (o.pose(), mirror.pose());
        prop_assert!((p.x - q.x).abs() < 1e-9 && (p.y + q.y).abs() < 1e-9 && (p.theta + q.theta).abs() < 1e-12,
            "{:?} vs mirror {:?}", p, q);
        let expected = f64::from(r - l) * w.metres_per_count() / w.base;
        prop_assert!((p.theta - expected).abs() < 1e-9 && (rot_sum - expected).abs() < 1e-9);
        let s = straight.pose();
        prop_assert_eq!(s.theta, 0.0);
        prop_assert_eq!(s.y, 0.0);
        prop_assert!((s.x - f64::from(fwd) * w.metres_per_count()).abs() < 1e-9);
    }

    /// A straight step goes straight whatever the heading; a step and its reverse come back.
    #[test]
    fn a_step_and_its_reverse_cancel(ds in -2.0f64..2.0, k in -10.0f64..10.0, th in -10.0f64..10.0) {
        let p0 = Pose2::new(0.3, -0.2, th);
        let there = integrate(p0, ds, k * ds);
        let back = integrate(there, -ds, -k * ds);
        prop_assert!((back.x - p0.x).abs() < 1e-9 && (back.y - p0.y).abs() < 1e-9);
        prop_assert!((back.theta - p0.theta).abs() < 1e-12);
        let line = integrate(p0, ds, 0.0);
        prop_assert_eq!(line.theta, th);
        let cross = (line.x - p0.x) * th.sin() - (line.y - p0.y) * th.cos();
        prop_assert!(cross.abs() < 1e-12, "off the line by {}", cross);
    }
}

/// A measured table whose fold-back below 10 cm lies below the band's voltages (valid: only the
/// band must be monotone) was inverted on the wrong segment: 2.0 V read as 10 cm, the clamp,
/// instead of about 12.7 cm.
#[test]
fn a_table_with_a_fold_back_inverts_on_the_band() {
    let mut points: Vec<[f64; 2]> = (0..9).map(|i| [0.01 * f64::from(i), 1.0]).collect();
    points.extend(hal::gp2d12::DATASHEET);
    let cal = Calibration::Table(points);
    assert_eq!(cal.validate(), Ok(()));
    for d in [0.11, 0.127, 0.15, 0.3, 0.75] {
        let v = cal.voltage(d);
        let back = cal.distance(v).unwrap();
        assert!((back - d).abs() < 1e-9, "{d} m -> {v} V -> {back} m");
    }
}
