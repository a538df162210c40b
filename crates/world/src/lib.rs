//! `world` — the geometry cornerbot's robot moves in, and the ground truth of following its walls.
//!
//! A [`World`] is a closed polygon of walls (the *boundary*, followed from inside) with optional
//! interior *islands* (obstacles, followed from outside), in metres. [`World::circuit`] gives the
//! ground truth of a circumnavigation — the corners a wall follower meets, their types, the true
//! wall lengths and turns — which the idealised simulator walks and the testbed scores against.
//!
//! # World file format (RON)
//! ```ron
//! // w1: a simple 4 m x 3 m room
//! World(
//!     name: "w1-room",
//!     description: "A plain rectangular room.",     // optional, default ""
//!     boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)],
//!     islands: [                                     // optional, default []
//!         [(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)],
//!     ],
//!     start: (wall: Boundary, corner: 0, side: Right), // optional, each field too
//! )
//! ```
//! - Vertices are `(x, y)` tuples in metres. A polygon is implicitly closed: its last vertex
//!   connects back to the first. A final vertex equal to the first is accepted and dropped; any
//!   other repeated consecutive vertex is a zero-length wall and an error. Either orientation
//!   (clockwise or counter-clockwise) may be used; vertex indices are always the file's.
//! - Every vertex must be a corner: collinear vertices (180°) are rejected, not merged, so that
//!   vertex indices in the file, in errors and in the ground truth stay the same.
//! - Polygons must be simple (no two walls cross or touch), islands strictly inside the boundary
//!   and apart from each other; at most [`MAX_WALLS`] walls in all.
//! - `start` picks the default circumnavigation: `wall` is `Boundary` or `Island(i)`, `corner` the
//!   index of the start vertex `v_0` in that polygon, `side` (`Left` / `Right`) the side of the
//!   robot the followed wall is on. Defaults: `Boundary`, `0`, `Right`.
//! - Unknown fields are errors. The struct name `World` may be omitted.
//!
//! See `FORMAT.md` beside this crate for the full description, and the [`circuit`] module for the
//! geometry of corner types and turn directions.
#![warn(missing_docs)]

pub mod circuit;
mod error;
mod locate;
mod polygon;
mod start;
mod validate;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use circuit::{Circuit, TrueCorner};
pub use error::{Item, Problem, SourcePos, WallRef, WorldError};
pub use polygon::{segment_distance, Polygon, ANGLE_EPS, LENGTH_EPS, MAX_COORD, MAX_WALLS};
pub use start::{Side, StartSpec, WallLoop};

use locate::SourceMap;
use validate::Reporter;

/// A validated world.
///
/// Serialises (with `ron`) to the world file format, so a written world loads back unchanged.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename = "World")]
pub struct World {
    /// Short name, e.g. `"w1-room"`.
    pub name: String,
    /// Free text: what the world is and why it is there.
    pub description: String,
    /// The outer wall loop, followed from inside.
    pub boundary: Polygon,
    /// Obstacles strictly inside the boundary, followed from outside.
    pub islands: Vec<Polygon>,
    /// The default circumnavigation.
    pub start: StartSpec,
}

/// The file's shape, as serde reads it; validated into a [`World`].
#[derive(Deserialize)]
#[serde(rename = "World", deny_unknown_fields)]
struct WorldFile {
    name: String,
    #[serde(default)]
    description: String,
    boundary: Vec<[f64; 2]>,
    #[serde(default)]
    islands: Vec<Vec<[f64; 2]>>,
    #[serde(default)]
    start: StartSpec,
}

/// `ron`'s message for an error at `pos`, with the item it is in (`islands: Expected opening
/// `[``) and, for a value of the wrong form, what that item takes; an empty file says so.
fn syntax_message(text: &str, pos: SourcePos, code: &ron::Error) -> String {
    let message = code.to_string();
    if locate::is_blank(text) {
        return "the file is empty (a world is `World(name: \"…\", boundary: [(x, y), …])`, see crates/world/FORMAT.md)".to_string();
    }
    let Some(item) = locate::item_at(text, pos) else {
        return message;
    };
    let takes = match item.as_str() {
        "name" | "description" => Some("a string in double quotes"),
        "boundary" => Some("a list of (x, y) vertices"),
        "islands" => Some("a list of polygons, each a list of (x, y) vertices"),
        "start" => Some("(wall: …, corner: …, side: …)"),
        "start.wall" => Some("Boundary or Island(i)"),
        "start.corner" => Some("a vertex index, a whole number from 0"),
        "start.side" => Some("Left or Right"),
        i if i.contains("vertex") => Some("a vertex is (x, y), two numbers"),
        i if i.starts_with("island ") => Some("a list of (x, y) vertices"),
        _ => None,
    };
    match takes {
        // Only for a value of the wrong form: the other messages name what they are about, and a
        // missing comma is about the text between two values.
        Some(takes)
            if message.starts_with("Expected") && !message.starts_with("Expected comma") =>
        {
            format!("{item}: {message} ({takes})")
        }
        _ => format!("{item}: {message}"),
    }
}

/// Drops a final vertex that repeats the first (the polygon is implicitly closed).
fn closed(mut vertices: Vec<[f64; 2]>) -> Polygon {
    if vertices.len() > 1 {
        let (first, last) = (vertices[0], vertices[vertices.len() - 1]);
        if polygon::dist(first, last) < LENGTH_EPS {
            vertices.pop();
        }
    }
    Polygon { vertices }
}

impl World {
    /// Parse and validate a world from RON text. `origin` (usually the file name) prefixes every
    /// error message, followed by the line and column.
    pub fn from_ron_str(text: &str, origin: &str) -> Result<World, WorldError> {
        let text = hal::source::strip_bom(text);
        let file: WorldFile = ron::from_str(text).map_err(|e| {
            let pos = SourcePos {
                line: e.span.start.line,
                col: e.span.start.col,
            };
            WorldError::Syntax {
                origin: origin.to_string(),
                pos,
                message: syntax_message(text, pos, &e.code),
            }
        })?;
        let world = World {
            name: file.name,
            description: file.description,
            boundary: closed(file.boundary),
            islands: file.islands.into_iter().map(closed).collect(),
            start: file.start,
        };
        // Validate without positions first: scanning the text is only needed to report an error.
        if validate::world(&world, &Reporter { origin, map: None }).is_err() {
            let map = SourceMap::scan(text);
            validate::world(
                &world,
                &Reporter {
                    origin,
                    map: Some(&map),
                },
            )?;
        }
        Ok(world)
    }

    /// Read, parse and validate a world file. Errors name the path as given, as
    /// [`hal::source::shown`] shows it.
    pub fn load(path: &Path) -> Result<World, WorldError> {
        let origin = hal::source::shown(path).to_string();
        let text = hal::source::read_text(path).map_err(|source| WorldError::Io {
            path: origin.clone(),
            source,
        })?;
        World::from_ron_str(&text, &origin)
    }

    /// Check a world built in code (rather than loaded) by the same rules as a file. Errors name
    /// the world by its `name` and carry no position.
    pub fn validate(&self) -> Result<(), WorldError> {
        validate::world(
            self,
            &Reporter {
                origin: &self.name,
                map: None,
            },
        )
    }

    /// Ground truth of the circumnavigation `spec`: see [`Circuit`] and the [`circuit`] module
    /// for the conventions. Fails if `spec` names a missing island or vertex, or if the followed
    /// polygon is not valid (possible only for a world built in code); errors name the world.
    pub fn circuit(&self, spec: &StartSpec) -> Result<Circuit, WorldError> {
        let rep = Reporter {
            origin: &self.name,
            map: None,
        };
        let polygon = validate::start(self, spec, &rep)?;
        let island = match spec.wall {
            WallLoop::Boundary => None,
            WallLoop::Island(i) => Some(i),
        };
        validate::polygon(polygon, island, &rep)?;
        Ok(circuit::trace(polygon, spec.wall, spec.corner, spec.side))
    }

    /// Ground truth of the world's default circumnavigation, `circuit(&self.start)`.
    pub fn default_circuit(&self) -> Result<Circuit, WorldError> {
        self.circuit(&self.start)
    }

    /// The polygon of a wall loop, if it exists.
    pub fn wall_loop(&self, wall: WallLoop) -> Option<&Polygon> {
        match wall {
            WallLoop::Boundary => Some(&self.boundary),
            WallLoop::Island(i) => self.islands.get(i),
        }
    }

    /// Every wall of the world as a segment `(a, b)`, metres: the boundary's, then each island's.
    pub fn walls(&self) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + '_ {
        std::iter::once(&self.boundary)
            .chain(self.islands.iter())
            .flat_map(Polygon::walls)
    }

    /// The smallest distance between two walls that do not share a vertex, metres: the narrowest
    /// passage of free space or the thinnest piece of solid wall, whichever is smaller; `None` if
    /// there is no such pair (a triangle).
    pub fn min_separation(&self) -> Option<f64> {
        let polygons: Vec<&Polygon> = std::iter::once(&self.boundary)
            .chain(self.islands.iter())
            .collect();
        let mut best: Option<f64> = None;
        for (pi, p) in polygons.iter().enumerate() {
            for (qi, q) in polygons.iter().enumerate().skip(pi) {
                let (n, m) = (p.len(), q.len());
                for i in 0..n {
                    for j in 0..m {
                        let neighbours =
                            pi == qi && (i == j || (i + 1) % n == j || (j + 1) % n == i);
                        if neighbours || (pi == qi && j < i) {
                            continue;
                        }
                        let d = segment_distance(
                            p.vertices[i],
                            p.vertices[(i + 1) % n],
                            q.vertices[j],
                            q.vertices[(j + 1) % m],
                        );
                        best = Some(best.map_or(d, |b| b.min(d)));
                    }
                }
            }
        }
        best
    }
}
