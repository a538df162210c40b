//! Ground truth of a circumnavigation: the sequence of true corners a wall follower meets going
//! once around one wall loop, with their types, the true wall lengths and the true turns.
//!
//! # Geometry
//! Turns are heading changes, counter-clockwise positive. A follower with the wall on its
//! **right** keeps the free space on its left, so it goes **counter-clockwise** around the
//! boundary (seen from inside) and **clockwise** around an island (seen from outside); with the
//! wall on its **left**, the opposite. At a corner where the robot turns *away* from the wall
//! (left when the wall is on its right) the wall ahead blocks it: an **interior** (concave)
//! corner. Where it turns *towards* the wall, the followed wall has ended and turned away: an
//! **exterior** (convex) corner (paper, Sec. I).
//!
//! So for the boundary, vertices with an interior angle < 180° are interior corners and reflex
//! vertices are exterior corners; for an island it is the other way round; and the turns of one
//! circuit sum to `+2π` (boundary, wall right; island, wall left) or `−2π` (boundary, wall left;
//! island, wall right). Every vertex of a valid world is a corner (collinear vertices are
//! rejected by validation).

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::polygon::{dist, turn, Polygon};
use crate::start::{Side, WallLoop};

/// One true corner of a circuit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrueCorner {
    /// Interior (concave) or exterior (convex), as seen by the wall follower.
    pub kind: CornerKind,
    /// Position of the polygon vertex, metres.
    pub position: [f64; 2],
    /// Index of the vertex in its polygon, as written in the world file.
    pub vertex: usize,
    /// Length of the wall from the previous corner of the circuit to this one, metres.
    pub edge_in: f64,
    /// Heading change at this corner, from the wall arriving to the wall leaving, radians, CCW
    /// positive, in `(-π, π)`.
    pub turn: f64,
}

/// The ground truth of one circumnavigation.
///
/// `corners[0]` is the start vertex `v_0`; `corners[i]` is reached after travelling edge `i` from
/// `corners[i-1]`; cyclically, `corners[0]` is reached again from `corners[n-1]` by the wall of
/// length `corners[0].edge_in`. The `i`-th corner event of an ideal traversal therefore reports
/// `corners[i % n].edge_in` and `corners[i % n].turn`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Circuit {
    /// The corners in the order the follower meets them, starting with `v_0`.
    pub corners: Vec<TrueCorner>,
}

impl Circuit {
    /// Number of corners (= number of edges) in one lap.
    pub fn len(&self) -> usize {
        self.corners.len()
    }

    /// No corners.
    pub fn is_empty(&self) -> bool {
        self.corners.is_empty()
    }

    /// Length of one lap, metres.
    pub fn perimeter(&self) -> f64 {
        self.corners.iter().map(|c| c.edge_in).sum()
    }

    /// Sum of the turns of one lap: `±2π` for a valid world.
    pub fn total_turn(&self) -> f64 {
        self.corners.iter().map(|c| c.turn).sum()
    }

    /// Number of corners of the given kind.
    pub fn count(&self, kind: CornerKind) -> usize {
        self.corners.iter().filter(|c| c.kind == kind).count()
    }

    /// Number of interior corners.
    pub fn interior_count(&self) -> usize {
        self.count(CornerKind::Interior)
    }

    /// Number of exterior corners.
    pub fn exterior_count(&self) -> usize {
        self.count(CornerKind::Exterior)
    }

    /// Corner `i` counted cyclically (`i` may exceed one lap); `None` for an empty circuit.
    pub fn cyclic(&self, i: usize) -> Option<&TrueCorner> {
        if self.corners.is_empty() {
            None
        } else {
            self.corners.get(i % self.corners.len())
        }
    }

    /// Heading (radians, from the x axis, CCW) of the wall leaving corner `i % n` towards the
    /// next corner; `None` for an empty circuit. `heading_out(0)` is the robot's heading as it
    /// leaves `v_0`.
    pub fn heading_out(&self, i: usize) -> Option<f64> {
        let a = self.cyclic(i)?.position;
        let b = self.cyclic(i + 1)?.position;
        Some((b[1] - a[1]).atan2(b[0] - a[0]))
    }
}

/// The circuit around `polygon` (already validated) from vertex `start`.
pub(crate) fn trace(polygon: &Polygon, wall: WallLoop, start: usize, side: Side) -> Circuit {
    let n = polygon.len();
    // Direction of travel around the loop, see the module header.
    let travel_ccw = matches!(
        (wall, side),
        (WallLoop::Boundary, Side::Right) | (WallLoop::Island(_), Side::Left)
    );
    let forward = travel_ccw == polygon.is_ccw();
    let index = |j: usize| -> usize {
        let j = j % n;
        if forward {
            (start + j) % n
        } else {
            (start + n - j) % n
        }
    };
    let corners = (0..n)
        .map(|j| {
            let prev = polygon.vertices[index(j + n - 1)];
            let vertex = index(j);
            let here = polygon.vertices[vertex];
            let next = polygon.vertices[index(j + 1)];
            let turn = turn(prev, here, next);
            let away_from_wall = match side {
                Side::Right => turn > 0.0,
                Side::Left => turn < 0.0,
            };
            TrueCorner {
                kind: if away_from_wall {
                    CornerKind::Interior
                } else {
                    CornerKind::Exterior
                },
                position: here,
                vertex,
                edge_in: dist(prev, here),
                turn,
            }
        })
        .collect();
    Circuit { corners }
}
