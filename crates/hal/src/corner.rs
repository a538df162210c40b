//! Corner events: what wall following reports to the mapper, and what the idealised traversal
//! simulator emits directly. One event per corner reached.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The single "feature" of a vertex in the paper's topological map (Sec. I): which side of the
/// wall the corner turns to, seen by a robot following the wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CornerKind {
    /// A concave corner: the robot meets a wall ahead.
    Interior,
    /// A convex corner: the followed wall ends and turns away from the robot.
    Exterior,
}

impl CornerKind {
    /// The kind's name as serde, the JSON outputs and [`FromStr`] spell it: `interior`,
    /// `exterior`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            CornerKind::Interior => "interior",
            CornerKind::Exterior => "exterior",
        }
    }
}

impl fmt::Display for CornerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A text that names no [`CornerKind`] (from [`CornerKind::from_str`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{given}` is not a corner kind: expected `interior` or `exterior`")]
pub struct ParseCornerKindError {
    /// The text as given.
    pub given: String,
}

/// Reads `interior` or `exterior` (any ASCII case, surrounding whitespace ignored), e.g. a
/// column of a corner-event CSV: `"Interior".parse::<CornerKind>()`.
impl FromStr for CornerKind {
    type Err = ParseCornerKindError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        [CornerKind::Interior, CornerKind::Exterior]
            .into_iter()
            .find(|k| t.eq_ignore_ascii_case(k.name()))
            .ok_or_else(|| ParseCornerKindError {
                given: s.to_owned(),
            })
    }
}

/// The robot reached a corner.
///
/// The robot starts at the start vertex `v_0`; the i-th event (i = 1, 2, …) is the arrival at vertex
/// `v_i` after travelling edge `e_i` from `v_{i-1}`.  Poses follow the usual odometry chain:
/// `p_i = p_{i-1} + path_length · (cos θ_{i-1}, sin θ_{i-1})`, `θ_i = θ_{i-1} + heading_change`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CornerEvent {
    /// Type of the corner just reached.
    pub kind: CornerKind,
    /// Measured length of the edge just travelled, metres (> 0).
    pub path_length: f64,
    /// Measured heading change from the start of the edge just travelled to the start of the next
    /// one (the turn made at this corner, plus any drift along the edge), radians, counter-clockwise
    /// positive.
    pub heading_change: f64,
    /// Time of validity: the back end's clock (simulated or board time) when the corner manoeuvre
    /// ended, seconds. The idealised simulator uses the cumulative true path length at unit speed.
    pub time: f64,
}
