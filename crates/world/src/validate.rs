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
    // Before any pairwise check, whose time grows with the square of the walls.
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
    for i in 0..n {
        // Walls i and j are neighbours when they share a vertex.
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let d = segment_distance(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]);
            if d < LENGTH_EPS {
                return Err(rep.error(
                    vertex_item(i),
                    Problem::SelfIntersecting {
                        wall: wall_ref(island, i, n),
                        other: wall_ref(island, j, n),
                    },
                ));
            }
        }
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
    for (i, (p, q)) in a.walls().enumerate() {
        for (j, (r, s)) in b.walls().enumerate() {
            if segment_distance(p, q, r, s) < LENGTH_EPS {
                return Some((wall_ref(a_id, i, a.len()), wall_ref(b_id, j, b.len())));
            }
        }
    }
    None
}
