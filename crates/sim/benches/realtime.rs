//! Real-time factor of the physics back end: one robot, all five rangers, 100 Hz physics, in the
//! largest bundled world, driving a simple reactive avoidance pattern for 600 simulated seconds.
//!
//! `cargo bench -p cornerbot-sim --bench realtime` prints simulated seconds / wall seconds
//! (target ≥ 2000×) for two control patterns — `avoid` (reactive avoidance, the robot rarely
//! touches a wall) and `bump` (drives into walls on purpose: the solver's worst case) — each with
//! and without the free-flight fast path. It also prints the factor against the process' CPU
//! time (Linux `/proc/self/schedstat`), which is what wall time would be on an idle machine.
//! Options after `--`: `--seconds N` (default 600), `--hz N` (default 100), `--profile NAME`
//! (default `hard-floor`), e.g. `cargo bench -p cornerbot-sim --bench realtime -- --seconds 60`.

use cornerbot_sim::physics::{default_start_pose, NoiseProfile, PhysicsConfig, PhysicsRobot};
use hal::{MotorCommand, Reading, Robot, RobotSpec};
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
            let len = |w: &World| {
                w.walls()
                    .map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1]))
                    .sum::<f64>()
            };
            len(a).total_cmp(&len(b))
        })
        .expect("at least one world")
}

/// Drives into walls on purpose: 8 s forward, back off 1 s, turn 1 s.
fn bump(seq: u32) -> MotorCommand {
    let phase = seq % 500;
    let wheels = if phase < 400 {
        [1.0, 0.97]
    } else if phase < 450 {
        [-0.6, -0.6]
    } else {
        [-0.7, 0.7]
    };
    MotorCommand { seq, wheels }
}

/// CPU time of this thread so far, seconds (Linux), if available.
fn cpu_time() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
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

/// Prints `msg` with the options and exits with status 2 (a bench has no error type to return).
fn usage_error(msg: &str) -> ! {
    eprintln!(
        "realtime: {msg}\noptions after `--`: --seconds N (simulated seconds per run, > 0), \
         --hz N (physics steps per second, at least 100), --profile NAME (ideal, paper, paper:<σ%>, \
         hard-floor, carpet)"
    );
    std::process::exit(2)
}

/// `--seconds`, `--hz` and `--profile`. Other arguments (cargo's `--bench`, criterion options
/// given to a whole-workspace `cargo bench -- …`) are skipped, with a note for anything but
/// `--bench`, so that a misspelt option does not pass unnoticed.
fn parse_args() -> (f64, u32, NoiseProfile) {
    let (mut seconds, mut hz, mut profile) = (600.0, 100, NoiseProfile::HardFloor);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .unwrap_or_else(|| usage_error(&format!("{name} needs a value")))
        };
        match arg.as_str() {
            "--seconds" => {
                let v = value("--seconds");
                seconds = v
                    .parse()
                    .ok()
                    .filter(|s: &f64| s.is_finite() && *s > 0.0)
                    .unwrap_or_else(|| {
                        usage_error(&format!("--seconds {v}: not a positive number"))
                    });
            }
            "--hz" => {
                let v = value("--hz");
                hz = v.parse().ok().filter(|h| *h > 0).unwrap_or_else(|| {
                    usage_error(&format!("--hz {v}: not a positive whole number"))
                });
            }
            "--profile" => {
                let v = value("--profile");
                profile = NoiseProfile::from_name(&v)
                    .unwrap_or_else(|| usage_error(&format!("--profile {v}: unknown profile")));
            }
            "--bench" => {}
            other => eprintln!("realtime: ignoring argument {other:?}"),
        }
    }
    (seconds, hz, profile)
}

fn main() {
    let (seconds, hz, profile) = parse_args();
    let world = largest_world();
    let spec = RobotSpec::paper();
    let start = default_start_pose(&world, &world.start, 0.25, 0.3).expect("start pose");
    println!(
        "world {} ({} walls), {} Hz physics, profile {}, {:.0} s simulated per run",
        world.name,
        world.walls().count(),
        hz,
        profile.name(),
        seconds
    );
    for pattern in ["avoid", "bump"] {
        for free_flight in [true, false] {
            let config = PhysicsConfig {
                physics_hz: hz,
                max_time_s: seconds,
                noise: profile.params(),
                seed: 7,
                free_flight,
                ..PhysicsConfig::default()
            };
            let mut robot = PhysicsRobot::new(&world, &spec, start, &config)
                .unwrap_or_else(|e| usage_error(&format!("cannot set up the robot: {e}")));
            let (t, cpu0) = (Instant::now(), cpu_time());
            let mut frames = 0u64;
            while let Ok(frame) = robot.next_frame() {
                frames += 1;
                let cmd = match pattern {
                    "avoid" => control(&spec, &frame.ranges, frame.seq),
                    _ => bump(frame.seq),
                };
                robot.apply(&cmd).expect("apply");
            }
            let wall = t.elapsed().as_secs_f64();
            let cpu = cpu_time().zip(cpu0).map(|(b, a)| b - a);
            let truth = robot.truth();
            println!(
                "{pattern:>5}, free flight {:<5}: real-time factor {:>6.0}x wall ({:.3} s){}  \
                 [{frames} frames, {} ranger measurements, {:.0} m, {} contacts / {:.0} s touching, \
                 {} solver + {} free steps]",
                free_flight,
                truth.time_s / wall,
                wall,
                cpu.map_or(String::new(), |c| format!(", {:>6.0}x cpu", truth.time_s / c)),
                truth.ranger_updates.iter().sum::<u64>(),
                truth.path_length,
                truth.contact_count,
                truth.contact_time_s,
                truth.solver_steps,
                truth.free_flight_steps,
            );
        }
    }
    println!("target: 2000x real time (one robot, five rangers, >= 100 Hz physics, largest world)");
}
