//! Validation of a parsed world: every polygon is a simple polygon whose every vertex is a real
//! corner, islands lie strictly inside the boundary and apart from each other, and the start
//! names an existing vertex. The first problem found is reported, located in the source text
//! when the text is known.

use std::f64::consts::PI;

use crate::error::{Item, Problem, SourcePos, WallRef, WorldError};
use crate::locate::SourceMap;
use crate::polygon::{
    dist, segment_distance, turn, Polygon, ANGLE_EPS, LENGTH_EPS, MAX_COORD, MAX_WALLS,
};
use crate::start::{StartSpec, WallLoop};
use crate::World;

/// Builds located errors.
pub(crate) struct Reporter<'a> {
    pub(crate) origin: &'a str,
    pub(crate) map: Option<&'a SourceMap>,
}

impl Reporter<'_> {
    fn pos(&self, item: Item, problem: &Problem) -> Option<SourcePos> {
        let map = self.map?;
        match item {
            Item::Name => map.name,
            Item::Boundary => map.boundary,
            Item::BoundaryVertex(v) => map.boundary_vertex(v),
            Item::Island(i) => map.island(i),
            Item::IslandVertex(i, v) => map.island_vertex(i, v),
            Item::Start => match problem {
                Problem::NoSuchIsland { .. } => map.start_wall.or(map.start),
                Problem::CornerOutOfRange { .. } => map.start_corner.or(map.start),
                _ => map.start,
            },
        }
    }

    pub(crate) fn error(&self, item: Item, problem: Problem) -> WorldError {
        WorldError::Invalid {
            origin: self.origin.to_string(),
            pos: self.pos(item, &problem),
            item,
            problem: Box::new(problem),
        }
    }
}

/// Validate the whole world.
pub(crate) fn world(world: &World, rep: &Reporter<'_>) -> Result<(), WorldError> {
    if world.name.trim().is_empty() {
        return Err(rep.error(Item::Name, Problem::EmptyName));
    }
    // Before any pairwise check, whose time can grow with the square of the walls.
    let mut count = world.boundary.len();
    if count > MAX_WALLS {
        return Err(rep.error(Item::Boundary, Problem::TooManyWalls { count }));
    }
    for (i, island) in world.islands.iter().enumerate() {
        count += island.len();
        if count > MAX_WALLS {
            return Err(rep.error(Item::Island(i), Problem::TooManyWalls { count }));
        }
    }
    polygon(&world.boundary, None, rep)?;
    for (i, island) in world.islands.iter().enumerate() {
        polygon(island, Some(i), rep)?;
    }
    for (i, island) in world.islands.iter().enumerate() {
        if let Some((wall, other)) = first_meeting(island, Some(i), &world.boundary, None) {
            return Err(rep.error(
                Item::IslandVertex(i, wall.from),
                Problem::WallsMeet { wall, other },
            ));
        }
        if !world.boundary.contains(island.vertices[0]) {
            return Err(rep.error(Item::Island(i), Problem::IslandOutsideBoundary));
        }
    }
    for (j, later) in world.islands.iter().enumerate() {
        for (i, earlier) in world.islands.iter().enumerate().take(j) {
            if let Some((wall, other)) = first_meeting(later, Some(j), earlier, Some(i)) {
                return Err(rep.error(
                    Item::IslandVertex(j, wall.from),
                    Problem::WallsMeet { wall, other },
                ));
            }
            if earlier.contains(later.vertices[0]) {
                return Err(rep.error(Item::Island(j), Problem::IslandInsideIsland { other: i }));
            }
            if later.contains(earlier.vertices[0]) {
                return Err(rep.error(Item::Island(i), Problem::IslandInsideIsland { other: j }));
            }
        }
    }
    start(world, &world.start, rep).map(|_| ())
}

/// The start (or any other circumnavigation spec) names an existing loop and vertex; returns
/// the loop's polygon.
pub(crate) fn start<'w>(
    world: &'w World,
    spec: &StartSpec,
    rep: &Reporter<'_>,
) -> Result<&'w Polygon, WorldError> {
    let polygon = match spec.wall {
        WallLoop::Boundary => &world.boundary,
        WallLoop::Island(i) => world.islands.get(i).ok_or_else(|| {
            rep.error(
                Item::Start,
                Problem::NoSuchIsland {
                    island: i,
                    count: world.islands.len(),
                },
            )
        })?,
    };
    if spec.corner >= polygon.len() {
        return Err(rep.error(
            Item::Start,
            Problem::CornerOutOfRange {
                corner: spec.corner,
                count: polygon.len(),
            },
        ));
    }
    Ok(polygon)
}

/// One polygon on its own: at least three vertices, finite, no zero-length wall, every vertex a
/// corner, simple (no two walls meet except neighbours at their shared vertex).
pub(crate) fn polygon(
    poly: &Polygon,
    island: Option<usize>,
    rep: &Reporter<'_>,
) -> Result<(), WorldError> {
    let vertex_item = |v: usize| match island {
        None => Item::BoundaryVertex(v),
        Some(i) => Item::IslandVertex(i, v),
    };
    let n = poly.len();
    if n < 3 {
        let item = island.map_or(Item::Boundary, Item::Island);
        return Err(rep.error(item, Problem::TooFewVertices { count: n }));
    }
    let v = &poly.vertices;
    if let Some(bad) = v
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(rep.error(vertex_item(bad), Problem::NonFinite));
    }
    if let Some((bad, value)) = v
        .iter()
        .enumerate()
        .flat_map(|(i, p)| [(i, p[0]), (i, p[1])])
        .find(|&(_, c)| c.abs() > MAX_COORD)
    {
        return Err(rep.error(vertex_item(bad), Problem::TooFar { value }));
    }
    for i in 0..n {
        let to = (i + 1) % n;
        if dist(v[i], v[to]) < LENGTH_EPS {
            return Err(rep.error(vertex_item(i), Problem::ZeroLengthWall { from: i, to }));
        }
    }
    for i in 0..n {
        let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
        let t = turn(v[prev], v[i], v[next]).abs();
        if t < ANGLE_EPS {
            return Err(rep.error(vertex_item(i), Problem::Collinear { prev, next }));
        }
        if PI - t < ANGLE_EPS {
            return Err(rep.error(vertex_item(i), Problem::FoldsBack));
        }
    }
    // Walls i and j are neighbours when they share a vertex.
    let neighbours = |i: usize, j: usize| j == i + 1 || (i == 0 && j == n - 1);
    if let Some((i, j)) = first_close_pair(poly, None, |i, j| !neighbours(i, j)) {
        return Err(rep.error(
            vertex_item(i),
            Problem::SelfIntersecting {
                wall: wall_ref(island, i, n),
                other: wall_ref(island, j, n),
            },
        ));
    }
    Ok(())
}

fn wall_ref(island: Option<usize>, from: usize, n: usize) -> WallRef {
    WallRef {
        island,
        from,
        to: (from + 1) % n,
    }
}

/// The first pair of walls (one of `a`, one of `b`) that cross or touch.
fn first_meeting(
    a: &Polygon,
    a_id: Option<usize>,
    b: &Polygon,
    b_id: Option<usize>,
) -> Option<(WallRef, WallRef)> {
    first_close_pair(a, Some(b), |_, _| true)
        .map(|(i, j)| (wall_ref(a_id, i, a.len()), wall_ref(b_id, j, b.len())))
}

/// The first pair of walls closer than [`LENGTH_EPS`] that `keep` accepts, in the order a scan of
/// every wall `i` of `a`, then every wall `j` (of `b`, or with `b = None` every later wall
/// `j > i` of `a`) would meet them: the smallest `(i, j)`. So the error names the same pair
/// whatever the search order.
///
/// Only walls whose bounding boxes, widened by [`LENGTH_EPS`], overlap can be that close, so a
/// sweep along x (boxes in order of their left edge, each compared with the boxes still open)
/// measures only those: a world of thousands of walls is checked in well under a second, where
/// comparing every pair took seconds at [`MAX_WALLS`].
fn first_close_pair(
    a: &Polygon,
    b: Option<&Polygon>,
    keep: impl Fn(usize, usize) -> bool,
) -> Option<(usize, usize)> {
    // Walls of `a` are 0..na, those of `b` na.. (when given).
    let na = a.len();
    let walls: Vec<_> = a
        .walls()
        .chain(b.into_iter().flat_map(Polygon::walls))
        .collect();
    let bounds = |k: usize| {
        let (p, q) = walls[k];
        [
            p[0].min(q[0]),
            p[0].max(q[0]),
            p[1].min(q[1]),
            p[1].max(q[1]),
        ]
    };
    let boxes: Vec<[f64; 4]> = (0..walls.len()).map(bounds).collect();
    let mut order: Vec<usize> = (0..walls.len()).collect();
    order.sort_by(|&k, &l| boxes[k][0].total_cmp(&boxes[l][0]).then(k.cmp(&l)));

    let mut best: Option<(usize, usize)> = None;
    let mut open: Vec<usize> = Vec::new();
    for &k in &order {
        let bk = boxes[k];
        open.retain(|&l| boxes[l][1] >= bk[0] - LENGTH_EPS);
        for &l in &open {
            let bl = boxes[l];
            if bl[2] > bk[3] + LENGTH_EPS || bk[2] > bl[3] + LENGTH_EPS {
                continue;
            }
            let pair = match b {
                None => (k.min(l), k.max(l)),
                // Pairs within one polygon are not asked for.
                Some(_) if (k < na) == (l < na) => continue,
                Some(_) => (k.min(l), k.max(l) - na),
            };
            if best.is_some_and(|found| found <= pair) || !keep(pair.0, pair.1) {
                continue;
            }
            let (p, q) = walls[k];
            let (r, s) = walls[l];
            if segment_distance(p, q, r, s) < LENGTH_EPS {
                best = Some(pair);
            }
        }
        open.push(k);
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// What [`first_close_pair`] replaces: every pair, in order.
    fn scan_every_pair(
        a: &Polygon,
        b: Option<&Polygon>,
        keep: impl Fn(usize, usize) -> bool,
    ) -> Option<(usize, usize)> {
        let other = b.unwrap_or(a);
        for (i, (p, q)) in a.walls().enumerate() {
            for (j, (r, s)) in other.walls().enumerate() {
                if (b.is_none() && j <= i) || !keep(i, j) {
                    continue;
                }
                if segment_distance(p, q, r, s) < LENGTH_EPS {
                    return Some((i, j));
                }
            }
        }
        None
    }

    fn polygon(points: &[(i8, i8)]) -> Polygon {
        Polygon {
            vertices: points
                .iter()
                .map(|&(x, y)| [f64::from(x) * 0.5, f64::from(y) * 0.5])
                .collect(),
        }
    }

    proptest! {
        // Invariant: the sweep finds exactly the pair the scan of every pair finds, on small
        // integer grids where walls often cross, touch, overlap and share vertices.
        #[test]
        fn sweep_finds_the_first_pair_the_full_scan_finds(
            a in prop::collection::vec((-4i8..4, -4i8..4), 3..12),
            b in prop::collection::vec((-4i8..4, -4i8..4), 3..12),
        ) {
            let (a, b) = (polygon(&a), polygon(&b));
            let n = a.len();
            let not_neighbours = |i: usize, j: usize| !(j == i + 1 || (i == 0 && j == n - 1));
            prop_assert_eq!(
                first_close_pair(&a, None, not_neighbours),
                scan_every_pair(&a, None, not_neighbours)
            );
            prop_assert_eq!(
                first_close_pair(&a, Some(&b), |_, _| true),
                scan_every_pair(&a, Some(&b), |_, _| true)
            );
        }
    }

    #[test]
    fn a_fine_circle_of_max_walls_is_simple() {
        let n = MAX_WALLS;
        let circle = Polygon {
            vertices: (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    [10.0 * a.cos(), 10.0 * a.sin()]
                })
                .collect(),
        };
        let neighbours = |i: usize, j: usize| j == i + 1 || (i == 0 && j == n - 1);
        assert_eq!(
            first_close_pair(&circle, None, |i, j| !neighbours(i, j)),
            None
        );
        // A pin through the middle touches the circle at both ends.
        let pin = polygon(&[(-20, 0), (20, 0), (20, 1)]);
        let hit = first_close_pair(&circle, Some(&pin), |_, _| true).unwrap();
        assert_eq!(hit.1, 0);
    }
}
