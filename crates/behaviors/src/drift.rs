//! Heading drift along a followed wall.
//!
//! The walls of a world are straight, so while the robot follows one steadily the *wall heading*
//! seen in the odometry frame (odometry heading plus the wall's angle in the robot frame, from the
//! side and diagonal rangers) should not change. Whatever change the odometry shows is its own
//! error: a wheel-radius mismatch or slip turns the odometry heading by a few degrees per metre on
//! some floors. [`DriftTracker`] measures that change from the start of steady following (the mean
//! wall heading over a first window of travel) to its end (the wall heading, lightly smoothed, at
//! the last steady sample before the next manoeuvre), so that the corner event can subtract it.
//! Both ends use the same estimator in the same steady state, so its biases cancel; what is left
//! of the drift is the part over the settle phase, the window and the manoeuvre itself; with
//! `drift_extrapolation`, [`DriftRate`] takes that part out too, at the rate the walls showed.
//! With `drift_from_settle`, a wall reached by an interior turn starts from the settle phase's
//! mean heading instead of the window ([`DriftTracker::start_from`]).
//!
//! Invariants (tested): a constant offset of every sample leaves the drift unchanged; the drift
//! is finite and no larger than the spread of the samples; no samples at either end, no drift.

/// Weight of a new sample in the smoothed end heading (about ten samples, 0.2 s at 50 Hz).
const END_SMOOTHING: f64 = 0.1;

/// Wall-heading samples along one wall; see the [module docs](self).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct DriftTracker {
    /// Forward travel since steady following of this wall began, metres.
    travelled: f64,
    /// Sum and count of the wall-heading samples within the first window.
    start_sum: f64,
    start_samples: u32,
    /// Smoothed wall heading at the latest sample.
    end: Option<f64>,
    /// `travelled` at the latest sample.
    end_travelled: f64,
    /// A start heading given from outside (the settle phase's mean wall heading) and how far
    /// before the start of steady following it was measured, metres; replaces the start window.
    start_at: Option<(f64, f64)>,
}

impl DriftTracker {
    /// The robot moved `distance` metres while following.
    pub(crate) fn advance(&mut self, distance: f64) {
        self.travelled += distance.abs();
    }

    /// Measure the drift from `heading`, the mean wall heading `offset` metres before steady
    /// following began (the settle phase), instead of from the first window.
    pub(crate) fn start_from(&mut self, heading: f64, offset: f64) {
        self.start_at = Some((heading, offset));
    }

    /// A steady wall-heading sample (radians, odometry frame); samples within the first `window`
    /// metres of travel make the start heading.
    pub(crate) fn sample(&mut self, heading: f64, window: f64) {
        if self.travelled < window {
            self.start_sum += heading;
            self.start_samples += 1;
        }
        self.end = Some(match self.end {
            Some(e) => e + END_SMOOTHING * (heading - e),
            None => heading,
        });
        self.end_travelled = self.travelled;
    }

    /// The heading drift along this wall (end − start, radians; 0 without samples), and a fresh
    /// tracker for the next wall.
    #[cfg(test)]
    pub(crate) fn take(&mut self) -> f64 {
        self.take_measured(0.0).drift
    }

    /// As [`take`](Self::take), with the travel the drift was measured over: from the middle of
    /// the start window (of `window` metres) to the last sample, metres (0 without samples).
    pub(crate) fn take_measured(&mut self, window: f64) -> Measured {
        let measured = match (self.end, self.start_at) {
            (Some(end), Some((start, offset))) => Measured {
                drift: end - start,
                span: (self.end_travelled + offset).max(0.0),
            },
            (Some(end), None) if self.start_samples > 0 => Measured {
                drift: end - self.start_sum / f64::from(self.start_samples),
                span: (self.end_travelled - 0.5 * window).max(0.0),
            },
            _ => Measured::default(),
        };
        *self = Self::default();
        measured
    }
}

/// The drift measured along one wall.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Measured {
    /// Heading drift, radians.
    pub(crate) drift: f64,
    /// Forward travel it accrued over, metres.
    pub(crate) span: f64,
}

/// The run's drift rate: heading drift per metre of forward travel, from every wall measured so
/// far. A wheel-radius mismatch turns the odometry heading in proportion to the distance driven
/// and is the same all run, so the rate measured along the walls also holds over the travel no
/// wall measurement covers (the settle phase, the start window, an exterior corner's arc).
/// Σ drift / Σ span is the least-squares rate when the drift's random part (slip) has variance
/// ∝ span.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct DriftRate {
    drift: f64,
    span: f64,
}

impl DriftRate {
    /// Walls measured over less travel than this (metres) do not count: on a 1 m wall the
    /// wall-heading estimate has not settled enough to tell drift from its wobble, and the rate
    /// multiplies any error by the unmeasured travel. (0.5 m let the ideal comb's short walls
    /// bias every arc; 1.5 and 2.5 m give nearly the same outcomes.)
    const MIN_SPAN: f64 = 1.5;

    /// Count one wall's measurement.
    pub(crate) fn add(&mut self, m: Measured) {
        if m.span >= Self::MIN_SPAN && m.drift.is_finite() {
            self.drift += m.drift;
            self.span += m.span;
        }
    }

    /// Radians per metre (0 before any wall counted).
    pub(crate) fn rate(&self) -> f64 {
        if self.span > 0.0 {
            self.drift / self.span
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn drift_of(samples: &[(f64, f64)], window: f64) -> f64 {
        let mut t = DriftTracker::default();
        for &(step, heading) in samples {
            t.advance(step);
            t.sample(heading, window);
        }
        t.take()
    }

    #[test]
    fn a_given_start_replaces_the_window() {
        let mut t = DriftTracker::default();
        t.start_from(0.1, 0.05);
        for i in 0..100 {
            t.advance(0.01);
            // The window would average 0.3; the given start is 0.1.
            t.sample(if i < 20 { 0.3 } else { 0.5 }, 0.2);
        }
        let m = t.take_measured(0.2);
        assert!((m.drift - 0.4).abs() < 1e-3, "{m:?}");
        // From 0.05 m before steady following to the last sample, 1 m in.
        assert!((m.span - 1.05).abs() < 1e-9, "{m:?}");
        // The next wall starts from its own window again.
        assert_eq!(t, DriftTracker::default());
    }

    proptest! {
        /// A constant bias of the heading estimate (the ranger angle, or the odometry frame's
        /// orientation) cancels: only changes along the wall count.
        #[test]
        fn a_constant_bias_cancels(
            samples in proptest::collection::vec((0.0f64..0.05, -0.5f64..0.5), 1..200),
            bias in -3.0f64..3.0,
            window in 0.05f64..1.0,
        ) {
            let shifted: Vec<_> = samples.iter().map(|&(d, h)| (d, h + bias)).collect();
            let (a, b) = (drift_of(&samples, window), drift_of(&shifted, window));
            prop_assert!((a - b).abs() < 1e-9, "{} vs {}", a, b);
        }

        /// The drift lies within the range of the samples' spread, and is finite.
        #[test]
        fn the_drift_is_bounded_by_the_samples(
            samples in proptest::collection::vec((0.0f64..0.05, -0.5f64..0.5), 1..200),
            window in 0.05f64..1.0,
        ) {
            let d = drift_of(&samples, window);
            let lo = samples.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
            let hi = samples.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(d.is_finite());
            prop_assert!(d.abs() <= hi - lo + 1e-12, "{} outside ±{}", d, hi - lo);
        }
    }

    proptest! {
        /// A drift proportional to the travel, the same on every wall, is recovered exactly;
        /// walls measured over too little travel do not count.
        #[test]
        fn a_constant_rate_is_recovered(
            rate in -0.1f64..0.1,
            spans in proptest::collection::vec(0.0f64..6.0, 1..20),
        ) {
            let mut r = DriftRate::default();
            for &span in &spans {
                r.add(Measured { drift: rate * span, span });
            }
            let counted = spans.iter().any(|&s| s >= DriftRate::MIN_SPAN);
            let want = if counted { rate } else { 0.0 };
            prop_assert!((r.rate() - want).abs() < 1e-12, "{} vs {}", r.rate(), want);
        }

        /// The rate is a span-weighted mean: it lies between the walls' own rates.
        #[test]
        fn the_rate_lies_between_the_walls_rates(
            walls in proptest::collection::vec((-0.2f64..0.2, 1.5f64..6.0), 1..20),
        ) {
            let mut r = DriftRate::default();
            for &(drift, span) in &walls {
                r.add(Measured { drift, span });
            }
            let rates = walls.iter().map(|&(d, s)| d / s);
            let lo = rates.clone().fold(f64::INFINITY, f64::min);
            let hi = rates.fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(r.rate() >= lo - 1e-12 && r.rate() <= hi + 1e-12);
        }
    }

    #[test]
    fn the_span_runs_from_the_start_window_middle_to_the_last_sample() {
        let mut t = DriftTracker::default();
        for i in 0..300 {
            t.advance(0.01);
            // Samples stop 1 m before the end (the wall ends ahead; no steady samples).
            if i < 200 {
                t.sample(0.001 * f64::from(i), 0.2);
            }
        }
        let m = t.take_measured(0.2);
        assert!((m.span - (2.0 - 0.1)).abs() < 1e-9, "{}", m.span);
        assert!(m.drift > 0.0);
        assert_eq!(
            DriftTracker::default().take_measured(0.2),
            Measured::default()
        );
    }

    #[test]
    fn a_steady_wall_has_no_drift_and_a_turning_odometry_does() {
        let mut t = DriftTracker::default();
        for _ in 0..100 {
            t.advance(0.01);
            t.sample(0.3, 0.2);
        }
        assert!(t.take().abs() < 1e-12);
        // 2°/m of odometry drift over 3 m: the start window averages the first 0.2 m (mean at
        // 0.1 m), the smoothed end lags by about ten 1 cm samples.
        let rate = 2f64.to_radians();
        for i in 0..300 {
            t.advance(0.01);
            t.sample(rate * 0.01 * f64::from(i + 1), 0.2);
        }
        let d = t.take();
        assert!(
            (d - rate * 2.8).abs() < rate * 0.05,
            "{d} vs {}",
            rate * 2.8
        );
    }

    #[test]
    fn no_samples_no_drift_and_take_resets() {
        let mut t = DriftTracker::default();
        assert_eq!(t.take(), 0.0);
        t.advance(1.0);
        // Past the window at once: an end but no start.
        t.sample(0.5, 0.2);
        assert_eq!(t.take(), 0.0);
        assert_eq!(t, DriftTracker::default());
    }
}
