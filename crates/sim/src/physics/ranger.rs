//! The five simulated GP2D12 rangers: when each measures, what its rays hit, and the count the
//! ADC reads.
//!
//! - Timing: each sensor measures on its own clock, one measurement every `38.3 ± 9.6` ms
//!   (datasheet). Intervals are drawn uniformly from that band — the datasheet gives the band, not
//!   the distribution — and each sensor starts at an independent random phase. Between
//!   measurements the output (and so the ADC count) holds. At power-up every sensor is taken to
//!   have a valid measurement (the robot was switched on before the run).
//! - Geometry: a measurement casts `beam.rays` rays from the mount, spread evenly over
//!   `±beam.half_angle_deg`, against the walls only (a parry ray cast through rapier's query
//!   pipeline, filter: fixed colliders). Rays that hit nothing read the no-target distance
//!   `beam.max_range`.
//! - Combination ([`BeamMix`]): `Nearest` takes the voltage of the nearest hit; `Mean` averages
//!   the rays' voltages.
//! - Voltage: the sensor's calibration curve (with fold-back and far tail, [`hal::gp2d12`]) ×
//!   a per-unit gain `1 + g`, `g ~ N(0, sensor_gain_sigma²)` drawn once, plus Gaussian noise
//!   `N(0, sensor_voltage_sigma²)` per measurement; then the 10-bit ADC against its reference.
//!
//! Rays are cast only when a sensor measures (about 26 times a second per sensor), not every
//! physics step, and with no allocation.

use super::noise::NoiseParams;
use hal::gp2d12::{Adc, Calibration};
use hal::spec::{BeamMix, RobotSpec};
use hal::{Pose2, NUM_RANGERS};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier2d::prelude::{QueryPipeline, Ray, Vector};

/// Mean interval between two measurements of one sensor, seconds (datasheet).
pub const UPDATE_PERIOD_MEAN: f64 = 0.0383;
/// Half-width of the band the interval lies in, seconds (datasheet: ± 9.6 ms).
pub const UPDATE_PERIOD_SPREAD: f64 = 0.0096;

/// Most rays per beam (the robot description allows 1‥=64).
const MAX_RAYS: usize = 64;

#[derive(Clone, Debug)]
struct Unit {
    x: f64,
    y: f64,
    heading: f64,
    calibration: Calibration,
    gain: f64,
    /// Next measurement time, seconds.
    next: f64,
    /// Time of the last measurement, seconds.
    last: f64,
    /// Measurements so far.
    updates: u64,
    /// The held ADC count.
    count: u16,
}

/// The rangers of one robot.
#[derive(Clone, Debug)]
pub(crate) struct Rangers {
    units: [Unit; NUM_RANGERS],
    /// Ray directions relative to the mount heading, radians.
    offsets: [f64; MAX_RAYS],
    rays: usize,
    max_range: f64,
    mix: BeamMix,
    adc: Adc,
    voltage_sigma: f64,
}

fn interval(rng: &mut ChaCha8Rng) -> f64 {
    rng.random_range(
        (UPDATE_PERIOD_MEAN - UPDATE_PERIOD_SPREAD)..=(UPDATE_PERIOD_MEAN + UPDATE_PERIOD_SPREAD),
    )
}

impl Rangers {
    /// Draws gains and phases (in a fixed order: gains of sensors 0‥4, then phases 0‥4).
    /// `spec` must be valid (five sensors).
    pub(crate) fn new(spec: &RobotSpec, noise: &NoiseParams, rng: &mut ChaCha8Rng) -> Self {
        let mut gains = [1.0; NUM_RANGERS];
        if noise.sensor_gain_sigma > 0.0 {
            for g in &mut gains {
                let z: f64 = rng.sample(StandardNormal);
                *g = 1.0 + noise.sensor_gain_sigma * z;
            }
        }
        let units = std::array::from_fn(|i| {
            let s = &spec.sensors[i];
            Unit {
                x: s.x,
                y: s.y,
                heading: s.heading(),
                calibration: s.calibration.clone(),
                gain: gains[i],
                next: 0.0,
                last: 0.0,
                updates: 0,
                count: 0,
            }
        });
        // The beam model's ray directions (hal), worked out once.
        let mut offsets = [0.0; MAX_RAYS];
        let mut rays = 0;
        for (o, v) in offsets.iter_mut().zip(spec.beam.ray_offsets()) {
            *o = v;
            rays += 1;
        }
        let mut r = Self {
            units,
            offsets,
            rays,
            max_range: spec.beam.max_range,
            mix: spec.beam.mix,
            adc: spec.adc,
            voltage_sigma: noise.sensor_voltage_sigma,
        };
        for u in &mut r.units {
            let first = interval(rng);
            u.next = rng.random_range(0.0..first);
        }
        r
    }

    /// Take the power-up measurement of every sensor at `pose`.
    pub(crate) fn initialise(
        &mut self,
        pose: Pose2,
        query: &QueryPipeline<'_>,
        rng: &mut ChaCha8Rng,
    ) {
        for i in 0..NUM_RANGERS {
            self.measure(i, pose, query, rng);
            self.units[i].updates = 0;
        }
    }

    /// Run every measurement due in `(t0, t1]`, with the pose interpolated linearly between
    /// `p0` (at `t0`) and `p1` (at `t1`).
    pub(crate) fn advance(
        &mut self,
        t0: f64,
        t1: f64,
        p0: Pose2,
        p1: Pose2,
        query: &QueryPipeline<'_>,
        rng: &mut ChaCha8Rng,
    ) {
        let span = t1 - t0;
        for i in 0..NUM_RANGERS {
            while self.units[i].next <= t1 {
                let t = self.units[i].next;
                let a = if span > 0.0 {
                    ((t - t0) / span).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let pose = Pose2::new(
                    p0.x + a * (p1.x - p0.x),
                    p0.y + a * (p1.y - p0.y),
                    p0.theta + a * (p1.theta - p0.theta),
                );
                self.measure(i, pose, query, rng);
                let u = &mut self.units[i];
                u.last = t;
                u.next = t + interval(rng);
            }
        }
    }

    fn measure(&mut self, i: usize, pose: Pose2, query: &QueryPipeline<'_>, rng: &mut ChaCha8Rng) {
        let u = &self.units[i];
        let [ox, oy] = pose.transform_point([u.x, u.y]);
        let origin = Vector::new(ox as f32, oy as f32);
        let mut nearest = f64::INFINITY;
        let mut sum_v = 0.0;
        for k in 0..self.rays {
            let dir = pose.theta + u.heading + self.offsets[k];
            let ray = Ray::new(origin, Vector::new(dir.cos() as f32, dir.sin() as f32));
            let d = query
                .cast_ray(&ray, self.max_range as f32, true)
                .map_or(self.max_range, |(_, toi)| f64::from(toi));
            match self.mix {
                BeamMix::Nearest => nearest = nearest.min(d),
                BeamMix::Mean => sum_v += u.calibration.voltage(d),
            }
        }
        let clean = match self.mix {
            BeamMix::Nearest => u.calibration.voltage(nearest),
            BeamMix::Mean => sum_v / self.rays as f64,
        };
        let mut v = clean * u.gain;
        if self.voltage_sigma > 0.0 {
            let z: f64 = rng.sample(StandardNormal);
            v += self.voltage_sigma * z;
        }
        let count = self.adc.count(v);
        let u = &mut self.units[i];
        u.count = count;
        u.updates += 1;
    }

    /// The held ADC counts.
    pub(crate) fn counts(&self) -> [u16; NUM_RANGERS] {
        std::array::from_fn(|i| self.units[i].count)
    }

    /// Measurements taken by each sensor since power-up.
    pub(crate) fn updates(&self) -> [u64; NUM_RANGERS] {
        std::array::from_fn(|i| self.units[i].updates)
    }

    /// Time of each sensor's last measurement, seconds.
    pub(crate) fn last_update(&self) -> [f64; NUM_RANGERS] {
        std::array::from_fn(|i| self.units[i].last)
    }
}
