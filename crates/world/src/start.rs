//! Where and how a circumnavigation starts: which wall loop is followed, from which vertex, with
//! the wall on which side of the robot.

use serde::{Deserialize, Serialize};

/// Which closed wall loop of the world the robot follows.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub enum WallLoop {
    /// The boundary polygon, followed from inside.
    #[default]
    Boundary,
    /// Island `i` (index into `World::islands`), followed from outside.
    Island(usize),
}

/// Which side of the robot the followed wall is on.
///
/// With the wall on the robot's right, the free space is on its left, so the robot goes
/// counter-clockwise around the boundary and clockwise around an island; with the wall on its
/// left, the other way round.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub enum Side {
    /// The wall is on the robot's left.
    Left,
    /// The wall is on the robot's right.
    #[default]
    Right,
}

/// The circumnavigation a world file asks for by default: start at vertex `corner` of `wall`
/// (index as written in the file) with the wall on `side`.
///
/// In a file: `start: (wall: Boundary, corner: 0, side: Right)`; every field may be left out
/// (defaults: `Boundary`, `0`, `Right`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartSpec {
    /// The wall loop followed.
    pub wall: WallLoop,
    /// Index of the start vertex `v_0` in that loop's polygon, as written in the file.
    pub corner: usize,
    /// The side of the robot the wall is on.
    pub side: Side,
}
