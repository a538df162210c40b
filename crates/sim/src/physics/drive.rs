//! The drive train: motor set-point → wheel speed (first-order lag, saturation), wheel rotation →
//! encoder counts (quantised at the encoder's counts per revolution), and wheel travel → ground
//! travel (systematic scale errors and random slip, see [`NoiseParams`]).
//!
//! Encoder counts come from the *wheel's* rotation only. Whether the ground follows is the job of
//! the slip model and, when the chassis is against a wall, of the rigid-body solver: a blocked
//! robot's wheels keep turning and counting.

use super::noise::NoiseParams;
use hal::spec::{Motors, Wheels};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::TAU;

/// What the ground saw in one step: the motion the wheels impose on the chassis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct GroundMotion {
    /// Forward travel of the axle midpoint, metres.
    pub distance: f64,
    /// Heading change, radians.
    pub rotation: f64,
}

/// Motors, wheels, encoders and slip of one robot.
#[derive(Clone, Debug)]
pub(crate) struct Drive {
    wheels: Wheels,
    motors: Motors,
    noise: NoiseParams,
    /// Set-points in `[-1, 1]`.
    setpoint: [f64; 2],
    /// Rim speed at the nominal radius, m/s.
    speed: [f64; 2],
    /// Cumulative wheel rotation, radians.
    rotation: [f64; 2],
    /// `1 + s_i`: true / nominal wheel radius (drawn once).
    scale: [f64; 2],
    /// True wheel base (drawn once).
    base: f64,
    /// `1 + ε`: the common scale error (redrawn every `scale_resample_distance`).
    common: f64,
    /// Wheel travel since `common` was drawn, metres.
    since_resample: f64,
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

impl Drive {
    /// Draws the per-run errors (in a fixed order: wheel scales, base, common scale).
    pub(crate) fn new(
        wheels: Wheels,
        motors: Motors,
        noise: NoiseParams,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let mut draw = |sigma: f64| {
            if sigma > 0.0 {
                sigma * normal(rng)
            } else {
                0.0
            }
        };
        let scale = [
            1.0 + draw(noise.wheel_scale_sigma),
            1.0 + draw(noise.wheel_scale_sigma),
        ];
        let base = wheels.base * (1.0 + draw(noise.base_scale_sigma));
        let common = 1.0 + draw(noise.distance_sigma_percent / 100.0);
        Self {
            wheels,
            motors,
            noise,
            setpoint: [0.0; 2],
            speed: [0.0; 2],
            rotation: [0.0; 2],
            scale,
            base,
            common,
            since_resample: 0.0,
        }
    }

    /// New set-points, saturated to `[-1, 1]` (NaN counts as 0).
    pub(crate) fn set_setpoint(&mut self, wheels: [f32; 2]) {
        for (s, w) in self.setpoint.iter_mut().zip(wheels) {
            let w = f64::from(w);
            *s = if w.is_nan() { 0.0 } else { w.clamp(-1.0, 1.0) };
        }
    }

    /// Advance by `dt` seconds: motor lag, wheel rotation, slip. Returns the ground motion.
    pub(crate) fn step(&mut self, dt: f64, rng: &mut ChaCha8Rng) -> GroundMotion {
        let tau = self.motors.time_constant;
        // Exact solution of the first-order lag over the step, and its integral (the travel).
        let decay = if tau > 0.0 { (-dt / tau).exp() } else { 0.0 };
        let wheel_travel: [f64; 2] = std::array::from_fn(|i| {
            let target = self.setpoint[i] * self.motors.max_wheel_speed;
            let v0 = self.speed[i];
            self.speed[i] = target + (v0 - target) * decay;
            let travel = target * dt + (v0 - target) * tau * (1.0 - decay);
            self.rotation[i] += travel / self.wheels.radius;
            travel
        });
        // Ground travel of each wheel: systematic scale, common scale, random slip.
        let mut ground = [0.0; 2];
        for ((g, &dw), scale) in ground.iter_mut().zip(&wheel_travel).zip(self.scale) {
            *g = dw * scale * self.common;
            if self.noise.slip_sigma > 0.0 && dw != 0.0 {
                *g += self.noise.slip_sigma * dw.abs().sqrt() * normal(rng);
            }
        }
        if self.noise.distance_sigma_percent > 0.0 {
            self.since_resample += 0.5 * (wheel_travel[0].abs() + wheel_travel[1].abs());
            if self.since_resample >= self.noise.scale_resample_distance {
                self.since_resample -= self.noise.scale_resample_distance;
                self.common = 1.0 + self.noise.distance_sigma_percent / 100.0 * normal(rng);
            }
        }
        GroundMotion {
            distance: 0.5 * (ground[0] + ground[1]),
            rotation: (ground[1] - ground[0]) / self.base,
        }
    }

    /// Cumulative encoder counts: the wheel rotation quantised at `counts_per_rev` (floor), wrapped
    /// to `i32` as the board's counter would.
    pub(crate) fn encoder_counts(&self) -> [i32; 2] {
        let cpr = f64::from(self.wheels.counts_per_rev);
        self.rotation.map(|r| {
            let c = (r / TAU * cpr).floor() as i64;
            c as i32 // wraps, like the board's 32-bit counter
        })
    }

    /// Cumulative wheel rotation, radians.
    pub(crate) fn rotation(&self) -> [f64; 2] {
        self.rotation
    }

    /// Current rim speeds at the nominal radius, m/s.
    pub(crate) fn speed(&self) -> [f64; 2] {
        self.speed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn drive(noise: NoiseParams) -> (Drive, ChaCha8Rng) {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let wheels = Wheels {
            radius: 0.02,
            base: 0.15,
            counts_per_rev: 256,
        };
        let motors = Motors {
            max_wheel_speed: 0.3,
            time_constant: 0.08,
            command_timeout: 0.2,
        };
        (Drive::new(wheels, motors, noise, &mut rng), rng)
    }

    #[test]
    fn lag_and_saturation() {
        let (mut d, mut rng) = drive(NoiseParams::ideal());
        d.set_setpoint([2.0, -0.5]);
        d.step(0.08, &mut rng);
        // After one time constant: 1 − e⁻¹ of the (saturated) target.
        let expect = 0.3 * (1.0 - (-1.0f64).exp());
        assert!((d.speed()[0] - expect).abs() < 1e-12);
        for _ in 0..100 {
            d.step(0.01, &mut rng);
        }
        assert!((d.speed()[0] - 0.3).abs() < 1e-6 && (d.speed()[1] + 0.15).abs() < 1e-6);
    }

    #[test]
    fn travel_is_the_integral_of_speed() {
        let (mut a, mut rng) = drive(NoiseParams::ideal());
        let (mut b, _) = drive(NoiseParams::ideal());
        a.set_setpoint([1.0, 1.0]);
        b.set_setpoint([1.0, 1.0]);
        let mut da = 0.0;
        for _ in 0..10 {
            da += a.step(0.01, &mut rng).distance;
        }
        let db = b.step(0.1, &mut rng).distance;
        assert!((da - db).abs() < 1e-12, "{da} vs {db}");
    }

    #[test]
    fn encoder_quantisation() {
        let (mut d, mut rng) = drive(NoiseParams::ideal());
        d.set_setpoint([1.0, -1.0]);
        for _ in 0..1000 {
            d.step(0.01, &mut rng);
            let c = d.encoder_counts();
            for (count, rotation) in c.into_iter().zip(d.rotation()) {
                let exact = rotation / TAU * 256.0;
                assert!(f64::from(count) <= exact && exact < f64::from(count) + 1.0);
            }
        }
        assert!(d.encoder_counts()[0] > 0 && d.encoder_counts()[1] < 0);
    }

    #[test]
    fn encoder_wraps_like_i32() {
        let (mut d, _) = drive(NoiseParams::ideal());
        d.rotation = [(f64::from(i32::MAX) + 10.5) / 256.0 * TAU, 0.0];
        assert_eq!(d.encoder_counts()[0], i32::MIN + 9); // MAX + 10 wraps to MIN + 9
    }

    proptest::proptest! {
        // Invariants: rim speed never exceeds the motor limit, and without noise the ground
        // motion is exactly the wheel motion (distance = mean travel, rotation = difference / base).
        #[test]
        fn ideal_ground_motion_is_wheel_motion(
            cmds in proptest::collection::vec((-2.0f32..2.0, -2.0f32..2.0, 1e-3f64..0.05), 1..40)
        ) {
            let (mut d, mut rng) = drive(NoiseParams::ideal());
            for (l, r, dt) in cmds {
                d.set_setpoint([l, r]);
                let before = d.rotation();
                let g = d.step(dt, &mut rng);
                let after = d.rotation();
                let travel = [(after[0] - before[0]) * 0.02, (after[1] - before[1]) * 0.02];
                proptest::prop_assert!(d.speed().iter().all(|v| v.abs() <= 0.3 + 1e-12));
                proptest::prop_assert!((g.distance - 0.5 * (travel[0] + travel[1])).abs() < 1e-12);
                proptest::prop_assert!((g.rotation - (travel[1] - travel[0]) / 0.15).abs() < 1e-10);
            }
        }
    }
}
