//! Every project channel reads back exactly as recorded; every message matches its schema;
//! the mcap crate's own reader agrees with ours.

mod common;

use common::schema_check;
use common::synthetic::{self, run_bytes, FRAMES_PER_S};
use cornerbot_runlog::foxglove::LogLevel;
use cornerbot_runlog::{schema, topic, LogReader, RecordError, Recorder, RecorderConfig};
use hal::{CornerEvent, CornerKind, MotorCommand};
use proptest::prelude::*;

fn cursor_recorder(config: RecorderConfig) -> Recorder<std::io::Cursor<Vec<u8>>> {
    Recorder::new(std::io::Cursor::new(Vec::new()), config).unwrap()
}

fn bits(c: &MotorCommand) -> (u32, [u32; 2]) {
    (c.seq, c.wheels.map(f32::to_bits))
}

fn corner_bits(e: &CornerEvent) -> (CornerKind, [u64; 3]) {
    (
        e.kind,
        [e.path_length, e.heading_change, e.time].map(f64::to_bits),
    )
}

#[test]
fn project_channels_round_trip_bit_exact() {
    let (bytes, w) = run_bytes(7, 1_000);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();

    let frames: Vec<_> = log.frames().map(|r| r.unwrap()).collect();
    assert_eq!(frames.len(), w.frames.len());
    for (got, (t, want)) in frames.iter().zip(&w.frames) {
        assert_eq!(got.log_time_ns, *t);
        assert_eq!(got.value, *want);
    }

    let commands: Vec<_> = log.commands().map(|r| r.unwrap()).collect();
    assert_eq!(commands.len(), w.commands.len());
    for (got, (t, want)) in commands.iter().zip(&w.commands) {
        assert_eq!(got.log_time_ns, *t);
        assert_eq!(bits(&got.value), bits(want));
    }

    let corners: Vec<_> = log.corners().map(|r| r.unwrap()).collect();
    assert_eq!(corners.len(), w.corners.len());
    assert!(!corners.is_empty());
    for (got, (t, want)) in corners.iter().zip(&w.corners) {
        assert_eq!(got.log_time_ns, *t);
        assert_eq!(corner_bits(&got.value), corner_bits(want));
    }

    let mapper: Vec<_> = log.mapper_events().map(|r| r.unwrap()).collect();
    assert_eq!(
        mapper
            .iter()
            .map(|m| (m.log_time_ns, m.value.clone()))
            .collect::<Vec<_>>(),
        w.mapper
    );
}

#[test]
fn channels_are_registered_in_fixed_order_with_counts_and_rates() {
    let (bytes, w) = run_bytes(3, 600);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let channels = log.channels();
    let mut expected: Vec<(String, &str)> = vec![
        (topic::FRAMES.into(), "cornerbot.SensorFrame"),
        (topic::COMMANDS.into(), "cornerbot.MotorCommand"),
        (topic::CORNERS.into(), "cornerbot.CornerEvent"),
        (topic::MAPPER.into(), "cornerbot.MapperEvent"),
        (topic::TF.into(), "foxglove.FrameTransforms"),
        (topic::ODOM.into(), "foxglove.PoseInFrame"),
        (topic::GROUND_TRUTH.into(), "foxglove.PoseInFrame"),
        (topic::SCENE_WALLS.into(), "foxglove.SceneUpdate"),
        (topic::SCENE_MAP.into(), "foxglove.SceneUpdate"),
        (topic::LOG.into(), "foxglove.Log"),
    ];
    for s in synthetic::sensors() {
        expected.push((topic::scan(&s.name), "foxglove.LaserScan"));
    }
    let got: Vec<(String, &str)> = channels
        .iter()
        .map(|c| (c.topic.clone(), c.schema_name.as_str()))
        .collect();
    assert_eq!(got, expected);
    for (i, c) in channels.iter().enumerate() {
        assert_eq!(c.id as usize, i + 1, "ids follow registration order");
        assert_eq!(c.schema_encoding, "jsonschema");
        assert_eq!(c.message_encoding, "json");
        assert_eq!(
            Some(&c.message_count),
            w.counts.get(&c.topic),
            "{}",
            c.topic
        );
    }
    let frames = log.channel(topic::FRAMES).unwrap();
    let rate = frames.rate_hz.unwrap();
    assert!((rate - FRAMES_PER_S as f64).abs() < 1e-9, "{rate}");
    assert_eq!(log.duration_ns(), 599 * synthetic::FRAME_NS);
}

#[test]
fn metadata_and_attachments_round_trip() {
    let (bytes, _) = run_bytes(11, 10);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let config = synthetic::config(11);
    assert_eq!(log.run_metadata().unwrap(), config.metadata);
    assert_eq!(log.attachments(), config.attachments);
    let names: Vec<_> = log.metadata().iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["cornerbot.run", "cornerbot.extra"]);
    assert_eq!(
        log.library(),
        concat!("cornerbot-runlog ", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn every_message_matches_its_channel_schema() {
    let (bytes, _) = run_bytes(5, 700);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let schemas: std::collections::BTreeMap<u16, serde_json::Value> = log
        .channels()
        .iter()
        .map(|c| {
            let s = schema::ALL
                .iter()
                .find(|s| s.name == c.schema_name)
                .unwrap();
            (c.id, serde_json::from_str(&s.json).unwrap())
        })
        .collect();
    let mut n = 0;
    for m in log.messages() {
        let v: serde_json::Value = serde_json::from_slice(m.data).unwrap();
        schema_check::check(&schemas[&m.channel_id], &v)
            .unwrap_or_else(|e| panic!("{} at byte {}: {e}", m.topic, m.offset));
        n += 1;
    }
    assert_eq!(n, log.message_count());
}

#[test]
fn embedded_schemas_are_titled_by_their_names() {
    for s in schema::ALL {
        let v: serde_json::Value = serde_json::from_str(&s.json).unwrap();
        assert_eq!(v["title"], *s.name);
        assert_eq!(v["type"], "object");
    }
}

#[test]
fn schema_checker_rejects_what_it_should() {
    let s: serde_json::Value = serde_json::from_str(&schema::SENSOR_FRAME.json).unwrap();
    let good = serde_json::json!({"seq": 1, "board_time_us": 2, "ranges": [0,1,2,3,1023], "encoders": [-1, 1]});
    assert!(schema_check::check(&s, &good).is_ok());
    for bad in [
        serde_json::json!({"seq": 1, "board_time_us": 2, "ranges": [0,1,2,3], "encoders": [-1, 1]}),
        serde_json::json!({"seq": 1, "board_time_us": 2, "ranges": [0,1,2,3,1024], "encoders": [-1, 1]}),
        serde_json::json!({"seq": 1.5, "board_time_us": 2, "ranges": [0,1,2,3,4], "encoders": [-1, 1]}),
        serde_json::json!({"seq": 1, "board_time_us": 2, "ranges": [0,1,2,3,4], "encoders": [-1, 1], "x": 0}),
    ] {
        assert!(schema_check::check(&s, &bad).is_err(), "{bad}");
    }
}

#[test]
fn mcap_crate_reads_the_same_messages_and_summary() {
    let (bytes, _) = run_bytes(9, 300);
    let ours = LogReader::from_bytes("mem.mcap", bytes.clone()).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary present");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, ours.message_count());
    assert_eq!(stats.chunk_count, ours.chunk_count());
    assert_eq!(summary.chunk_indexes.len() as u32, ours.chunk_count());
    let mut theirs: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .collect();
    // The stream is in file order (project chunks and view chunks alternate); ours is by log
    // time, file order among equal times.
    theirs.sort_by_key(|m| m.log_time);
    let mine: Vec<_> = ours.messages().collect();
    assert_eq!(theirs.len(), mine.len());
    for (t, m) in theirs.iter().zip(&mine) {
        assert_eq!(t.channel.topic, m.topic);
        assert_eq!(t.log_time, m.log_time_ns);
        assert_eq!(&t.data[..], m.data);
    }
}

#[test]
fn non_finite_values_are_rejected() {
    let mut rec = cursor_recorder(synthetic::config(1));
    let err = rec
        .record_command(
            0,
            &MotorCommand {
                seq: 0,
                wheels: [f32::NAN, 0.0],
            },
        )
        .unwrap_err();
    assert!(matches!(err, RecordError::BadValue { .. }), "{err}");
    let e = CornerEvent {
        kind: CornerKind::Interior,
        path_length: f64::INFINITY,
        heading_change: 0.0,
        time: 0.0,
    };
    assert!(rec.record_corner(0, &e).is_err());
    assert!(rec
        .record_odometry(0, &cornerbot_runlog::Pose2::new(f64::NAN, 0.0, 0.0))
        .is_err());
    assert!(rec.record_mapper(0, &[1, 2, 3]).is_err(), "not an object");
    assert!(
        rec.record_ranges(0, &[None; 6]).is_err(),
        "more ranges than sensors"
    );
}

#[test]
fn record_json_registers_once_and_checks_the_schema() {
    let schema_json = r#"{"title":"test.Thing","type":"object"}"#;
    let mut rec = cursor_recorder(RecorderConfig::default());
    #[derive(serde::Serialize)]
    struct Thing {
        a: f64,
    }
    rec.record_json(
        "/test/thing",
        "test.Thing",
        schema_json,
        5,
        &Thing { a: 0.1 },
    )
    .unwrap();
    rec.record_json(
        "/test/thing",
        "test.Thing",
        schema_json,
        6,
        &Thing { a: 1e300 },
    )
    .unwrap();
    let err = rec
        .record_json(
            "/test/thing",
            "test.Other",
            schema_json,
            7,
            &Thing { a: 0.0 },
        )
        .unwrap_err();
    assert!(matches!(err, RecordError::SchemaMismatch { .. }), "{err}");
    rec.record_log(8, LogLevel::Warning, "test", "hello")
        .unwrap();
    let bytes = rec.finish().unwrap().into_inner();
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let c = log.channel("/test/thing").unwrap();
    assert_eq!((c.schema_name.as_str(), c.message_count), ("test.Thing", 2));
    let back: Vec<f64> = log
        .json::<serde_json::Value>("/test/thing", Some("test.Thing"))
        .map(|r| r.unwrap().value["a"].as_f64().unwrap())
        .collect();
    assert_eq!(back, [0.1, 1e300]);
    // Asking for the wrong schema yields one error.
    let wrong: Vec<_> = log
        .json::<serde_json::Value>("/test/thing", Some("nope"))
        .collect();
    assert_eq!(wrong.len(), 1);
    assert!(wrong[0].is_err());
}

#[test]
fn bad_configurations_are_rejected() {
    let mut c = RecorderConfig::default();
    c.chunk_policy.flush_period_ns = 0;
    assert!(Recorder::new(std::io::Cursor::new(Vec::new()), c).is_err());
    let mut c = synthetic::config(0);
    c.sensors[1].name = "bad name/".into();
    assert!(Recorder::new(std::io::Cursor::new(Vec::new()), c).is_err());
    let mut c = synthetic::config(0);
    c.sensors[1].name = c.sensors[0].name.clone();
    assert!(Recorder::new(std::io::Cursor::new(Vec::new()), c).is_err());
}

fn finite_f32() -> impl Strategy<Value = f32> {
    any::<u32>()
        .prop_map(f32::from_bits)
        .prop_filter("finite", |v| v.is_finite())
}

fn finite_f64() -> impl Strategy<Value = f64> {
    any::<u64>()
        .prop_map(f64::from_bits)
        .prop_filter("finite", |v| v.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    // Invariant: any finite f32 wheel value and f64 corner field reads back with the same bits.
    #[test]
    fn floats_round_trip_exactly(
        wheels in prop::collection::vec((finite_f32(), finite_f32()), 1..40),
        corners in prop::collection::vec((finite_f64(), finite_f64(), finite_f64()), 1..40),
    ) {
        let mut rec = cursor_recorder(RecorderConfig::default());
        for (i, &(l, r)) in wheels.iter().enumerate() {
            rec.record_command(i as u64, &MotorCommand { seq: i as u32, wheels: [l, r] }).unwrap();
        }
        for (i, &(p, h, t)) in corners.iter().enumerate() {
            let e = CornerEvent { kind: CornerKind::Exterior, path_length: p, heading_change: h, time: t };
            rec.record_corner(i as u64, &e).unwrap();
        }
        let log = LogReader::from_bytes("mem.mcap", rec.finish().unwrap().into_inner()).unwrap();
        let got: Vec<[u32; 2]> = log.commands().map(|c| c.unwrap().value.wheels.map(f32::to_bits)).collect();
        let want: Vec<[u32; 2]> = wheels.iter().map(|&(l, r)| [l.to_bits(), r.to_bits()]).collect();
        prop_assert_eq!(got, want);
        let got: Vec<[u64; 3]> = log.corners().map(|c| {
            let e = c.unwrap().value;
            [e.path_length, e.heading_change, e.time].map(f64::to_bits)
        }).collect();
        let want: Vec<[u64; 3]> = corners.iter().map(|&(p, h, t)| [p, h, t].map(f64::to_bits)).collect();
        prop_assert_eq!(got, want);
    }
}

#[test]
fn transforms_compose_to_ground_truth_and_carry_mounts_each_second() {
    use cornerbot_runlog::foxglove::{FrameTransforms, PoseInFrame};
    let (bytes, _) = run_bytes(13, 3 * FRAMES_PER_S + 10);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let truth: Vec<PoseInFrame> = log
        .json::<PoseInFrame>(topic::GROUND_TRUTH, Some("foxglove.PoseInFrame"))
        .map(|r| r.unwrap().value)
        .collect();
    let tfs: Vec<_> = log
        .json::<FrameTransforms>(topic::TF, Some("foxglove.FrameTransforms"))
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(tfs.len(), truth.len());
    let yaw = |q: &cornerbot_runlog::foxglove::Quaternion| 2.0 * q.z.atan2(q.w);
    let mut with_mounts = Vec::new();
    for (k, (tf, truth)) in tfs.iter().zip(&truth).enumerate() {
        let t = &tf.value.transforms;
        assert_eq!(
            (t[0].parent_frame_id.as_str(), t[0].child_frame_id.as_str()),
            ("world", "odom")
        );
        assert_eq!(
            (t[1].parent_frame_id.as_str(), t[1].child_frame_id.as_str()),
            ("odom", "base_link")
        );
        let p = |i: usize| {
            cornerbot_runlog::Pose2::new(
                t[i].translation.x,
                t[i].translation.y,
                yaw(&t[i].rotation),
            )
        };
        // world→odom ∘ odom→base_link is the true pose.
        let world_base = p(0).compose(&p(1));
        let want = &truth.pose;
        assert!((world_base.x - want.position.x).abs() < 1e-9, "frame {k}");
        assert!((world_base.y - want.position.y).abs() < 1e-9, "frame {k}");
        let dyaw = (world_base.theta - yaw(&want.orientation)).rem_euclid(std::f64::consts::TAU);
        assert!(
            dyaw < 1e-9 || std::f64::consts::TAU - dyaw < 1e-9,
            "frame {k}"
        );
        match t.len() {
            2 => {}
            7 => {
                with_mounts.push(tf.log_time_ns);
                for (m, s) in t[2..].iter().zip(synthetic::sensors()) {
                    assert_eq!(
                        (m.parent_frame_id.as_str(), m.child_frame_id.as_str()),
                        ("base_link", s.name.as_str())
                    );
                    assert_eq!(m.translation.x, s.pose.x);
                    assert_eq!(m.translation.y, s.pose.y);
                }
            }
            n => panic!("frame {k}: {n} transforms"),
        }
    }
    // The first transforms of each second carry the sensor mounts.
    assert_eq!(
        with_mounts,
        [0, 1_000_000_000, 2_000_000_000, 3_000_000_000]
    );
}

/// What Foxglove's JSON Schema parser accepts when it derives datatypes from a channel's
/// schema: every object has a `properties` map; each property is an integer enum (`oneOf` of
/// numeric `const`s) or has `type` boolean, string, number, integer, object or array; array
/// items are one of those scalar types or an object (no nested arrays). A schema outside this
/// makes Foxglove drop the channel.
fn foxglove_parsable(s: &serde_json::Value, at: &str) -> Result<(), String> {
    if s["type"] != "object" {
        return Err(format!("{at}: not an object schema"));
    }
    let props = s["properties"]
        .as_object()
        .ok_or(format!("{at}: object without a `properties` map"))?;
    for (name, p) in props {
        let at = format!("{at}.{name}");
        if let Some(alts) = p["oneOf"].as_array() {
            if !alts.iter().all(|a| a["const"].is_number()) {
                return Err(format!("{at}: oneOf alternatives must be numeric consts"));
            }
            continue;
        }
        match p["type"].as_str() {
            Some("boolean" | "string" | "number" | "integer") => {}
            Some("object") => foxglove_parsable(p, &at)?,
            Some("array") => match p["items"]["type"].as_str() {
                Some("boolean" | "string" | "number" | "integer") => {}
                Some("object") => foxglove_parsable(&p["items"], &at)?,
                other => return Err(format!("{at}: array items of type {other:?}")),
            },
            other => return Err(format!("{at}: type {other:?}")),
        }
    }
    Ok(())
}

#[test]
fn schemas_fit_foxglove_json_schema_parser() {
    for s in schema::ALL {
        let v: serde_json::Value = serde_json::from_str(&s.json).unwrap();
        foxglove_parsable(&v, &s.name).unwrap();
    }
    let bad: serde_json::Value =
        serde_json::json!({"type": "object", "properties": {"k": {"enum": ["a"]}}});
    assert!(foxglove_parsable(&bad, "bad").is_err());
}

#[test]
fn chunk_and_message_indexes_point_at_every_message() {
    // What indexed readers (Foxglove, the mcap crate's `Summary`) rely on: each chunk index
    // finds its chunk, each message index entry its message.
    let (bytes, _) = run_bytes(12, 260);
    let ours = LogReader::from_bytes("mem.mcap", bytes.clone()).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    let mut seen = Vec::new();
    for index in &summary.chunk_indexes {
        let streamed: Vec<_> = summary
            .stream_chunk(&bytes, index)
            .unwrap()
            .map(|m| m.unwrap())
            .collect();
        assert!(streamed
            .iter()
            .all(|m| (index.message_start_time..=index.message_end_time).contains(&m.log_time)));
        if index.message_index_offsets.is_empty() {
            assert!(streamed.is_empty(), "messages without an index");
            continue;
        }
        let mut in_chunk = 0;
        for (channel, entries) in summary.read_message_indexes(&bytes, index).unwrap() {
            for e in entries {
                let m = summary.seek_message(&bytes, index, &e).unwrap();
                assert_eq!((m.channel.id, m.log_time), (channel.id, e.log_time));
                seen.push((m.log_time, m.channel.id, m.sequence));
                in_chunk += 1;
            }
        }
        assert_eq!(in_chunk, streamed.len());
    }
    seen.sort();
    let mut want: Vec<_> = ours
        .messages()
        .map(|m| (m.log_time_ns, m.channel_id, m.sequence))
        .collect();
    want.sort();
    assert_eq!(seen, want);
}
