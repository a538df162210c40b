//! Robot descriptions the own-robot tests share (`crates/testbed/tests/ownrobot_qa.rs`,
//! `tools/cornerbot/tests/ownrobot_qa.rs`): the paper robot's description with lines replaced.
#![allow(dead_code)] // each test crate uses its own part of it

/// A 30 cm robot: 30 × 27 cm chassis, rangers at its edges (side ones 13 cm out).
pub const BIG30: &[(&str, &str)] = &[
    ("length: 0.20, width: 0.18", "length: 0.30, width: 0.27"),
    ("radius: 0.02, base: 0.15", "radius: 0.03, base: 0.23"),
    ("x: 0.02, y:  0.06", "x: 0.03, y:  0.13"),
    ("x: 0.07, y:  0.05", "x: 0.11, y:  0.10"),
    ("x: 0.09, y:  0.00", "x: 0.14, y:  0.00"),
    ("x: 0.07, y: -0.05", "x: 0.11, y: -0.10"),
    ("x: 0.02, y: -0.06", "x: 0.03, y: -0.13"),
];

/// `paper` (the paper robot's description) with each `(from, to)` of `pairs` replaced once.
pub fn edited(paper: &str, pairs: &[(&str, &str)]) -> String {
    let mut text = paper.to_owned();
    for (from, to) in pairs {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    text
}
