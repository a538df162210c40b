//! A minimal kinematic test bench: walls as segments, a differential-drive robot integrated from
//! the wheel set-points (no lag, no slip), encoder counts from wheel travel, and ranger counts
//! from one ray per sensor through hal's GP2D12 model and ADC. Synthetic frames for the
//! behaviour tests; the physics back end is tested in `sim`.
#![allow(dead_code)]

use hal::{MotorCommand, Pose2, RobotSpec, SensorFrame, NUM_RANGERS};

pub type Wall = ([f64; 2], [f64; 2]);

/// Closed polygon → walls.
pub fn polygon(vertices: &[[f64; 2]]) -> Vec<Wall> {
    (0..vertices.len())
        .map(|i| (vertices[i], vertices[(i + 1) % vertices.len()]))
        .collect()
}

pub struct Bench {
    pub spec: RobotSpec,
    pub walls: Vec<Wall>,
    pub pose: Pose2,
    /// Cumulative wheel travel, metres.
    pub travel: [f64; 2],
    pub wheel_speed: [f64; 2],
    pub time_us: u64,
    pub seq: u32,
    /// True path length of the axle midpoint.
    pub path: f64,
}

const FRAME_US: u64 = 20_000;
const SUBSTEPS: u32 = 10;

impl Bench {
    pub fn new(walls: Vec<Wall>, pose: Pose2) -> Self {
        Self {
            spec: RobotSpec::paper(),
            walls,
            pose,
            travel: [0.0; 2],
            wheel_speed: [0.0; 2],
            time_us: 0,
            seq: 0,
            path: 0.0,
        }
    }

    /// Distance along the ray from `o` in direction `a` to the nearest wall.
    pub fn cast(&self, o: [f64; 2], a: f64) -> Option<f64> {
        let d = [a.cos(), a.sin()];
        let mut best: Option<f64> = None;
        for &(p, q) in &self.walls {
            let e = [q[0] - p[0], q[1] - p[1]];
            let den = d[0] * e[1] - d[1] * e[0];
            if den.abs() < 1e-12 {
                continue;
            }
            let w = [p[0] - o[0], p[1] - o[1]];
            let t = (w[0] * e[1] - w[1] * e[0]) / den;
            let s = (w[0] * d[1] - w[1] * d[0]) / den;
            if t > 0.0 && (0.0..=1.0).contains(&s) {
                best = Some(best.map_or(t, |b: f64| b.min(t)));
            }
        }
        best
    }

    /// The true distance each ranger sees.
    pub fn distances(&self) -> [f64; NUM_RANGERS] {
        std::array::from_fn(|i| {
            let m = &self.spec.sensors[i];
            let o = self.pose.transform_point([m.x, m.y]);
            self.cast(o, self.pose.theta + m.heading())
                .unwrap_or(1.5)
                .min(1.5)
        })
    }

    /// The ADC count a ranger gives at distance `d`.
    pub fn count(&self, sensor: usize, d: f64) -> u16 {
        let v = self.spec.sensors[sensor].calibration.voltage(d);
        self.spec.adc.count(v)
    }

    pub fn frame(&self) -> SensorFrame {
        let d = self.distances();
        let m = self.spec.wheels.metres_per_count();
        SensorFrame {
            seq: self.seq,
            board_time_us: self.time_us,
            ranges: std::array::from_fn(|i| self.count(i, d[i])),
            encoders: [
                (self.travel[0] / m).floor() as i32,
                (self.travel[1] / m).floor() as i32,
            ],
        }
    }

    pub fn apply(&mut self, c: &MotorCommand) {
        let v = self.spec.motors.max_wheel_speed;
        self.wheel_speed = [
            f64::from(c.wheels[0].clamp(-1.0, 1.0)) * v,
            f64::from(c.wheels[1].clamp(-1.0, 1.0)) * v,
        ];
    }

    /// Advance one frame period.
    pub fn advance(&mut self) {
        let dt = FRAME_US as f64 * 1e-6 / f64::from(SUBSTEPS);
        for _ in 0..SUBSTEPS {
            let dl = self.wheel_speed[0] * dt;
            let dr = self.wheel_speed[1] * dt;
            self.travel[0] += dl;
            self.travel[1] += dr;
            let ds = 0.5 * (dl + dr);
            let dth = (dr - dl) / self.spec.wheels.base;
            self.pose = hal::odometry::integrate(self.pose, ds, dth);
            self.path += ds.abs();
        }
        self.time_us += FRAME_US;
        self.seq += 1;
    }

    /// Smallest distance from the chassis centre to any wall.
    pub fn clearance(&self) -> f64 {
        let c = [self.pose.x, self.pose.y];
        self.walls
            .iter()
            .map(|&(a, b)| point_segment(c, a, b))
            .fold(f64::INFINITY, f64::min)
    }
}

pub fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let t = ((ap[0] * ab[0] + ap[1] * ab[1]) / (ab[0] * ab[0] + ab[1] * ab[1])).clamp(0.0, 1.0);
    let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
    (p[0] - q[0]).hypot(p[1] - q[1])
}
