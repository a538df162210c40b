#!/usr/bin/env python3
"""Writes the JSON Schemas that crates/runlog embeds (include_str!) next to this script.

Run from anywhere: `python3 crates/runlog/schemas/generate.py`. The output is deterministic
(fixed key order, two-space indent, trailing newline). `cargo test -p cornerbot-runlog` checks
the messages the Rust types write against these files, and tools/mcap-check validates whole logs.

Two families:
- `foxglove.*`: the message layouts of Foxglove's well-known schemas (same schema name, same
  field names and types), so Foxglove shows the channels without configuration. Every
  sub-schema is written inline, as Foxglove's own JSON schemas are: its schema parser does not
  follow `$ref`. Only the fields cornerbot writes are described; optional Foxglove fields that we
  never write (message ids, lineage) are left out.
- Foxglove derives message datatypes from the schema and accepts only: objects with a
  `properties` map, properties typed boolean/string/number/integer/object/array (arrays of
  those scalar types or of objects), or integer enums as `oneOf` of numeric `const`s. Every
  schema here keeps to that (checked by the Rust tests).
- `cornerbot.*`: the project's own channels (raw sensor frames, motor commands, corner events,
  mapper events), exactly the serde layout of the `hal` types.
"""

import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))


# ---- building blocks -------------------------------------------------------------------------

def time(desc):
    return {
        "type": "object",
        "title": "time",
        "description": desc,
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "required": ["sec", "nsec"],
    }


def duration(desc):
    return {
        "type": "object",
        "title": "duration",
        "description": desc,
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "required": ["sec", "nsec"],
    }


def xyz(title, desc, unit):
    return {
        "title": title,
        "description": desc,
        "type": "object",
        "properties": {
            axis: {"type": "number", "description": f"{axis} {unit}"} for axis in ("x", "y", "z")
        },
        "required": ["x", "y", "z"],
    }


def vector3(desc):
    return xyz("foxglove.Vector3", desc, "component, metres")


def point3(desc):
    return xyz("foxglove.Point3", desc, "coordinate, metres")


def quaternion(desc):
    return {
        "title": "foxglove.Quaternion",
        "description": desc,
        "type": "object",
        "properties": {c: {"type": "number", "description": f"{c} component"} for c in "xyzw"},
        "required": ["x", "y", "z", "w"],
    }


def pose(desc):
    return {
        "title": "foxglove.Pose",
        "description": desc,
        "type": "object",
        "properties": {
            "position": vector3("Position, metres"),
            "orientation": quaternion("Orientation (unit quaternion)"),
        },
        "required": ["position", "orientation"],
    }


def color(desc):
    return {
        "title": "foxglove.Color",
        "description": desc,
        "type": "object",
        "properties": {
            c: {"type": "number", "description": f"{name}, 0 to 1"}
            for c, name in (("r", "red"), ("g", "green"), ("b", "blue"), ("a", "alpha"))
        },
        "required": ["r", "g", "b", "a"],
    }


def enum(title, desc, values):
    return {
        "title": title,
        "description": desc,
        "oneOf": [{"title": name, "const": value} for value, name in enumerate(values)],
    }


def array(items, desc):
    return {"type": "array", "items": items, "description": desc}


def schema(title, desc, properties, required=None, closed=False):
    out = {
        "title": title,
        "description": desc,
        "$comment": "Written by crates/runlog/schemas/generate.py",
        "type": "object",
        "properties": properties,
        "required": list(properties) if required is None else required,
    }
    if closed:
        out["additionalProperties"] = False
    return out


# ---- Foxglove well-known layouts -------------------------------------------------------------

def frame_transform():
    return {
        "title": "foxglove.FrameTransform",
        "description": "Pose of a child frame in its parent frame (translation, then rotation)",
        "type": "object",
        "properties": {
            "timestamp": time("Time of validity"),
            "parent_frame_id": {"type": "string", "description": "Parent frame"},
            "child_frame_id": {"type": "string", "description": "Child frame"},
            "translation": vector3("Child origin in the parent frame, metres"),
            "rotation": quaternion("Child orientation in the parent frame"),
        },
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
    }


def frame_transforms():
    return schema(
        "foxglove.FrameTransforms",
        "Transforms of the frame tree world -> odom -> base_link -> sensors",
        {"transforms": array(frame_transform(), "Transforms")},
    )


def pose_in_frame():
    return schema(
        "foxglove.PoseInFrame",
        "A timestamped pose in a named frame",
        {
            "timestamp": time("Time of validity"),
            "frame_id": {"type": "string", "description": "Frame of the pose"},
            "pose": pose("Pose of the robot"),
        },
    )


def laser_scan():
    return schema(
        "foxglove.LaserScan",
        "A planar range scan; cornerbot writes one single-beam scan per infrared ranger",
        {
            "timestamp": time("Time of the reading"),
            "frame_id": {"type": "string", "description": "Frame of the sensor"},
            "pose": pose("Origin of the scan in its frame"),
            "start_angle": {"type": "number", "description": "Bearing of the first beam, radians"},
            "end_angle": {"type": "number", "description": "Bearing of the last beam, radians"},
            "ranges": array({"type": "number"}, "Ranges, metres: the reading twice "
                                 "(Foxglove draws no one-beam scan), or empty: no reading"),
            "intensities": array({"type": "number"}, "Intensities (unused: empty)"),
        },
    )


def key_value_pair():
    return {
        "title": "foxglove.KeyValuePair",
        "description": "A key and its value",
        "type": "object",
        "properties": {"key": {"type": "string"}, "value": {"type": "string"}},
        "required": ["key", "value"],
    }


def arrow_primitive():
    return {
        "title": "foxglove.ArrowPrimitive",
        "description": "An arrow; identity orientation points along +x",
        "type": "object",
        "properties": {
            "pose": pose("Tail position and direction"),
            "shaft_length": {"type": "number", "description": "Shaft length, metres"},
            "shaft_diameter": {"type": "number", "description": "Shaft diameter, metres"},
            "head_length": {"type": "number", "description": "Head length, metres"},
            "head_diameter": {"type": "number", "description": "Head diameter, metres"},
            "color": color("Colour"),
        },
        "required": ["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter",
                     "color"],
    }


def sphere_primitive():
    return {
        "title": "foxglove.SpherePrimitive",
        "description": "A sphere or ellipsoid",
        "type": "object",
        "properties": {
            "pose": pose("Centre and orientation"),
            "size": vector3("Diameter along each axis, metres"),
            "color": color("Colour"),
        },
        "required": ["pose", "size", "color"],
    }


def line_primitive():
    return {
        "title": "foxglove.LinePrimitive",
        "description": "Points joined by lines",
        "type": "object",
        "properties": {
            "type": enum("foxglove.LineType", "How points are joined",
                         ["LINE_STRIP", "LINE_LOOP", "LINE_LIST"]),
            "pose": pose("Origin of the points"),
            "thickness": {"type": "number", "description": "Line thickness"},
            "scale_invariant": {"type": "boolean",
                                "description": "Thickness in screen pixels (true) or metres"},
            "points": array(point3("A point"), "Points"),
            "color": color("Colour of the whole line (unless colors is non-empty)"),
            "colors": array(color("A colour"), "Per-point colours (empty: use color)"),
            "indices": array({"type": "integer", "minimum": 0},
                             "Indices into points (empty: all points in order)"),
        },
        "required": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors",
                     "indices"],
    }


def text_primitive():
    return {
        "title": "foxglove.TextPrimitive",
        "description": "A text label",
        "type": "object",
        "properties": {
            "pose": pose("Centre of the text"),
            "billboard": {"type": "boolean", "description": "Always face the camera"},
            "font_size": {"type": "number", "description": "Font size"},
            "scale_invariant": {"type": "boolean",
                                "description": "Font size in screen pixels (true) or metres"},
            "color": color("Colour"),
            "text": {"type": "string", "description": "Text"},
        },
        "required": ["pose", "billboard", "font_size", "scale_invariant", "color", "text"],
    }


def unused_primitives(title):
    # `properties` must be present even when empty: Foxglove's schema parser walks it.
    return array({"title": title, "type": "object", "properties": {}},
                 "Not written by cornerbot: always empty")


def scene_entity():
    return {
        "title": "foxglove.SceneEntity",
        "description": "A visual element made of primitives sharing one frame",
        "type": "object",
        "properties": {
            "timestamp": time("Time of the entity"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "id": {"type": "string",
                   "description": "Entity id; replaces an earlier entity with the same id"},
            "lifetime": duration("Time after which the entity disappears (zero: never)"),
            "frame_locked": {"type": "boolean", "description": "Follow frame_id as it moves"},
            "metadata": array(key_value_pair(), "Key-value pairs"),
            "arrows": array(arrow_primitive(), "Arrows"),
            "cubes": unused_primitives("foxglove.CubePrimitive"),
            "spheres": array(sphere_primitive(), "Spheres"),
            "cylinders": unused_primitives("foxglove.CylinderPrimitive"),
            "lines": array(line_primitive(), "Lines"),
            "triangles": unused_primitives("foxglove.TriangleListPrimitive"),
            "texts": array(text_primitive(), "Text labels"),
            "models": unused_primitives("foxglove.ModelPrimitive"),
        },
        "required": ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata",
                     "arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts",
                     "models"],
    }


def scene_entity_deletion():
    return {
        "title": "foxglove.SceneEntityDeletion",
        "description": "Removes entities published earlier on the same topic",
        "type": "object",
        "properties": {
            "timestamp": time("Only entities older than this are deleted"),
            "type": enum("foxglove.SceneEntityDeletionType", "What to delete",
                         ["MATCHING_ID", "ALL"]),
            "id": {"type": "string", "description": "Entity id (for MATCHING_ID)"},
        },
        "required": ["timestamp", "type", "id"],
    }


def scene_update():
    return schema(
        "foxglove.SceneUpdate",
        "Entities to add or replace, and entities to delete, in a 3D scene",
        {
            "deletions": array(scene_entity_deletion(), "Deletions"),
            "entities": array(scene_entity(), "Entities"),
        },
    )


def log():
    return schema(
        "foxglove.Log",
        "A log line from a behaviour or the mapper",
        {
            "timestamp": time("Time of the event"),
            "level": enum("foxglove.LogLevel", "Severity",
                          ["UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"]),
            "message": {"type": "string", "description": "Message"},
            "name": {"type": "string", "description": "Source (behaviour or mapper component)"},
            "file": {"type": "string", "description": "Source file (may be empty)"},
            "line": {"type": "integer", "minimum": 0, "description": "Source line (0: unknown)"},
        },
    )


# ---- cornerbot's own channels ----------------------------------------------------------------

U32 = {"type": "integer", "minimum": 0, "maximum": 4294967295}
I32 = {"type": "integer", "minimum": -2147483648, "maximum": 2147483647}


def sensor_frame():
    return schema(
        "cornerbot.SensorFrame",
        "One raw sample of the board's sensors (hal::SensorFrame), exactly as the board sent it",
        {
            "seq": dict(U32, description="Frame sequence number, +1 per frame, wraps at 2^32"),
            "board_time_us": {"type": "integer", "minimum": 0, "maximum": 18446744073709551615,
                              "description": "Board time of sampling, microseconds since boot"},
            "ranges": {
                "type": "array",
                "items": {"type": "integer", "minimum": 0, "maximum": 1023},
                "minItems": 5, "maxItems": 5,
                "description": "Raw 10-bit ADC counts of the five GP2D12 rangers, "
                               "in the robot description's sensor order",
            },
            "encoders": {
                "type": "array", "items": I32, "minItems": 2, "maxItems": 2,
                "description": "Cumulative encoder counts, left and right wheel (forward +)",
            },
        },
        closed=True,
    )


def motor_command():
    return schema(
        "cornerbot.MotorCommand",
        "Motor set-points sent to the board (hal::MotorCommand)",
        {
            "seq": dict(U32, description="Command sequence number chosen by the host"),
            "wheels": {
                "type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2,
                "description": "Left and right set-points, fraction of full speed in [-1, 1] "
                               "(f32, written in shortest round-trip form)",
            },
        },
        closed=True,
    )


def corner_event():
    return schema(
        "cornerbot.CornerEvent",
        "The robot reached a corner (hal::CornerEvent)",
        {
            "kind": {"type": "string", "enum": ["interior", "exterior"],
                     "description": "Corner type"},
            "path_length": {"type": "number",
                            "description": "Measured length of the edge just travelled, metres"},
            "heading_change": {"type": "number",
                               "description": "Measured heading change, radians, CCW positive"},
            "time": {"type": "number",
                     "description": "Back end clock when the manoeuvre ended, seconds"},
        },
        closed=True,
    )


def mapper_event():
    return schema(
        "cornerbot.MapperEvent",
        "A mapper event; any JSON object (the mapper may register a stricter schema instead)",
        {},
        required=[],
    )


SCHEMAS = [
    frame_transforms, pose_in_frame, laser_scan, scene_update, log,
    sensor_frame, motor_command, corner_event, mapper_event,
]


def main():
    for make in SCHEMAS:
        doc = make()
        path = os.path.join(HERE, doc["title"] + ".json")
        with open(path, "w", encoding="utf-8") as f:
            f.write(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
