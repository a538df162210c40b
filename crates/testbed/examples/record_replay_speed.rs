//! Speed of recording and replay, side by side in one process (release build):
//! `cargo run --release -p cornerbot-testbed --example record_replay_speed [SCENARIO…]`.
//!
//! For each scenario (default: the bundled L-room and corridor, run to closure or 5 laps), the
//! median over REPS (default 7) interleaved repetitions of: the physics run without a recorder,
//! the same run recorded to a file (creation, every message and `finish` included), `replay_log`
//! of that file (reading and checking what a replay reads included), `reevaluate` with
//! `beta=0.999`, and the *floor* of a replay: the behaviours and mapper alone on the frames
//! already decoded in memory (no reading, decoding or comparing; no odometry position, as in a
//! replay), which bounds any replay's speed-up from above. Targets: recording adds ≤ 10 % to the run's wall time; replay ≥ 20×
//! faster than the recording run. Below each row: the same two ratios taken within each
//! repetition (median and quartiles), which the machine's drifting speed disturbs less.
//! `REPS=n` (≥ 1) sets the repetitions; `VIEW_PERIOD=n` (≥ 1) records the Foxglove views every
//! n-th frame; `COMPRESSION=none|lz4|zstd` (default none) compresses the recorded log's chunks
//! (the scenario column then names it); `PROFILE=replay|floor|parts|stream|frames|decode|record|plain` repeats one part
//! `LOOPS` times (default 200), for a profiler. A bad value or scenario exits with status 2.

use std::path::{Path, PathBuf};
use std::time::Instant;

use cornerbot_testbed::physics_run::{run_physics, run_physics_observed, PhysicsRunParams};
use cornerbot_testbed::record::{RecordSetup, RunRecorder};
use cornerbot_testbed::replay::{reevaluate, replay_log, ReplayOptions, ReplaySetup};
use cornerbot_testbed::robot_run::{
    run_robot, ObserverError, RobotRunParams, RunObserver, StartVertex,
};
use cornerbot_testbed::runlog::{Compression, LogReader, ReplayRobot};
use cornerbot_testbed::scenario::Scenario;

/// Sees nothing and, like a replay, needs no odometry position.
struct NoPosition;

impl RunObserver for NoPosition {
    fn frame(
        &mut self,
        _: u64,
        _: &cornerbot_testbed::hal::SensorFrame,
        _: &cornerbot_testbed::behaviors::Step,
        _: &cornerbot_testbed::hal::Pose2,
        _: Option<&cornerbot_testbed::hal::Truth>,
    ) -> Result<(), ObserverError> {
        Ok(())
    }

    fn needs_position(&self) -> bool {
        false
    }
}

/// The floor of a replay: the behaviours and the mapper on the log's frames already decoded in
/// memory (no reading, no decoding, no comparison), as `replay_log` runs them. Seconds.
fn floor(log: &Path) -> f64 {
    floor_times(log, 1)[0]
}

/// The floor, `loops` times over the same decoded frames (for `PROFILE=floor`).
fn floor_times(log: &Path, loops: usize) -> Vec<f64> {
    let reader = LogReader::open(log).unwrap();
    let setup = ReplaySetup::from_log(&reader).unwrap();
    let frames: Vec<_> = reader.frames().map(|f| f.unwrap()).collect();
    let (start, mapper) = setup
        .mapper
        .map_or((StartVertex::FirstCorner, Default::default()), |s| {
            (s.value.start, s.value.params)
        });
    let params = RobotRunParams {
        behavior: setup.behavior,
        mapper,
        start,
        extra_corners: None,
        max_time_s: None,
        max_frames: None,
    };
    (0..loops)
        .map(|_| {
            let mut robot = ReplayRobot::new(frames.clone(), Vec::new());
            let t = Instant::now();
            let r = run_robot(&mut robot, &setup.robot, &params, &mut NoPosition).unwrap();
            let dt = t.elapsed().as_secs_f64();
            std::hint::black_box(r);
            dt
        })
        .collect()
}

/// `PROFILE=replay|floor|parts|stream|frames` (with `LOOPS`, default 200): record the first
/// scenario once, then repeat only that part (for `perf record`: `stream` reads and checks the
/// project chunks, `frames` decodes the frames too), or print where a replay's time goes
/// (`parts`).
fn profile(what: &str, log: &Path) {
    let loops = loops();
    let mut times = Vec::new();
    for _ in 0..loops {
        let t = Instant::now();
        match what {
            "replay" => {
                let r = replay_log(log, &ReplayOptions::default()).unwrap();
                assert!(r.matches(), "{r}");
            }
            "floor" => {
                times = floor_times(log, loops);
                break;
            }
            "decode" => {
                // Frame decoding alone, on payloads already in memory.
                let partial =
                    LogReader::open_channels(log, |topic| topic.starts_with("/cornerbot/"))
                        .unwrap();
                let texts: Vec<Vec<u8>> = partial
                    .log
                    .frames()
                    .map(|f| serde_json::to_vec(&f.unwrap().value).unwrap())
                    .collect();
                for _ in 0..loops {
                    let t = Instant::now();
                    let mut n = 0usize;
                    for text in &texts {
                        let f = cornerbot_testbed::runlog::sensor_frame_from_json(text).unwrap();
                        n += f.seq as usize & 1;
                    }
                    std::hint::black_box(n);
                    times.push(t.elapsed().as_secs_f64());
                }
                let ns = median(&mut times) * 1e9 / texts.len() as f64;
                println!("decode: {ns:.1} ns a frame ({} frames)", texts.len());
                times.clear();
                break;
            }
            "stream" | "frames" => {
                // The reading thread's work alone: read and check the project chunks (and
                // decode the frames).
                let mut s = cornerbot_testbed::runlog::ChunkStream::open(log, |topic| {
                    topic.starts_with("/cornerbot/")
                })
                .unwrap();
                let mut n = 0usize;
                for i in 0..s.chunk_count() {
                    s.chunk(i, |m| {
                        n += m.data.len();
                        if what == "frames" {
                            if let Some(f) =
                                cornerbot_testbed::runlog::sensor_frame_from_json(m.data)
                            {
                                n += f.seq as usize & 1;
                            }
                        }
                    })
                    .unwrap();
                }
                assert!(s.finish());
                std::hint::black_box(n);
            }
            _ => {
                // "parts" (main() has checked the mode).
                let mut parts = Vec::new();
                for mode in 0..3 {
                    let t = Instant::now();
                    let mut s = cornerbot_testbed::runlog::ChunkStream::open(log, |topic| {
                        topic.starts_with("/cornerbot/")
                    })
                    .unwrap();
                    let (mut nf, mut nc) = (0usize, 0usize);
                    for i in 0..s.chunk_count() {
                        s.chunk(i, |m| {
                            if mode >= 1 {
                                if let Some(f) =
                                    cornerbot_testbed::runlog::sensor_frame_from_json(m.data)
                                {
                                    nf += f.seq as usize & 1;
                                }
                            }
                            if mode >= 2 {
                                if let Some(c) =
                                    cornerbot_testbed::runlog::motor_command_from_json(m.data)
                                {
                                    nc += c.seq as usize & 1;
                                }
                            }
                        })
                        .unwrap();
                    }
                    std::hint::black_box((nf, nc));
                    parts.push((
                        ["stream", "+frames", "+commands"][mode],
                        t.elapsed().as_secs_f64(),
                    ));
                }
                let t = Instant::now();
                let partial =
                    LogReader::open_channels(log, |topic| topic.starts_with("/cornerbot/"))
                        .unwrap();
                parts.push(("open_channels", t.elapsed().as_secs_f64()));
                let reader = partial.log;
                let t = Instant::now();
                let setup = ReplaySetup::from_log(&reader).unwrap();
                parts.push(("setup", t.elapsed().as_secs_f64()));
                let t = Instant::now();
                let frames: Vec<_> = reader.frames().map(|f| f.unwrap()).collect();
                parts.push(("decode frames", t.elapsed().as_secs_f64()));
                let t = Instant::now();
                let commands = reader.command_payloads().unwrap();
                parts.push(("command payloads", t.elapsed().as_secs_f64()));
                let t = Instant::now();
                let n: Vec<_> = reader.commands().map(|c| c.unwrap()).collect();
                parts.push(("decode commands", t.elapsed().as_secs_f64()));
                std::hint::black_box((setup, frames, commands, n));
                for (name, dt) in parts {
                    print!("{name} {:.3} ms; ", dt * 1e3);
                }
                println!();
                continue;
            }
        }
        times.push(t.elapsed().as_secs_f64());
    }
    if !times.is_empty() {
        println!(
            "{what}: median {:.3} ms over {loops}",
            median(&mut times) * 1e3
        );
    }
}

/// `PROFILE=record|plain`: repeat the recorded run (or the run without a log) `LOOPS` times.
fn profile_run(what: &str, path: &Path, s: &Scenario, p: &PhysicsRunParams, out: &Path) {
    let compression = compression();
    let loops = loops();
    let mut times = Vec::new();
    for _ in 0..loops {
        let _ = std::fs::remove_file(out);
        let t = Instant::now();
        if what == "plain" {
            std::hint::black_box(run_physics(s, p).unwrap());
        } else {
            let mut setup =
                RecordSetup::for_scenario_file(path, s, p, vec!["bench".into()]).unwrap();
            setup.compression = compression;
            let mut rec = RunRecorder::create(out, setup).unwrap();
            run_physics_observed(s, p, &mut rec).unwrap();
            rec.finish().unwrap();
        }
        times.push(t.elapsed().as_secs_f64());
    }
    println!(
        "{what}: median {:.3} ms over {loops}",
        median(&mut times) * 1e3
    );
}

/// The modes of `PROFILE`.
const PROFILES: [&str; 8] = [
    "replay", "floor", "parts", "stream", "frames", "decode", "record", "plain",
];

/// Prints `msg` and exits with status 2: an example has no caller to return an error to.
fn usage_error(msg: &str) -> ! {
    eprintln!("record_replay_speed: {msg}");
    std::process::exit(2)
}

/// The whole number in environment variable `name`, at least `min`; `default` when unset.
fn env_number(name: &str, default: usize, min: usize) -> usize {
    match std::env::var(name) {
        Err(_) => default,
        Ok(s) => s
            .parse()
            .ok()
            .filter(|n| *n >= min)
            .unwrap_or_else(|| usage_error(&format!("{name}={s}: want a whole number ≥ {min}"))),
    }
}

/// `COMPRESSION` (default none): the recorded log's chunk compression.
fn compression() -> Compression {
    match std::env::var("COMPRESSION") {
        Err(_) => Compression::None,
        Ok(s) => s
            .parse()
            .unwrap_or_else(|e| usage_error(&format!("COMPRESSION={s}: {e}"))),
    }
}

/// `LOOPS` (default 200): how often a `PROFILE` mode repeats its part.
fn loops() -> usize {
    env_number("LOOPS", 200, 1)
}

/// Removes the measured log when `main` returns.
struct RemoveOnDrop(PathBuf);

impl Drop for RemoveOnDrop {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/physics");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names = if args.is_empty() {
        vec!["w2-l-room.ron".to_owned(), "corridor.ron".to_owned()]
    } else {
        args
    };
    let reps = env_number("REPS", 7, 1);
    let view_period = env_number(
        "VIEW_PERIOD",
        cornerbot_testbed::record::DEFAULT_VIEW_PERIOD as usize,
        1,
    );
    let view_period = u32::try_from(view_period)
        .unwrap_or_else(|_| usage_error(&format!("VIEW_PERIOD={view_period}: too large")));
    let compression = compression();
    let profile_mode = std::env::var("PROFILE").ok();
    if let Some(what) = &profile_mode {
        if !PROFILES.contains(&what.as_str()) {
            usage_error(&format!(
                "PROFILE={what}: unknown mode (known: {})",
                PROFILES.join(", ")
            ));
        }
    }
    // Per process (two measurements at once would share one file), and removed at the end.
    let out = std::env::temp_dir().join(format!(
        "cornerbot-record-replay-speed-{}.mcap",
        std::process::id()
    ));
    let _remove = RemoveOnDrop(out.clone());
    println!("| scenario | frames | sim s | run ms | recorded run ms | overhead % | log MB | replay ms | replay speed-up | reevaluate ms | floor ms | floor speed-up |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for name in names {
        let path: PathBuf = if Path::new(&name).is_file() {
            PathBuf::from(&name)
        } else {
            root.join(&name)
        };
        let s = Scenario::load(&path).unwrap_or_else(|e| usage_error(&e.to_string()));
        let p = PhysicsRunParams {
            max_laps: Some(5),
            ..PhysicsRunParams::default()
        };
        if let Some(what) = &profile_mode {
            if what == "record" || what == "plain" {
                profile_run(what, &path, &s, &p, &out);
                return;
            }
            let _ = std::fs::remove_file(&out);
            let mut setup =
                RecordSetup::for_scenario_file(&path, &s, &p, vec!["bench".into()]).unwrap();
            setup.compression = compression;
            let mut rec = RunRecorder::create(&out, setup).unwrap();
            run_physics_observed(&s, &p, &mut rec).unwrap();
            rec.finish().unwrap();
            profile(what, &out);
            return;
        }
        let (mut plain, mut recorded, mut replay, mut reeval, mut floors) =
            (vec![], vec![], vec![], vec![], vec![]);
        let mut result = None;
        for _ in 0..reps {
            let t = Instant::now();
            let a = run_physics(&s, &p).unwrap();
            plain.push(t.elapsed().as_secs_f64());

            // Not timed: dropping the last repetition's file (truncating a file of dirty pages
            // costs the kernel a few milliseconds, which a new log's path does not).
            let _ = std::fs::remove_file(&out);
            let t = Instant::now();
            let mut setup =
                RecordSetup::for_scenario_file(&path, &s, &p, vec!["bench".into()]).unwrap();
            setup.view_period = view_period;
            setup.compression = compression;
            let mut rec = RunRecorder::create(&out, setup).unwrap();
            let b = run_physics_observed(&s, &p, &mut rec).unwrap();
            rec.finish().unwrap();
            recorded.push(t.elapsed().as_secs_f64());
            assert_eq!(a, b);

            let t = Instant::now();
            let r = replay_log(&out, &ReplayOptions::default()).unwrap();
            replay.push(t.elapsed().as_secs_f64());
            assert!(r.matches(), "{r}");

            let t = Instant::now();
            let e = reevaluate(&out, &["beta=0.999".into()]).unwrap();
            reeval.push(t.elapsed().as_secs_f64());

            floors.push(floor(&out));
            result = Some((a, e));
        }
        let (a, e) = result.unwrap();
        // Paired figures: each repetition's ratio, then their median and quartiles. The
        // machine's speed drifts over seconds; a ratio within one repetition cancels that.
        let pair = |num: &[f64], den: &[f64]| {
            let mut r: Vec<f64> = num.iter().zip(den).map(|(n, d)| n / d).collect();
            r.sort_by(f64::total_cmp);
            let q = |f: f64| r[((r.len() - 1) as f64 * f).round() as usize];
            (q(0.25), q(0.5), q(0.75))
        };
        let overhead = pair(&recorded, &plain);
        let speedup = pair(&recorded, &replay);
        let (pl, rc, rp, re, fl) = (
            median(&mut plain),
            median(&mut recorded),
            median(&mut replay),
            median(&mut reeval),
            median(&mut floors),
        );
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
        println!(
            "| {} | {} | {:.0} | {:.1} | {:.1} | {:+.0} | {:.1} | {:.1} | {:.1}× | {:.2} | {:.2} | {:.1}× |",
            if compression == Compression::None {
                s.name.clone()
            } else {
                format!("{} ({compression})", s.name)
            },
            a.frames,
            a.time_s,
            pl * 1e3,
            rc * 1e3,
            100.0 * (rc - pl) / pl,
            size,
            rp * 1e3,
            rc / rp,
            re * 1e3,
            fl * 1e3,
            rc / fl
        );
        println!(
            "  paired over {reps} repetitions (median, quartiles): overhead {:+.1} % ({:+.1} … {:+.1} %), replay speed-up {:.1}× ({:.1} … {:.1}×)",
            100.0 * (overhead.1 - 1.0),
            100.0 * (overhead.0 - 1.0),
            100.0 * (overhead.2 - 1.0),
            speedup.1,
            speedup.0,
            speedup.2
        );
        eprintln!("  reevaluate beta=0.999: {e}");
    }
}
