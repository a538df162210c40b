//! The same inputs give a byte-identical file, in memory or on disk.

mod common;

use common::synthetic::{self, run_bytes};
use cornerbot_runlog::Recorder;

#[test]
fn same_inputs_give_identical_bytes() {
    let (a, _) = run_bytes(42, 400);
    let (b, _) = run_bytes(42, 400);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "two recordings of the same run differ");

    let path = common::temp_path("determinism.mcap");
    let mut rec = Recorder::create(&path, synthetic::config(42)).unwrap();
    synthetic::record(&mut rec, 42, 400, |_| {}).unwrap();
    rec.finish().unwrap();
    let c = std::fs::read(&path).unwrap();
    assert!(a == c, "file recording differs from the in-memory one");
}

#[test]
fn different_inputs_give_different_bytes() {
    let (a, _) = run_bytes(1, 100);
    let (b, _) = run_bytes(2, 100);
    assert_ne!(a, b);
}

#[test]
fn step_and_poses_write_what_the_single_calls_write() {
    use common::synthetic::FRAME_NS;
    use cornerbot_runlog::Pose2;
    use hal::MotorCommand;
    use rand::SeedableRng;

    let run = |combined: bool| {
        let mut rec =
            Recorder::new(std::io::Cursor::new(Vec::new()), synthetic::config(21)).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        for i in 0..300u64 {
            let t = i * FRAME_NS;
            let f = synthetic::frame(i, &mut rng);
            let c = MotorCommand {
                seq: i as u32,
                wheels: [synthetic::any_f32(&mut rng), 0.25],
            };
            let odom = Pose2::new(0.01 * i as f64, 0.5, 0.003 * i as f64);
            let truth = (i % 3 != 0).then(|| Pose2::new(odom.x + 0.01, odom.y, odom.theta));
            if combined {
                rec.record_step(t, &f, &c).unwrap();
                rec.record_poses(t, &odom, truth.as_ref()).unwrap();
            } else {
                rec.record_frame(t, &f).unwrap();
                rec.record_command(t, &c).unwrap();
                rec.record_transforms(t, &odom, truth.as_ref()).unwrap();
                rec.record_odometry(t, &odom).unwrap();
                if let Some(truth) = &truth {
                    rec.record_ground_truth(t, truth).unwrap();
                }
            }
        }
        rec.finish().unwrap().into_inner()
    };
    let (single, combined) = (run(false), run(true));
    assert!(
        single == combined,
        "record_step/record_poses wrote a different file"
    );
}
