//! Polygons (wall loops) and the little plane geometry validation and ground truth need:
//! signed area, point-in-polygon, segment distance, the signed turn between two walls.

use serde::{Deserialize, Serialize};

/// Two points closer than this (metres) are the same point; a wall shorter than this has zero
/// length; two walls closer than this touch.
pub const LENGTH_EPS: f64 = 1e-9;

/// The largest coordinate magnitude a world may use, metres (100 km). The mapper takes edges of up
/// to 10⁶ m, and no wall inside this box is longer than 2.9 × 10⁵ m, so a world that loads also
/// runs; the physics back end keeps sub-millimetre resolution out here too.
pub const MAX_COORD: f64 = 1e5;

/// The most walls a world may have, boundary and islands together. Validation measures the
/// distance between walls whose bounding boxes overlap (a sweep along x, `validate`): a fine
/// 10 000-wall circle takes milliseconds, but walls that all span the same stretch of x (a
/// zig-zag across the room) are compared pair by pair, so the time can still grow with the
/// square of their number. A building floor has a few hundred.
pub const MAX_WALLS: usize = 10_000;

/// A vertex whose walls change direction by less than this (radians) is collinear, not a corner;
/// one whose walls change direction by more than `π − ANGLE_EPS` folds back.
pub const ANGLE_EPS: f64 = 1e-6;

/// A closed wall loop: vertices in metres, in the order written in the world file. The polygon is
/// implicitly closed (the last vertex connects back to the first). Either orientation is allowed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Polygon {
    /// Vertices `[x, y]`, metres.
    pub vertices: Vec<[f64; 2]>,
}

impl Polygon {
    /// Number of vertices (= number of walls).
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// No vertices at all.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// The walls in file order: wall `i` runs from vertex `i` to vertex `(i + 1) % n`.
    pub fn walls(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Signed area (shoelace), m²: positive when the vertices are listed counter-clockwise.
    pub fn signed_area(&self) -> f64 {
        self.walls()
            .map(|(a, b)| a[0] * b[1] - b[0] * a[1])
            .sum::<f64>()
            / 2.0
    }

    /// Vertices listed counter-clockwise (positive signed area).
    pub fn is_ccw(&self) -> bool {
        self.signed_area() > 0.0
    }

    /// Total wall length, m.
    pub fn perimeter(&self) -> f64 {
        self.walls().map(|(a, b)| dist(a, b)).sum()
    }

    /// Whether `p` is strictly inside (even-odd rule; points on a wall may go either way).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let mut inside = false;
        for (a, b) in self.walls() {
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Axis-aligned bounding box `(min, max)`; `None` for an empty polygon.
    pub fn bounding_box(&self) -> Option<([f64; 2], [f64; 2])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1])],
                [hi[0].max(v[0]), hi[1].max(v[1])],
            )
        }))
    }
}

pub(crate) fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

pub(crate) fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Euclidean distance, m.
pub(crate) fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(b, a);
    d[0].hypot(d[1])
}

/// Signed heading change (radians, CCW positive, in `[-π, π]`) from travelling `a → b` to
/// travelling `b → c`.
pub(crate) fn turn(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let u = sub(b, a);
    let v = sub(c, b);
    cross(u, v).atan2(dot(u, v))
}

/// Distance from `p` to the segment `a b`.
fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    if len2 == 0.0 {
        return dist(p, a);
    }
    let t = (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0);
    dist(p, [a[0] + t * ab[0], a[1] + t * ab[1]])
}

/// Distance between segments `a b` and `c d` (0 when they cross).
pub fn segment_distance(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    let o1 = cross(sub(b, a), sub(c, a));
    let o2 = cross(sub(b, a), sub(d, a));
    let o3 = cross(sub(d, c), sub(a, c));
    let o4 = cross(sub(d, c), sub(b, c));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return 0.0; // proper crossing
    }
    point_segment_distance(a, c, d)
        .min(point_segment_distance(b, c, d))
        .min(point_segment_distance(c, a, b))
        .min(point_segment_distance(d, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn square() -> Polygon {
        Polygon {
            vertices: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
        }
    }

    #[test]
    fn area_orientation_perimeter() {
        let mut p = square();
        assert_eq!(p.signed_area(), 4.0);
        assert!(p.is_ccw());
        assert_eq!(p.perimeter(), 8.0);
        p.vertices.reverse();
        assert_eq!(p.signed_area(), -4.0);
        assert!(!p.is_ccw());
    }

    #[test]
    fn containment() {
        let p = square();
        assert!(p.contains([1.0, 1.0]));
        assert!(p.contains([0.01, 1.99]));
        assert!(!p.contains([3.0, 1.0]));
        assert!(!p.contains([-0.5, 1.0]));
        assert_eq!(p.bounding_box(), Some(([0.0, 0.0], [2.0, 2.0])));
    }

    #[test]
    fn turns_are_signed_ccw_positive() {
        assert!((turn([0.0, 0.0], [1.0, 0.0], [1.0, 1.0]) - FRAC_PI_2).abs() < 1e-15);
        assert!((turn([0.0, 0.0], [1.0, 0.0], [1.0, -1.0]) + FRAC_PI_2).abs() < 1e-15);
        assert_eq!(turn([0.0, 0.0], [1.0, 0.0], [2.0, 0.0]), 0.0);
    }

    #[test]
    fn segment_distances() {
        // Crossing.
        assert_eq!(
            segment_distance([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]),
            0.0
        );
        // T-touch.
        assert_eq!(
            segment_distance([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [1.0, 1.0]),
            0.0
        );
        // Collinear overlap.
        assert_eq!(
            segment_distance([0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]),
            0.0
        );
        // Parallel, 1 m apart.
        assert_eq!(
            segment_distance([0.0, 0.0], [2.0, 0.0], [0.0, 1.0], [2.0, 1.0]),
            1.0
        );
        // Collinear, disjoint.
        assert_eq!(
            segment_distance([0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [4.0, 0.0]),
            2.0
        );
    }
}
