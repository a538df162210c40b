//! Behaviour of the rapier2d back end: rangers against the datasheet and their timing, encoders
//! and odometry, the stall case, slip statistics, determinism, run limits.

use cornerbot_sim::physics::{
    BuildError, NoiseParams, NoiseProfile, PhysicsConfig, PhysicsRobot, UPDATE_PERIOD_MEAN,
    UPDATE_PERIOD_SPREAD,
};
use hal::gp2d12::{self, Reading};
use hal::{Error as _, ErrorKind, MotorCommand, Odometry, Pose2, Robot, RobotSpec, SensorFrame};
use world::{Polygon, StartSpec, World};

/// An axis-aligned rectangular room.
fn room(w: f64, h: f64) -> World {
    let world = World {
        name: "test-room".into(),
        description: String::new(),
        boundary: Polygon {
            vertices: vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]],
        },
        islands: vec![],
        start: StartSpec::default(),
    };
    world.validate().expect("valid test world");
    world
}

fn config(noise: NoiseParams, seed: u64, max_time_s: f64) -> PhysicsConfig {
    PhysicsConfig {
        noise,
        seed,
        max_time_s,
        ..PhysicsConfig::default()
    }
}

fn drive(robot: &mut PhysicsRobot, wheels: [f32; 2]) -> SensorFrame {
    let f = robot.next_frame().expect("frame");
    robot
        .apply(&MotorCommand { seq: f.seq, wheels })
        .expect("apply");
    f
}

#[test]
fn front_ranger_reads_the_datasheet_distance() {
    // The front sensor (index 2) faces +x from x = 0.09 on the chassis; put the wall at distance d
    // from the sensor and read the power-up measurement of the first frame.
    let spec = RobotSpec::paper();
    let mount_x = spec.sensors[2].x;
    let world = room(4.0, 4.0);
    for i in 0..=35 {
        let d = 0.10 + 0.02 * i as f64;
        let start = Pose2::new(4.0 - d - mount_x, 2.0, 0.0);
        let mut robot =
            PhysicsRobot::new(&world, &spec, start, &config(NoiseParams::ideal(), 1, 1.0)).unwrap();
        let frame = robot.next_frame().unwrap();
        let count = frame.ranges[2];
        let expect = spec.adc.count(gp2d12::Calibration::Datasheet.voltage(d));
        assert!(
            count.abs_diff(expect) <= 1,
            "{d} m: count {count}, datasheet {expect}"
        );
        match spec.reading(2, count) {
            Reading::Valid(got) => assert!((got - d).abs() / d < 0.02, "{d} m read as {got}"),
            other => panic!("{d} m read as {other:?}"),
        }
    }
}

#[test]
fn too_close_and_out_of_range_are_classified() {
    let spec = RobotSpec::paper();
    let world = room(4.0, 4.0);
    // Front wall 7 cm from the front sensor: fold-back region.
    let start = Pose2::new(4.0 - 0.07 - spec.sensors[2].x, 2.0, 0.0);
    let mut robot =
        PhysicsRobot::new(&world, &spec, start, &config(NoiseParams::ideal(), 1, 1.0)).unwrap();
    let f = robot.next_frame().unwrap();
    assert_eq!(spec.reading(2, f.ranges[2]), Reading::TooCloseOrAmbiguous);
    // In the middle of the room the side rangers see nothing within 80 cm.
    let mut robot = PhysicsRobot::new(
        &world,
        &spec,
        Pose2::new(2.0, 2.0, 0.0),
        &config(NoiseParams::ideal(), 1, 1.0),
    )
    .unwrap();
    let f = robot.next_frame().unwrap();
    assert_eq!(spec.reading(0, f.ranges[0]), Reading::OutOfRange);
    assert_eq!(spec.reading(4, f.ranges[4]), Reading::OutOfRange);
}

#[test]
fn ranger_timing_within_the_datasheet_band_and_held_between() {
    let spec = RobotSpec::paper();
    let world = room(4.0, 4.0);
    let mut robot = PhysicsRobot::new(
        &world,
        &spec,
        Pose2::new(1.0, 1.0, 0.3),
        &config(NoiseProfile::HardFloor.params(), 5, 120.0),
    )
    .unwrap();
    let mut last = robot.truth().ranger_last_update_s;
    let mut updates = robot.truth().ranger_updates;
    let mut intervals: Vec<Vec<f64>> = vec![Vec::new(); 5];
    let mut first: Vec<Option<f64>> = vec![None; 5];
    let mut prev_ranges = drive(&mut robot, [0.3, 0.5]).ranges;
    while let Ok(f) = robot.next_frame() {
        robot
            .apply(&MotorCommand {
                seq: f.seq,
                wheels: [0.3, 0.5],
            })
            .unwrap();
        let t = robot.truth();
        for i in 0..5 {
            let n = t.ranger_updates[i] - updates[i];
            // At most one measurement per 20 ms frame (the shortest interval is 28.7 ms).
            assert!(n <= 1);
            if n == 1 {
                if first[i].is_none() {
                    first[i] = Some(t.ranger_last_update_s[i]);
                } else {
                    intervals[i].push(t.ranger_last_update_s[i] - last[i]);
                }
            } else {
                // Held between measurements.
                assert_eq!(
                    f.ranges[i], prev_ranges[i],
                    "sensor {i} changed without a measurement"
                );
            }
        }
        last = t.ranger_last_update_s;
        updates = t.ranger_updates;
        prev_ranges = f.ranges;
    }
    for (i, iv) in intervals.iter().enumerate() {
        let mean = iv.iter().sum::<f64>() / iv.len() as f64;
        let (lo, hi) = (
            UPDATE_PERIOD_MEAN - UPDATE_PERIOD_SPREAD - 1e-9,
            UPDATE_PERIOD_MEAN + UPDATE_PERIOD_SPREAD + 1e-9,
        );
        assert!(iv.len() > 3000, "sensor {i}: {} intervals", iv.len());
        assert!(
            (mean - 0.0383).abs() < 0.0005,
            "sensor {i}: mean interval {mean}"
        );
        assert!(
            iv.iter().all(|&x| (lo..=hi).contains(&x)),
            "sensor {i}: interval out of band"
        );
        let min = iv.iter().copied().fold(f64::INFINITY, f64::min);
        let max = iv.iter().copied().fold(0.0, f64::max);
        assert!(
            min < 0.030 && max > 0.046,
            "sensor {i}: band not used: {min}..{max}"
        );
    }
    // Independent phases: the sensors do not measure in lock-step.
    let firsts: Vec<f64> = first.iter().map(|f| f.unwrap()).collect();
    for a in 0..5 {
        for b in a + 1..5 {
            assert!(
                (firsts[a] - firsts[b]).abs() > 1e-6,
                "sensors {a} and {b} in phase"
            );
        }
    }
}

#[test]
fn encoders_and_odometry_follow_the_true_pose_without_slip() {
    // Ideal profile, open loop: forward, arc, spin, in a big room; odometry from the encoder
    // counts must track the true pose up to count quantisation.
    let spec = RobotSpec::paper();
    let world = room(10.0, 10.0);
    let start = Pose2::new(3.0, 3.0, 0.0);
    let mut robot =
        PhysicsRobot::new(&world, &spec, start, &config(NoiseParams::ideal(), 3, 60.0)).unwrap();
    let mut odo = Odometry::new(spec.wheels).with_pose(start);
    let pattern: [([f32; 2], usize); 4] = [
        ([1.0, 1.0], 300),
        ([0.8, 0.4], 200),
        ([-0.5, 0.5], 150),
        ([0.6, 1.0], 250),
    ];
    for (wheels, frames) in pattern {
        for _ in 0..frames {
            let f = drive(&mut robot, wheels);
            odo.update(f.encoders);
        }
    }
    let f = robot.next_frame().unwrap();
    odo.update(f.encoders);
    let (o, t) = (odo.pose(), robot.truth().pose);
    assert!(!robot.truth().in_contact && robot.truth().contact_count == 0);
    // ~5 m driven; quantisation (0.49 mm per count) accumulates to at most millimetres.
    assert!(
        (o.x - t.x).abs() < 0.01 && (o.y - t.y).abs() < 0.01,
        "odometry {o:?} vs truth {t:?}"
    );
    assert!(
        (o.theta - t.theta).abs() < 0.01,
        "odometry {o:?} vs truth {t:?}"
    );
    // Counts are the wheel rotation quantised at 256 per revolution.
    let rot = robot.truth().wheel_rotation;
    for (count, rotation) in f.encoders.into_iter().zip(rot) {
        let exact = rotation / std::f64::consts::TAU * 256.0;
        assert_eq!(count, exact.floor() as i32);
    }
}

#[test]
fn driving_into_a_wall_stalls_the_body_while_counts_grow() {
    let spec = RobotSpec::paper();
    let world = room(3.0, 3.0);
    // Facing the east wall, 0.3 m away (chassis front at x = 2.7 - 0.1 + 0.1 = 2.7).
    let start = Pose2::new(2.6, 1.5, 0.0);
    let mut robot =
        PhysicsRobot::new(&world, &spec, start, &config(NoiseParams::ideal(), 1, 30.0)).unwrap();
    for _ in 0..150 {
        drive(&mut robot, [1.0, 1.0]); // 3 s: reaches the wall after ~1 s
    }
    let t1 = robot.truth();
    let c1 = robot.next_frame().unwrap().encoders;
    robot
        .apply(&MotorCommand {
            seq: 0,
            wheels: [1.0, 1.0],
        })
        .unwrap();
    for _ in 0..100 {
        drive(&mut robot, [1.0, 1.0]); // 2 s more, pushing
    }
    let t2 = robot.truth();
    let c2 = robot.next_frame().unwrap().encoders;
    // The body is against the wall and stays there.
    let front = t2.pose.x + 0.5 * spec.chassis.length;
    assert!((front - 3.0).abs() < 0.005, "chassis front at {front}");
    assert!(
        (t2.pose.x - t1.pose.x).abs() < 0.002,
        "body moved {} m while blocked",
        t2.pose.x - t1.pose.x
    );
    assert!(t2.pose.theta.abs() < 0.01);
    assert!(t2.in_contact && t2.contact_count >= 1);
    // The wheels kept turning: 2 s at 0.3 m/s = 0.6 m of counts.
    let m = spec.wheels.metres_per_count();
    for i in 0..2 {
        let travel = f64::from(c2[i] - c1[i]) * m;
        assert!((travel - 0.6).abs() < 0.02, "wheel {i} counted {travel} m");
    }
}

#[test]
fn motor_watchdog_stops_the_robot() {
    let spec = RobotSpec::paper();
    let world = room(10.0, 10.0);
    let mut robot = PhysicsRobot::new(
        &world,
        &spec,
        Pose2::new(2.0, 5.0, 0.0),
        &config(NoiseParams::ideal(), 1, 30.0),
    )
    .unwrap();
    robot.next_frame().unwrap();
    robot
        .apply(&MotorCommand {
            seq: 0,
            wheels: [1.0, 1.0],
        })
        .unwrap();
    for _ in 0..100 {
        robot.next_frame().unwrap(); // 2 s without a new command
    }
    let t = robot.truth();
    assert!(
        t.wheel_speed.iter().all(|v| v.abs() < 1e-6),
        "{:?}",
        t.wheel_speed
    );
    // Moved only for ~0.2 s (+ the lag): well under 0.1 m.
    assert!(
        t.path_length > 0.02 && t.path_length < 0.1,
        "{}",
        t.path_length
    );
}

#[test]
fn end_of_stream_at_the_time_limit() {
    let spec = RobotSpec::paper();
    let world = room(4.0, 4.0);
    let mut robot = PhysicsRobot::new(
        &world,
        &spec,
        Pose2::new(2.0, 2.0, 0.0),
        &config(NoiseParams::ideal(), 1, 1.0),
    )
    .unwrap();
    let mut frames = 0;
    let err = loop {
        match robot.next_frame() {
            Ok(f) => {
                assert_eq!(f.seq, frames);
                assert_eq!(f.board_time_us, u64::from(frames) * 20_000);
                frames += 1;
            }
            Err(e) => break e,
        }
    };
    assert_eq!(frames, 51); // t = 0, 20 ms, …, 1000 ms
    assert_eq!(err.kind(), ErrorKind::EndOfStream);
    assert!((robot.time_s() - 1.0).abs() < 1e-9);
}

#[test]
fn start_inside_a_wall_is_refused() {
    let spec = RobotSpec::paper();
    let world = room(4.0, 4.0);
    let cfg = config(NoiseParams::ideal(), 1, 1.0);
    let e = PhysicsRobot::new(&world, &spec, Pose2::new(3.95, 2.0, 0.0), &cfg).unwrap_err();
    assert!(
        matches!(&e, BuildError::StartBlocked(why) if why.contains("overlaps the boundary wall from vertex 1 to vertex 2")),
        "{e}"
    );
    let e = PhysicsRobot::new(&world, &spec, Pose2::new(5.0, 2.0, 0.0), &cfg).unwrap_err();
    assert!(e.to_string().contains("outside the boundary"), "{e}");
    let bad = PhysicsConfig {
        physics_hz: 60,
        ..cfg
    };
    assert!(matches!(
        PhysicsRobot::new(&world, &spec, Pose2::new(2.0, 2.0, 0.0), &bad),
        Err(BuildError::Config {
            field: "physics_hz",
            ..
        })
    ));
}

/// A reactive pattern, so that the frames feed back into the commands.
fn run_frames(seed: u64, profile: NoiseProfile, seconds: f64) -> Vec<SensorFrame> {
    let spec = RobotSpec::paper();
    let world = room(3.0, 2.0);
    let mut robot = PhysicsRobot::new(
        &world,
        &spec,
        Pose2::new(1.0, 1.0, 0.4),
        &config(profile.params(), seed, seconds),
    )
    .unwrap();
    let mut frames = Vec::new();
    while let Ok(f) = robot.next_frame() {
        let blocked = !matches!(
            spec.reading(2, f.ranges[2]),
            Reading::OutOfRange | Reading::Valid(0.3..)
        ) || !matches!(
            spec.reading(1, f.ranges[1]),
            Reading::OutOfRange | Reading::Valid(0.25..)
        );
        let wheels = if blocked { [-0.5, 0.5] } else { [1.0, 0.9] };
        robot.apply(&MotorCommand { seq: f.seq, wheels }).unwrap();
        frames.push(f);
    }
    frames
}

#[test]
fn same_seed_same_frames_other_seed_other_frames() {
    for profile in [
        NoiseProfile::HardFloor,
        NoiseProfile::Carpet,
        NoiseProfile::default(),
    ] {
        let a = run_frames(11, profile, 20.0);
        let b = run_frames(11, profile, 20.0);
        let c = run_frames(12, profile, 20.0);
        assert_eq!(a.len(), 1001);
        assert_eq!(a, b, "{}: same seed differs", profile.name());
        assert_ne!(a, c, "{}: other seed identical", profile.name());
    }
    // The ideal profile has no randomness but the rangers' phases.
    let a = run_frames(1, NoiseProfile::Ideal, 5.0);
    assert_eq!(a, run_frames(1, NoiseProfile::Ideal, 5.0));
}

/// Odometry error (odometry path length − true path length) of a straight 2 m run.
fn straight_run_error(noise: NoiseParams, seed: u64, world: &World, spec: &RobotSpec) -> f64 {
    let start = Pose2::new(1.0, 5.0, 0.0);
    let mut robot = PhysicsRobot::new(world, spec, start, &config(noise, seed, 30.0)).unwrap();
    let mut odo = Odometry::new(spec.wheels);
    loop {
        let f = drive(&mut robot, [1.0, 1.0]);
        odo.update(f.encoders);
        if odo.path_length() >= 2.0 {
            break;
        }
    }
    for _ in 0..50 {
        let f = drive(&mut robot, [0.0, 0.0]);
        odo.update(f.encoders);
    }
    odo.path_length() - robot.truth().path_length
}

fn std_dev(xs: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

#[test]
fn slip_statistics_match_the_configured_sigma() {
    let spec = RobotSpec::paper();
    let world = room(10.0, 10.0);
    let runs = 200;
    // The paper's model: σ% of the distance.
    let paper = NoiseProfile::Paper { sigma_percent: 8.0 }.params();
    let errors: Vec<f64> = (0..runs)
        .map(|s| straight_run_error(paper, s, &world, &spec))
        .collect();
    let sd = std_dev(&errors) / 2.0 * 100.0;
    println!("paper σ% = 8: measured {sd:.2} % of distance over {runs} × 2 m");
    assert!(
        (sd - 8.0).abs() < 0.8,
        "paper profile: SD {sd} % of distance"
    );
    // Random slip: variance ∝ distance. Per wheel σ_w = 0.02 m^½; the midpoint's distance error
    // after D metres has SD σ_w · √(D / 2).
    let slip = NoiseParams {
        slip_sigma: 0.02,
        ..NoiseParams::ideal()
    };
    let errors: Vec<f64> = (0..runs)
        .map(|s| straight_run_error(slip, 1000 + s, &world, &spec))
        .collect();
    let sd = std_dev(&errors);
    let expect = 0.02 * (2.0f64 / 2.0).sqrt();
    println!("slip σ = 0.02 m^½: distance error SD {sd:.4} m over 2 m (expected {expect:.4})");
    assert!(
        (sd - expect).abs() < 0.1 * expect,
        "random slip: SD {sd} m, expected {expect}"
    );
}

#[test]
fn free_flight_matches_the_solver_everywhere() {
    // The same open-loop run, bumping into walls, with and without the free-flight fast path:
    // the trajectories agree to float rounding, the contacts are the same.
    let spec = RobotSpec::paper();
    let world = room(3.0, 2.0);
    let run = |free_flight: bool| {
        let cfg = PhysicsConfig {
            free_flight,
            ..config(NoiseProfile::HardFloor.params(), 9, 60.0)
        };
        let mut robot = PhysicsRobot::new(&world, &spec, Pose2::new(1.0, 1.0, 0.3), &cfg).unwrap();
        let mut poses = Vec::new();
        let mut encoders = Vec::new();
        while let Ok(f) = robot.next_frame() {
            let phase = f.seq % 400;
            let wheels = if phase < 300 { [1.0, 0.9] } else { [-0.6, 0.6] };
            robot.apply(&MotorCommand { seq: f.seq, wheels }).unwrap();
            poses.push(robot.truth().pose);
            encoders.push(f.encoders);
        }
        (poses, encoders, robot.truth())
    };
    let (pa, ea, ta) = run(true);
    let (pb, eb, tb) = run(false);
    assert_eq!(ea, eb);
    let worst = pa
        .iter()
        .zip(&pb)
        .map(|(a, b)| (a.x - b.x).hypot(a.y - b.y).max((a.theta - b.theta).abs()))
        .fold(0.0, f64::max);
    println!(
        "free flight: {} of {} steps without the solver; contacts {} vs {} ({:.2} s vs {:.2} s); worst deviation {worst:.2e}",
        ta.free_flight_steps,
        ta.free_flight_steps + ta.solver_steps,
        ta.contact_count,
        tb.contact_count,
        ta.contact_time_s,
        tb.contact_time_s
    );
    assert!(
        ta.contact_count >= 5,
        "the run should touch walls: {}",
        ta.contact_count
    );
    // Rapier keeps the pose in f32 (its rotation drifts ~1e-4 rad over a spin), free flight in
    // f64; contacts amplify such differences a little. Contact onsets may flicker differently;
    // the time spent touching must agree.
    assert!(ta.contact_count.abs_diff(tb.contact_count) <= 3);
    let (ca, cb) = (ta.contact_time_s, tb.contact_time_s);
    assert!((ca - cb).abs() <= 0.1 * cb, "contact time {ca} s vs {cb} s");
    assert_eq!(tb.free_flight_steps, 0);
    assert!(ta.free_flight_steps > ta.solver_steps);
    assert!(worst < 1e-3, "trajectories differ by {worst}");
}
