//! Errors of loading and validating a world: every one names the file (or world), the place in the
//! text where it can be found (line and column, 1-based, columns counted in characters) and the
//! offending item, e.g.
//! `scenarios/paper/w3.ron:7:12: boundary vertex 4: wall from vertex 4 to vertex 5 has zero length`.

use std::fmt;

use serde::{Deserialize, Serialize};

/// A place in a world file: 1-based line and column (columns count characters, as `ron` does).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct SourcePos {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, in characters.
    pub col: usize,
}

impl fmt::Display for SourcePos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// Formats `":line:col"` after the origin, or nothing when the place is unknown.
struct At(Option<SourcePos>);

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(pos) => write!(f, ":{pos}"),
            None => Ok(()),
        }
    }
}

/// The part of a world an error is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Item {
    /// The world's `name` field.
    Name,
    /// The boundary polygon as a whole.
    Boundary,
    /// One vertex of the boundary (index as written in the file).
    BoundaryVertex(usize),
    /// One island polygon as a whole.
    Island(usize),
    /// One vertex of an island: `(island, vertex)`.
    IslandVertex(usize, usize),
    /// The start specification.
    Start,
}

impl fmt::Display for Item {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Item::Name => f.write_str("name"),
            Item::Boundary => f.write_str("boundary"),
            Item::BoundaryVertex(v) => write!(f, "boundary vertex {v}"),
            Item::Island(i) => write!(f, "island {i}"),
            Item::IslandVertex(i, v) => write!(f, "island {i} vertex {v}"),
            Item::Start => f.write_str("start"),
        }
    }
}

/// A wall of some polygon of the world, named by its first and last vertex index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WallRef {
    /// Which polygon: `None` for the boundary, `Some(i)` for island `i`.
    pub island: Option<usize>,
    /// Index of the vertex the wall starts at.
    pub from: usize,
    /// Index of the vertex the wall ends at.
    pub to: usize,
}

impl fmt::Display for WallRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.island {
            None => write!(
                f,
                "boundary wall from vertex {} to vertex {}",
                self.from, self.to
            ),
            Some(i) => write!(
                f,
                "island {i} wall from vertex {} to vertex {}",
                self.from, self.to
            ),
        }
    }
}

/// What is wrong with a world that parsed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Problem {
    /// The name is empty.
    EmptyName,
    /// A polygon has fewer than three distinct vertices.
    TooFewVertices {
        /// How many vertices it has (after dropping a closing repeat of the first one).
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// A coordinate lies farther than [`MAX_COORD`](crate::MAX_COORD) from the origin.
    TooFar {
        /// The coordinate, metres.
        value: f64,
    },
    /// The world has more walls than [`MAX_WALLS`](crate::MAX_WALLS) (counted up to and
    /// including the reported polygon).
    TooManyWalls {
        /// Walls of the boundary and the islands up to the reported one.
        count: usize,
    },
    /// Two consecutive vertices coincide.
    ZeroLengthWall {
        /// First vertex of the wall.
        from: usize,
        /// Last vertex of the wall.
        to: usize,
    },
    /// The vertex lies on the straight line through its neighbours: it is not a corner.
    Collinear {
        /// Previous vertex.
        prev: usize,
        /// Next vertex.
        next: usize,
    },
    /// The two walls at this vertex double back onto each other (a 360° spike).
    FoldsBack,
    /// Two walls of the same polygon cross or touch.
    SelfIntersecting {
        /// The wall starting at the reported vertex.
        wall: WallRef,
        /// The wall it meets.
        other: WallRef,
    },
    /// An island lies (partly) outside the boundary.
    IslandOutsideBoundary,
    /// A wall of an island crosses or touches a wall of the boundary or of another island.
    WallsMeet {
        /// The island's wall.
        wall: WallRef,
        /// The wall it meets.
        other: WallRef,
    },
    /// An island lies inside another island.
    IslandInsideIsland {
        /// The enclosing island.
        other: usize,
    },
    /// The start names an island that does not exist.
    NoSuchIsland {
        /// The island index named.
        island: usize,
        /// Number of islands in the world.
        count: usize,
    },
    /// The start corner index is not a vertex of the chosen wall loop.
    CornerOutOfRange {
        /// The corner index named.
        corner: usize,
        /// Number of vertices of the wall loop.
        count: usize,
    },
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::EmptyName => f.write_str("the world's name is empty"),
            Problem::TooFewVertices { count } => write!(
                f,
                "a polygon needs at least 3 distinct vertices, this one has {count}"
            ),
            Problem::NonFinite => f.write_str("coordinate is not a finite number"),
            Problem::TooFar { value } => write!(
                f,
                "coordinate {} is out of range: worlds must lie within ±{} m of the origin",
                hal::source::num(*value),
                crate::MAX_COORD
            ),
            Problem::TooManyWalls { count } => write!(
                f,
                "the world has {count} walls up to here, more than the limit of {}",
                crate::MAX_WALLS
            ),
            Problem::ZeroLengthWall { from, to } => {
                write!(f, "wall from vertex {from} to vertex {to} has zero length")
            }
            Problem::Collinear { prev, next } => write!(
                f,
                "vertex lies on the straight line from vertex {prev} to vertex {next}, so it is not a corner (remove it)"
            ),
            Problem::FoldsBack => f.write_str("the walls meeting at this vertex fold back onto each other"),
            Problem::SelfIntersecting { wall, other } => write!(
                f,
                "polygon intersects itself: {wall} crosses or touches {other}"
            ),
            Problem::IslandOutsideBoundary => f.write_str("island lies outside the boundary"),
            Problem::WallsMeet { wall, other } => {
                write!(f, "{wall} crosses or touches {other}")
            }
            Problem::IslandInsideIsland { other } => write!(f, "island lies inside island {other}"),
            Problem::NoSuchIsland { island, count } => write!(
                f,
                "wall Island({island}) does not exist (the world has {count} islands)"
            ),
            Problem::CornerOutOfRange { corner, count } => write!(
                f,
                "corner {corner} is out of range (the wall loop has {count} vertices, 0..={})",
                count.saturating_sub(1)
            ),
        }
    }
}

/// Error of loading, validating or querying a world.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// The file could not be read.
    #[error("{path}: cannot read world file: {source}")]
    Io {
        /// The file, as [`hal::source::shown`] shows it.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid RON, or does not have the fields of a world (unknown or missing
    /// field, wrong type).
    #[error("{origin}:{pos}: {message}")]
    Syntax {
        /// File name (or other origin) of the text.
        origin: String,
        /// Where the parser stopped.
        pos: SourcePos,
        /// The parser's message, after the item it is in when that is known (`islands: Expected
        /// opening `[` (…what it takes)`); for a file with no world at all, that it is empty.
        message: String,
    },
    /// The world parsed but is not a valid world.
    #[error("{origin}{at}: {item}: {problem}", at = At(*.pos))]
    Invalid {
        /// File name (or world name, for queries on a loaded world).
        origin: String,
        /// Where the offending item is written, when known.
        pos: Option<SourcePos>,
        /// The offending item.
        item: Item,
        /// What is wrong with it (boxed to keep the error small).
        problem: Box<Problem>,
    },
}

impl WorldError {
    /// The problem, for an [`WorldError::Invalid`] error.
    pub fn problem(&self) -> Option<&Problem> {
        match self {
            WorldError::Invalid { problem, .. } => Some(problem),
            _ => None,
        }
    }

    /// The place in the text, for syntax errors and located validation errors.
    pub fn pos(&self) -> Option<SourcePos> {
        match self {
            WorldError::Syntax { pos, .. } => Some(*pos),
            WorldError::Invalid { pos, .. } => *pos,
            WorldError::Io { .. } => None,
        }
    }
}
