//! Per-frame cost of recording a run at 50 Hz, to compare with a run's step cost (target: logging
//! adds at most 10 % to a run's wall time).
//!
//! `minimal`: frame + command + odometry pose + transforms, the brief's per-frame set.
//! `full`: the above plus ground truth and five single-beam scans (a simulated run's set).
//! Both write a real file (BufWriter over `File`) and include chunk finishing, flushing every
//! second of log time, and `finish` (a new file every 5000 frames).
//!
//! `cargo bench -p cornerbot-runlog --bench record`

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use cornerbot_runlog::{Pose2, Recorder};
use criterion::{criterion_group, criterion_main, Criterion};
use hal::MotorCommand;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const FRAMES_PER_FILE: u64 = 5_000;

fn path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cornerbot-runlog-bench-{name}.mcap"))
}

fn run(iters: u64, full: bool, file: &PathBuf) -> Duration {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    // Inputs are made outside the timed section.
    let frames: Vec<_> = (0..FRAMES_PER_FILE.min(iters))
        .map(|i| synthetic::frame(i, &mut rng))
        .collect();
    let mut elapsed = Duration::ZERO;
    let mut done = 0;
    while done < iters {
        let n = (iters - done).min(FRAMES_PER_FILE);
        let start = Instant::now();
        let mut rec = Recorder::create(file, synthetic::config(1)).unwrap();
        for i in 0..n {
            let t = i * synthetic::FRAME_NS;
            let f = &frames[i as usize % frames.len()];
            let a = i as f64 * 0.01;
            let odom = Pose2::new(a.cos(), a.sin(), a);
            rec.record_frame(t, f).unwrap();
            rec.record_command(
                t,
                &MotorCommand {
                    seq: i as u32,
                    wheels: [0.3, 0.31],
                },
            )
            .unwrap();
            rec.record_odometry(t, &odom).unwrap();
            if full {
                let truth = Pose2::new(odom.x + 0.01, odom.y, odom.theta);
                rec.record_ground_truth(t, &truth).unwrap();
                rec.record_transforms(t, &odom, Some(&truth)).unwrap();
                rec.record_ranges(t, &[Some(0.3), Some(0.25), None, Some(0.7), Some(0.12)])
                    .unwrap();
            } else {
                rec.record_transforms(t, &odom, None).unwrap();
            }
        }
        black_box(rec.finish().unwrap());
        elapsed += start.elapsed();
        done += n;
    }
    elapsed
}

fn record(c: &mut Criterion) {
    let mut g = c.benchmark_group("record_frame_50hz");
    for (name, full) in [("minimal", false), ("full", true)] {
        let file = path(name);
        g.bench_function(name, |b| b.iter_custom(|iters| run(iters, full, &file)));
        let _ = std::fs::remove_file(&file);
    }
    g.finish();
}

criterion_group!(benches, record);
criterion_main!(benches);
