//! The `foxglove.*` channels as Foxglove reads them: field names and enum numbers of Foxglove's
//! official schemas (written out here, so the test needs neither network nor their files),
//! scans Foxglove can draw, and frame ids that the `/tf` tree resolves.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::synthetic::{self, run_bytes};
use cornerbot_runlog::foxglove::{LineType, LogLevel, SceneEntityDeletionType};
use cornerbot_runlog::{schema, topic, LogReader, Recorder};
use serde_json::Value;

/// Property names of each object of Foxglove's official JSON schemas (foxglove/schemas,
/// `schemas/jsonschema/*.json`), by the object's `title`.
fn official_fields() -> BTreeMap<&'static str, &'static [&'static str]> {
    const XYZ: &[&str] = &["x", "y", "z"];
    BTreeMap::from([
        ("time", &["sec", "nsec"][..]),
        ("duration", &["sec", "nsec"][..]),
        ("foxglove.Vector3", XYZ),
        ("foxglove.Point3", XYZ),
        ("foxglove.Quaternion", &["x", "y", "z", "w"][..]),
        ("foxglove.Pose", &["position", "orientation"][..]),
        ("foxglove.Color", &["r", "g", "b", "a"][..]),
        ("foxglove.FrameTransforms", &["transforms"][..]),
        (
            "foxglove.FrameTransform",
            &[
                "timestamp",
                "parent_frame_id",
                "child_frame_id",
                "translation",
                "rotation",
            ][..],
        ),
        (
            "foxglove.PoseInFrame",
            &["timestamp", "frame_id", "pose"][..],
        ),
        (
            "foxglove.LaserScan",
            &[
                "timestamp",
                "frame_id",
                "pose",
                "start_angle",
                "end_angle",
                "ranges",
                "intensities",
            ][..],
        ),
        (
            "foxglove.Log",
            &["timestamp", "level", "message", "name", "file", "line"][..],
        ),
        ("foxglove.SceneUpdate", &["deletions", "entities"][..]),
        (
            "foxglove.SceneEntityDeletion",
            &["timestamp", "type", "id"][..],
        ),
        (
            "foxglove.SceneEntity",
            &[
                "timestamp",
                "frame_id",
                "id",
                "lifetime",
                "frame_locked",
                "metadata",
                "arrows",
                "cubes",
                "spheres",
                "cylinders",
                "lines",
                "triangles",
                "texts",
                "models",
            ][..],
        ),
        ("foxglove.KeyValuePair", &["key", "value"][..]),
        (
            "foxglove.ArrowPrimitive",
            &[
                "pose",
                "shaft_length",
                "shaft_diameter",
                "head_length",
                "head_diameter",
                "color",
            ][..],
        ),
        ("foxglove.CubePrimitive", &["pose", "size", "color"][..]),
        ("foxglove.SpherePrimitive", &["pose", "size", "color"][..]),
        (
            "foxglove.CylinderPrimitive",
            &["pose", "size", "bottom_scale", "top_scale", "color"][..],
        ),
        (
            "foxglove.LinePrimitive",
            &[
                "type",
                "pose",
                "thickness",
                "scale_invariant",
                "points",
                "color",
                "colors",
                "indices",
            ][..],
        ),
        (
            "foxglove.TriangleListPrimitive",
            &["pose", "points", "color", "colors", "indices"][..],
        ),
        (
            "foxglove.TextPrimitive",
            &[
                "pose",
                "billboard",
                "font_size",
                "scale_invariant",
                "color",
                "text",
            ][..],
        ),
        (
            "foxglove.ModelPrimitive",
            &[
                "pose",
                "scale",
                "color",
                "override_color",
                "url",
                "media_type",
                "data",
            ][..],
        ),
    ])
}

/// Foxglove's enums: (title, [(value title, number)]).
const OFFICIAL_ENUMS: &[(&str, &[(&str, u64)])] = &[
    (
        "foxglove.LogLevel",
        &[
            ("UNKNOWN", 0),
            ("DEBUG", 1),
            ("INFO", 2),
            ("WARNING", 3),
            ("ERROR", 4),
            ("FATAL", 5),
        ],
    ),
    (
        "foxglove.LineType",
        &[("LINE_STRIP", 0), ("LINE_LOOP", 1), ("LINE_LIST", 2)],
    ),
    (
        "foxglove.SceneEntityDeletionType",
        &[("MATCHING_ID", 0), ("ALL", 1)],
    ),
];

/// Every titled object and enum of `s`, checked against Foxglove's; `seen` collects the titles.
fn check_against_official(s: &Value, at: &str, seen: &mut BTreeSet<String>) {
    let fields = official_fields();
    let title = s.get("title").and_then(Value::as_str).unwrap_or("");
    if let Some(alts) = s.get("oneOf").and_then(Value::as_array) {
        let ours: Vec<(&str, u64)> = alts
            .iter()
            .map(|a| (a["title"].as_str().unwrap(), a["const"].as_u64().unwrap()))
            .collect();
        let (_, official) = OFFICIAL_ENUMS
            .iter()
            .find(|(t, _)| *t == title)
            .unwrap_or_else(|| panic!("{at}: enum {title:?} is not one of Foxglove's"));
        assert_eq!(ours, *official, "{at}: {title}");
        seen.insert(title.to_owned());
    }
    if let Some(props) = s.get("properties").and_then(Value::as_object) {
        let official = fields
            .get(title)
            .unwrap_or_else(|| panic!("{at}: object {title:?} is not one of Foxglove's"));
        for name in props.keys() {
            assert!(
                official.contains(&name.as_str()),
                "{at}: {title} has no field {name:?} in Foxglove's schema"
            );
        }
        if title == "time" || title == "duration" {
            assert_eq!(props["nsec"]["type"], "integer", "{at}");
            assert_eq!(props["nsec"]["maximum"], 999_999_999, "{at}");
            assert_eq!(props["sec"]["type"], "integer", "{at}");
        }
        seen.insert(title.to_owned());
        for (name, p) in props {
            check_against_official(p, &format!("{at}.{name}"), seen);
        }
    }
    if let Some(items) = s.get("items") {
        check_against_official(items, &format!("{at}[]"), seen);
    }
}

#[test]
fn embedded_schemas_use_foxglove_field_names_and_enum_numbers() {
    let mut seen = BTreeSet::new();
    let foxglove: Vec<_> = schema::ALL
        .iter()
        .filter(|s| s.name.starts_with("foxglove."))
        .collect();
    assert_eq!(foxglove.len(), 5);
    for s in foxglove {
        let doc: Value = serde_json::from_str(&s.json).unwrap();
        assert_eq!(doc["title"], *s.name, "schema title is its name");
        check_against_official(&doc, &s.name, &mut seen);
    }
    for (title, _) in OFFICIAL_ENUMS {
        assert!(seen.contains(*title), "{title} not described");
    }
}

#[test]
fn enums_serialise_as_foxglove_numbers() {
    let levels = [
        LogLevel::Unknown,
        LogLevel::Debug,
        LogLevel::Info,
        LogLevel::Warning,
        LogLevel::Error,
        LogLevel::Fatal,
    ];
    let lines = [LineType::LineStrip, LineType::LineLoop, LineType::LineList];
    let deletions = [
        SceneEntityDeletionType::MatchingId,
        SceneEntityDeletionType::All,
    ];
    let numbers = |v: Vec<String>| v.join(",");
    assert_eq!(
        numbers(
            levels
                .iter()
                .map(|l| serde_json::to_string(l).unwrap())
                .collect()
        ),
        "0,1,2,3,4,5"
    );
    assert_eq!(
        numbers(
            lines
                .iter()
                .map(|l| serde_json::to_string(l).unwrap())
                .collect()
        ),
        "0,1,2"
    );
    assert_eq!(
        numbers(
            deletions
                .iter()
                .map(|d| serde_json::to_string(d).unwrap())
                .collect()
        ),
        "0,1"
    );
}

/// Foxglove's 3D panel places beam `i` at `start_angle + i * (end_angle - start_angle) /
/// (ranges.len() - 1)`: a scan of one beam gives 0/0 and draws nothing.
#[test]
fn scans_with_a_reading_have_a_finite_beam_spacing() {
    let mut rec = Recorder::new(std::io::Cursor::new(Vec::new()), synthetic::config(1)).unwrap();
    let given = [Some(0.3), None, Some(0.25), Some(f64::NAN), Some(0.12)];
    rec.record_ranges(20_000_000, &given).unwrap();
    let bytes = rec.finish().unwrap().into_inner();
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    for (sensor, want) in synthetic::sensors().iter().zip(given) {
        let scans: Vec<Value> = log
            .messages_on(&topic::scan(&sensor.name))
            .map(|m| serde_json::from_slice(m.data).unwrap())
            .collect();
        assert_eq!(scans.len(), 1, "{}", sensor.name);
        let s = &scans[0];
        assert_eq!(s["frame_id"], sensor.name.as_str());
        assert_eq!(
            s["timestamp"],
            serde_json::json!({"sec": 0, "nsec": 20_000_000})
        );
        let ranges: Vec<f64> = s["ranges"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_f64().unwrap())
            .collect();
        match want.filter(|r| r.is_finite()) {
            Some(r) => {
                assert_eq!(ranges, [r, r], "{}", sensor.name);
                let spacing = (s["end_angle"].as_f64().unwrap()
                    - s["start_angle"].as_f64().unwrap())
                    / (ranges.len() - 1) as f64;
                assert!(spacing.is_finite(), "{}", sensor.name);
            }
            None => assert!(ranges.is_empty(), "{}", sensor.name),
        }
        assert_eq!(s["intensities"], serde_json::json!([]));
    }
}

#[test]
fn frame_ids_resolve_in_the_tf_tree_world_odom_base_link_sensors() {
    let (bytes, _) = run_bytes(5, 200);
    let log = LogReader::from_bytes("mem.mcap", bytes).unwrap();
    let mut parents = BTreeMap::new();
    for m in log.messages_on(topic::TF) {
        let tf: Value = serde_json::from_slice(m.data).unwrap();
        for t in tf["transforms"].as_array().unwrap() {
            let child = t["child_frame_id"].as_str().unwrap().to_owned();
            let parent = t["parent_frame_id"].as_str().unwrap().to_owned();
            let old = parents.insert(child.clone(), parent.clone());
            assert!(old.is_none() || old == Some(parent), "{child}: two parents");
        }
    }
    let mut want = BTreeMap::from([
        ("odom".to_owned(), "world".to_owned()),
        ("base_link".to_owned(), "odom".to_owned()),
    ]);
    for s in synthetic::sensors() {
        want.insert(s.name.clone(), "base_link".to_owned());
    }
    assert_eq!(parents, want);

    let known = |f: &str| f == "world" || parents.contains_key(f);
    let mut checked = 0;
    for c in log.channels() {
        if !c.schema_name.starts_with("foxglove.") || c.topic == topic::TF {
            continue;
        }
        for m in log.messages_on(&c.topic) {
            let v: Value = serde_json::from_slice(m.data).unwrap();
            let mut frames: Vec<&Value> = vec![&v["frame_id"]];
            if let Some(entities) = v["entities"].as_array() {
                frames = entities.iter().map(|e| &e["frame_id"]).collect();
            }
            for f in frames.into_iter().filter_map(Value::as_str) {
                assert!(known(f), "{}: frame {f:?} is not in /tf", c.topic);
                checked += 1;
            }
        }
    }
    assert!(checked > 0);
}
