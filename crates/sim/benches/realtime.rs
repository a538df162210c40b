//! Real-time factor of the physics back end: one robot, all five rangers, 100 Hz physics, in the
//! largest bundled world, driving a simple reactive avoidance pattern for 600 simulated seconds.
//!
//! `cargo bench -p cornerbot-sim --bench realtime` prints simulated seconds / wall seconds
//! (target ≥ 2000×). Options after `--`: `--seconds N`, `--hz N`, `--profile NAME`.

use hal::{MotorCommand, Reading, Robot, RobotSpec};
use cornerbot_sim::physics::{default_start_pose, NoiseProfile, PhysicsConfig, PhysicsRobot};
use std::path::{Path, PathBuf};
use std::time::Instant;
use world::World;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled paper world with the most wall length.
fn largest_world() -> World {
    let dir = workspace().join("scenarios/paper");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenarios/paper")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
        .iter()
        .filter_map(|p| World::load(p).ok())
        .max_by(|a, b| {
            let len = |w: &World| w.walls().map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1])).sum::<f64>();
            len(a).total_cmp(&len(b))
        })
        .expect("at least one world")
}

/// Reactive avoidance: forward, turning away from whatever the front and diagonal rangers see
/// near; spin in place when the front is blocked.
fn control(spec: &RobotSpec, ranges: &[u16; 5], seq: u32) -> MotorCommand {
    let near = |i: usize, d: f64| match spec.reading(i, ranges[i]) {
        Reading::Valid(x) => x < d,
        Reading::TooCloseOrAmbiguous => true,
        Reading::OutOfRange => false,
    };
    let wheels = if near(2, 0.30) || (near(1, 0.25) && near(3, 0.25)) {
        [-0.6, 0.6]
    } else if near(1, 0.30) || near(0, 0.15) {
        [0.9, 0.4]
    } else if near(3, 0.30) || near(4, 0.15) {
        [0.4, 0.9]
    } else {
        [1.0, 0.95]
    };
    MotorCommand { seq, wheels }
}

fn main() {
    let mut seconds = 600.0;
    let mut hz = 100;
    let mut profile = NoiseProfile::HardFloor;
    let args: Vec<String> = std::env::args().collect();
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--seconds" => seconds = args[i + 1].parse().expect("--seconds N"),
            "--hz" => hz = args[i + 1].parse().expect("--hz N"),
            "--profile" => profile = NoiseProfile::from_name(&args[i + 1]).expect("profile name"),
            _ => {
                i += 1;
                continue;
            }
        }
        i += 2;
    }
    let world = largest_world();
    let spec = RobotSpec::paper();
    let start = default_start_pose(&world, &world.start, 0.25, 0.3).expect("start pose");
    let config = PhysicsConfig {
        physics_hz: hz,
        max_time_s: seconds,
        noise: profile.params(),
        seed: 7,
        ..PhysicsConfig::default()
    };
    let mut robot = PhysicsRobot::new(&world, &spec, start, &config).expect("robot");
    let t = Instant::now();
    let mut frames = 0u64;
    while let Ok(frame) = robot.next_frame() {
        frames += 1;
        let cmd = control(&spec, &frame.ranges, frame.seq);
        robot.apply(&cmd).expect("apply");
    }
    let wall = t.elapsed().as_secs_f64();
    let truth = robot.truth();
    println!(
        "world {} ({} walls), {} Hz physics, profile {}, {:.0} s simulated",
        world.name,
        world.walls().count(),
        hz,
        profile.name(),
        truth.time_s
    );
    println!(
        "frames {frames}, ranger measurements {}, path {:.1} m, contacts {} ({:.1} s touching)",
        truth.ranger_updates.iter().sum::<u64>(),
        truth.path_length,
        truth.contact_count,
        truth.contact_time_s
    );
    println!(
        "wall {:.3} s -> real-time factor {:.0}x (target 2000x)",
        wall,
        truth.time_s / wall
    );
}
