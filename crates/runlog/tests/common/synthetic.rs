//! A synthetic run for tests, the sample-log example and the bench: a robot driving a circle at
//! 50 Hz with noisy raw frames, every channel the recorder has, all from one seeded generator.
//! Shared by `#[path]` so the example writes exactly what the tests check.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::io::Write;

use cornerbot_runlog::foxglove::LogLevel;
use cornerbot_runlog::scene::{HypothesisView, MapView, VertexView};
use cornerbot_runlog::{
    FileAttachment, Point2, Pose2, RecordError, Recorder, RecorderConfig, RunMetadata, Segment,
    SensorMount,
};
use hal::spec::RobotSpec;
use hal::{CornerEvent, CornerKind, MotorCommand, SensorFrame};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Frame period: 50 Hz.
pub const FRAME_NS: u64 = 20_000_000;
/// Frames per second.
pub const FRAMES_PER_S: u64 = 50;
/// A corner (and a mapper event, a map update and a log line) every this many frames.
pub const CORNER_EVERY: u64 = 100;

/// The five rangers of the paper's robot (Fig. 2), from `assets/robots/paper.ron`.
pub fn sensors() -> Vec<SensorMount> {
    SensorMount::all_from(&RobotSpec::paper())
}

/// Recorder configuration of the synthetic run.
pub fn config(seed: u64) -> RecorderConfig {
    let scenario = format!("(name: \"synthetic\", world: \"square_2m\", seed: {seed})\n");
    let robot = hal::spec::PAPER_RON.to_owned();
    RecorderConfig {
        metadata: RunMetadata {
            backend: "synthetic".into(),
            scenario_name: "synthetic".into(),
            scenario: scenario.clone(),
            robot_name: "paper".into(),
            robot: robot.clone(),
            seed,
            software_version: "cornerbot-runlog-test 0.0.0".into(),
            command_line: vec!["sample_log".into(), "--seed".into(), seed.to_string()],
            extra: BTreeMap::from([("purpose".to_owned(), "test".to_owned())]),
        },
        attachments: vec![
            FileAttachment::ron("scenarios/synthetic.ron", scenario),
            FileAttachment::ron("assets/robots/paper.ron", robot),
        ],
        sensors: sensors(),
        ..RecorderConfig::default()
    }
}

/// The walls of a 2 m square room.
pub fn walls() -> Vec<Segment> {
    let c = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
    (0..4)
        .map(|i| Segment {
            a: Point2::new(c[i].0, c[i].1),
            b: Point2::new(c[(i + 1) % 4].0, c[(i + 1) % 4].1),
        })
        .collect()
}

/// What was recorded, per topic, and the project messages themselves.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Written {
    pub counts: BTreeMap<String, u64>,
    pub frames: Vec<(u64, SensorFrame)>,
    pub commands: Vec<(u64, MotorCommand)>,
    pub corners: Vec<(u64, CornerEvent)>,
    pub mapper: Vec<(u64, serde_json::Value)>,
}

impl Written {
    fn count(&mut self, topic: &str, n: u64) {
        *self.counts.entry(topic.to_owned()).or_default() += n;
    }
}

/// A mapper event as the mapper might emit it.
#[derive(serde::Serialize)]
struct MapperEvent {
    vertex: usize,
    hypotheses: Vec<(u32, f64)>,
    note: &'static str,
}

/// Frame `i` of the run with generator `rng`.
pub fn frame(i: u64, rng: &mut ChaCha8Rng) -> SensorFrame {
    SensorFrame {
        seq: i as u32,
        board_time_us: 1_000 + i * 20_000 + rng.random_range(0..50),
        ranges: std::array::from_fn(|_| rng.random_range(0..=1023)),
        encoders: [
            (i as i32) * 13 + rng.random_range(-2..=2),
            (i as i32) * 12 + rng.random_range(-2..=2),
        ],
    }
}

/// A finite f32 with arbitrary bits (exercises round-tripping).
pub fn any_f32(rng: &mut ChaCha8Rng) -> f32 {
    loop {
        let v = f32::from_bits(rng.random());
        if v.is_finite() {
            return v;
        }
    }
}

/// Record `frames` frames of the synthetic run (and its other channels) into `rec`.
/// `pace` is called after every frame (the killed-writer test sleeps there).
pub fn record<W: Write + Send + 'static>(
    rec: &mut Recorder<W>,
    seed: u64,
    frames: u64,
    mut pace: impl FnMut(u64),
) -> Result<Written, RecordError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Written::default();
    rec.record_walls(0, &walls())?;
    out.count("/scene/walls", 1);
    let mut vertices: Vec<VertexView> = Vec::new();
    let spec = RobotSpec::paper();
    for i in 0..frames {
        let t = i * FRAME_NS;
        let f = frame(i, &mut rng);
        rec.record_frame(t, &f)?;
        out.frames.push((t, f));

        let wheels = if i % 7 == 0 {
            [any_f32(&mut rng), any_f32(&mut rng)]
        } else {
            [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)]
        };
        let c = MotorCommand {
            seq: i as u32,
            wheels,
        };
        rec.record_command(t, &c)?;
        out.commands.push((t, c));

        let a = i as f64 * 0.01;
        let odom = Pose2::new(1.0 + 0.5 * a.cos(), 1.0 + 0.5 * a.sin(), a + 1.5);
        let truth = Pose2::new(odom.x + 0.01 * a.sin(), odom.y, odom.theta + 0.001 * a);
        rec.record_odometry(t, &odom)?;
        rec.record_ground_truth(t, &truth)?;
        rec.record_transforms(t, &odom, Some(&truth))?;
        rec.record_readings(t, &spec.readings(&f)[..rec.sensors().len()])?;
        out.count("/odom", 1);
        out.count("/ground_truth", 1);
        out.count("/tf", 1);
        for s in rec.sensors() {
            out.count(&format!("/scan/{}", s.name), 1);
        }

        if i % CORNER_EVERY == CORNER_EVERY - 1 {
            let kind = if rng.random_bool(0.5) {
                CornerKind::Interior
            } else {
                CornerKind::Exterior
            };
            let e = CornerEvent {
                kind,
                path_length: f64::from_bits(rng.random::<u64>() >> 12 | 0x3ff0_0000_0000_0000),
                heading_change: rng.random_range(-3.2..3.2),
                time: t as f64 * 1e-9,
            };
            rec.record_corner(t, &e)?;
            out.corners.push((t, e));
            vertices.push(VertexView {
                position: Point2::new(odom.x, odom.y),
                kind,
            });
            let ev = MapperEvent {
                vertex: vertices.len(),
                hypotheses: vec![(1, rng.random()), (2, 0.1)],
                note: "synthetic \"quoted\" ✓",
            };
            rec.record_mapper(t, &ev)?;
            out.mapper.push((t, serde_json::to_value(&ev).unwrap()));
            let n = vertices.len();
            let map = MapView {
                frame_id: "odom".into(),
                vertices: vertices.clone(),
                edges: (1..n).map(|k| (k - 1, k)).collect(),
                hypotheses: (n >= 3)
                    .then(|| HypothesisView {
                        index: 1,
                        vertex: n - 1,
                        same_as: 0,
                        belief: 0.4,
                    })
                    .into_iter()
                    .collect(),
                accepted: (n >= 5).then_some(HypothesisView {
                    index: 1,
                    vertex: n - 1,
                    same_as: 0,
                    belief: 0.995,
                }),
            };
            rec.record_map(t, &map)?;
            rec.record_log(
                t,
                LogLevel::Info,
                "wall_follow",
                &format!("corner {n}: {kind:?}"),
            )?;
            out.count("/scene/map", 1);
            out.count("/log", 1);
        }
        pace(i);
    }
    out.count("/cornerbot/frames", out.frames.len() as u64);
    out.count("/cornerbot/commands", out.commands.len() as u64);
    out.count("/cornerbot/corners", out.corners.len() as u64);
    out.count("/cornerbot/mapper", out.mapper.len() as u64);
    Ok(out)
}

/// Record a whole synthetic run in memory and return the file's bytes.
pub fn run_bytes(seed: u64, frames: u64) -> (Vec<u8>, Written) {
    let mut rec = Recorder::new(std::io::Cursor::new(Vec::new()), config(seed)).unwrap();
    let written = record(&mut rec, seed, frames, |_| {}).unwrap();
    (rec.finish().unwrap().into_inner(), written)
}

/// The schema each topic must have (FORMAT.md).
pub fn schema_of(t: &str) -> &'static str {
    use cornerbot_runlog::topic;
    match t {
        topic::FRAMES => "cornerbot.SensorFrame",
        topic::COMMANDS => "cornerbot.MotorCommand",
        topic::CORNERS => "cornerbot.CornerEvent",
        topic::MAPPER => "cornerbot.MapperEvent",
        topic::TF => "foxglove.FrameTransforms",
        topic::ODOM | topic::GROUND_TRUTH => "foxglove.PoseInFrame",
        topic::SCENE_WALLS | topic::SCENE_MAP => "foxglove.SceneUpdate",
        topic::LOG => "foxglove.Log",
        t if t.starts_with(topic::SCAN_PREFIX) => "foxglove.LaserScan",
        _ => "",
    }
}

/// What a log written by [`record`] must contain, as the JSON `tools/mcap-check/check.py
/// --expect` takes.
pub fn expectation(written: &Written, seed: u64) -> serde_json::Value {
    use cornerbot_runlog::metadata::{keys, EXTRA_RECORD, RUN_RECORD};
    use serde_json::json;
    let channels: BTreeMap<&str, serde_json::Value> = written
        .counts
        .iter()
        .map(|(t, &n)| {
            let spec = json!({
                "schema": schema_of(t),
                "schema_encoding": "jsonschema",
                "message_encoding": "json",
                "count": n,
            });
            (t.as_str(), spec)
        })
        .collect();
    let config = config(seed);
    json!({
        "channels": channels,
        "exact_channels": true,
        "metadata": {
            RUN_RECORD: keys::ALL,
            EXTRA_RECORD: config.metadata.extra.keys().collect::<Vec<_>>(),
        },
        "attachments": config.attachments.iter().map(|a| &a.name).collect::<Vec<_>>(),
    })
}
